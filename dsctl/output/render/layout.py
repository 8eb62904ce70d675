"""Layout shared by the result views: bars and the run-length chart, the fixed-width grid of a
trace table, and the z_h column beside z_l."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ... import core as C


def bar(x: float, width: int) -> str:
    """A horizontal bar of ``x`` (0..1) in eighths of a character."""
    x = max(0.0, min(1.0, x))
    eighths = int(round(x * width * 8))
    full, part = divmod(eighths, 8)
    s = "█" * full + ("" if part == 0 else " ▏▎▍▌▋▊▉"[part])
    return s


def distribution_chart(
    console: Console, dist: Mapping[int, object], tail: object = 0, *, label: str = "actions", max_rows: int = 24
) -> None:
    """Run lengths as a small bar chart: the most likely lengths, in order of length."""
    if not dist:
        console.print("  (no run ended within the bound)")
        return
    items = sorted(dist.items())
    total = [float(v) for _, v in items]  # type: ignore[arg-type]
    # the most likely lengths, as many as fit, and none below 0.05% unless that leaves nothing
    order = sorted(range(len(items)), key=lambda i: -total[i])
    keep = [i for i in order[:max_rows] if total[i] >= 5e-4] or order[:max_rows]
    shown = [items[i] for i in sorted(keep)]
    top = max(float(v) for _, v in shown)  # type: ignore[arg-type]
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column(justify="right")
    t.add_column()
    t.add_column(justify="right")
    for n, v in shown:
        f = float(v)  # type: ignore[arg-type]
        t.add_row(str(n), bar(f / top if top else 0, 30), f"{100 * f:.2f}%" if f >= 1e-4 else f"{f:.1e}")
    console.print(t)
    hidden = sum(float(v) for n, v in items if (n, v) not in shown)  # type: ignore[arg-type, misc]
    notes = []
    if hidden > 0:
        notes.append(f"{hidden:.2e} on {len(items) - len(shown)} other lengths")
    if float(tail) > 0:  # type: ignore[arg-type]
        notes.append(f"{float(tail):.2e} beyond the last length computed")  # type: ignore[arg-type]
    if notes:
        console.print("  (" + "; ".join(notes) + ")", style="dim")


ZH_WIDTH = 22
WORLD_WIDTH = 24


def widest(items: Iterable[str]) -> int:
    return max((len(x) for x in items), default=1)


class Grid:
    """A table of fixed-width columns, two blanks apart, one line per row: fast for thousands of rows
    (a long trace), and laid out the same at any length."""

    def __init__(self) -> None:
        self.columns: list[tuple[str, int, str]] = []
        self.rows: list[list[object]] = []

    def column(self, header: str, width: int, justify: str = "left") -> None:
        self.columns.append((header, width, justify))

    def row(self, *cells: object) -> None:
        self.rows.append(list(cells))

    @staticmethod
    def _cell(value: object, width: int, justify: str) -> Text:
        t = value.copy() if isinstance(value, Text) else Text(str(value))
        if t.cell_len > width:
            t.truncate(width, overflow="ellipsis")
        pad = width - t.cell_len
        if justify == "right":
            return Text(" " * pad) + t
        return t + Text(" " * pad)

    def render(self, console: Console) -> None:
        lines = [Text("  ").join(self._cell(Text(h, style="bold"), w, j) for h, w, j in self.columns)]
        for r in self.rows:
            lines.append(Text("  ").join(self._cell(c, w, j) for c, (_, w, j) in zip(r, self.columns)))
        for line in lines:
            line.rstrip()
        console.print(Text("\n").join(lines), soft_wrap=True)


def trace_grid(hl: bool, actions: Sequence[C.GroundAction], label: str) -> tuple[Grid, list[int]]:
    """The left columns of a trace table: z_h (for refined programs), the step number, the action."""
    t = Grid()
    widths: list[int] = []
    if hl:
        t.column("z_h", ZH_WIDTH)
        widths.append(ZH_WIDTH)
    widths.append(max(1, len(str(len(actions) - 1))))
    t.column("#", widths[-1], "right")
    widths.append(max(len(label), widest(a.pretty() for a in actions)))
    t.column(label, widths[-1])
    return t, widths


def rest_width(console: Console, widths: list[int], extra_columns: int) -> int:
    """The width left for the last flexible column of a table without borders."""
    gaps = 2 * (len(widths) + extra_columns - 1)
    return max(16, console.width - sum(widths) - gaps)


def zh_cells(
    segments: Sequence[tuple[C.GroundAction | None, int, int, list[str], str | None]], n: int, width: int = ZH_WIDTH
) -> list[Text]:
    """The z_h column for ``n`` low-level rows: each high-level action on the first row of its segment,
    what it runs until on the rows below (wrapped to the column), and the state it leads to last."""
    import textwrap

    cells = [Text("") for _ in range(n)]
    for hl, a, b, intent, after in segments:
        if a >= n:
            continue
        b = min(b, n)
        cells[a] = Text(hl.pretty() if hl is not None else "(none)", style="bold")
        lines: list[str] = []
        for it in intent:
            lines.extend(textwrap.wrap(it, width - 1))
        room = b - a - 1 - (1 if after else 0)
        if len(lines) > room and room > 0:
            lines = lines[:room]
            lines[-1] = lines[-1][: width - 2] + "…"
        elif room <= 0:
            lines = []
        for k, line in enumerate(lines):
            cells[a + 1 + k] = Text(" " + line, style="dim")
        if after and b - a >= 2:
            cells[b - 1] = Text(" ⇒ " + after, style="dim")
    return cells


def segments_of_run(steps: Sequence[object]) -> list[tuple[C.GroundAction | None, int, int]]:
    """Consecutive steps with the same refinement, split where a high-level action begins."""
    out: list[tuple[C.GroundAction | None, int, int]] = []
    for i, st in enumerate(steps):
        begins = any(e.kind == "begin" for e in st.events)  # type: ignore[attr-defined]
        tag = st.tag  # type: ignore[attr-defined]
        if not out or begins or out[-1][0] != tag:
            out.append((tag, i, i + 1))
        else:
            out[-1] = (out[-1][0], out[-1][1], i + 1)
    return out
