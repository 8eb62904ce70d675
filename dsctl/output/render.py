"""Human output: the only module that imports rich. Results come in as values; this decides how a
person sees them (tables, side-by-side traces, small bar charts)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from fractions import Fraction
from typing import Any

from rich.console import Console
from rich.segment import Segment
from rich.table import Table
from rich.text import Text

from .. import core as C
from ..diagnostics import Diagnostic, format_diagnostic, printable
from ..numbers import prob, short, zero_of
from ..semantics.belief import Belief
from ..semantics.world import World, atom_str
from ..sources import SourceMap

SEVERITY_STYLE = {"error": "bold red", "warning": "yellow", "note": "cyan"}


class SafeConsole(Console):
    """A console for text that came from input: strings are never read as markup (style with Text
    or ``style=``), and every character a terminal would act on is shown as an escape (\\x1b), in
    strings and in Text alike."""

    def on_broken_pipe(self) -> None:
        """The reader of a pipe went away (``dsctl ... | head``): stop quietly, as for JSON output."""
        from ..start import reader_gone

        reader_gone()

    def render_str(self, text: str, **kw: Any) -> Text:
        kw["markup"] = False
        return super().render_str(printable(text, lines=True), **kw)

    def render(self, renderable: Any, options: Any = None) -> Iterable[Segment]:
        for seg in super().render(renderable, options):
            if seg.control is None and not seg.text.isprintable() and seg.text != "\n":
                yield Segment(printable(seg.text, lines=True), seg.style, seg.control)
            else:
                yield seg


class _StripTrailing:
    """A text stream that drops the spaces at the end of each line written through it: tables pad
    their cells, and a file or pipe should not keep that padding."""

    def __init__(self, stream: Any):
        self.stream = stream
        self.partial = ""

    def write(self, s: str) -> int:
        text = self.partial + s
        *lines, self.partial = text.split("\n")
        if lines:
            self.stream.write("".join(line.rstrip(" ") + "\n" for line in lines))
        return len(s)

    def flush(self) -> None:
        if self.partial:
            self.stream.write(self.partial)
            self.partial = ""
        self.stream.flush()

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        return int(self.stream.fileno())

    @property
    def encoding(self) -> str:
        return str(getattr(self.stream, "encoding", "utf-8"))


def make_console(color: bool | None, width: int | None, stderr: bool = False) -> Console:
    """A console for stdout (or stderr). Colour follows --color/--no-color, then NO_COLOR (any
    value but empty turns colour off), then whether the stream is a terminal. On a file or pipe,
    lines are not wrapped and keep no trailing spaces; tables are laid out for 100 columns."""
    import os
    import sys

    stream = sys.stderr if stderr else sys.stdout
    tty = stream.isatty()
    if color is None and os.environ.get("NO_COLOR"):
        color = False
    if width is None and not os.environ.get("COLUMNS") and not tty:
        width = 100  # files and pipes get 100 columns, the width the output is laid out for
    return SafeConsole(
        file=stream if tty or color else _StripTrailing(stream),  # type: ignore[arg-type]
        stderr=stderr,
        no_color=color is False,
        force_terminal=True if color else None,
        color_system="auto" if color is not False else None,
        width=width,
        highlight=False,
        soft_wrap=not tty,
    )


# ---------------------------------------------------------------- diagnostics


def diagnostics(console: Console, diags: Iterable[Diagnostic], sources: SourceMap | None = None) -> None:
    for d in diags:
        text = format_diagnostic(d, sources=sources)
        first, _, rest = text.partition("\n")
        line = Text(first)
        tag = f"{d.severity}[{d.code}]"
        i = first.find(tag)
        if i >= 0:
            line.stylize(SEVERITY_STYLE.get(d.severity, ""), i, i + len(tag))
        console.print(line, soft_wrap=True)  # one diagnostic line stays one line, for tools that read it
        if rest:
            console.print(Text(rest), soft_wrap=True)


def summary_line(diags: Sequence[Diagnostic], files: int) -> str:
    e = sum(1 for d in diags if d.severity == "error")
    w = sum(1 for d in diags if d.severity == "warning")
    parts = [f"{files} file{'s' if files != 1 else ''} checked"]
    parts.append(f"{e} error{'s' if e != 1 else ''}")
    parts.append(f"{w} warning{'s' if w != 1 else ''}")
    return ", ".join(parts)


# ---------------------------------------------------------------- worlds and beliefs


def world_labels(worlds: Sequence[World]) -> dict[World, str]:
    """Short names for worlds shown together: only the atoms in which they differ."""
    if not worlds:
        return {}
    common = frozenset.intersection(*[w.atoms for w in worlds]) if len(worlds) > 1 else frozenset()
    out = {}
    for w in worlds:
        atoms = sorted(w.atoms - common, key=lambda a: (a[0], tuple(str(x) for x in a[1])))
        if not atoms:
            out[w] = (
                "{" + ", ".join(atom_str(a, True, w.functional) for a in sorted(w.atoms)) + "}" if w.atoms else "{}"
            )
        else:
            out[w] = ", ".join(atom_str(a, True, w.functional) for a in _ordered(atoms))
    return out


def _ordered(atoms: list[tuple[str, tuple[C.Value, ...]]]) -> list[tuple[str, tuple[C.Value, ...]]]:
    def key(a: tuple[str, tuple[C.Value, ...]]) -> tuple[object, ...]:
        return (a[0],) + tuple((0, v) if isinstance(v, (int, Fraction)) else (1, str(v)) for v in a[1])

    return sorted(atoms, key=key)


def world_str(w: World) -> str:
    atoms = w.atom_list()
    return ", ".join(atoms) if atoms else "{} (no atom true)"


def belief_inline(b: Belief, limit: int = 3, labels: dict[World, str] | None = None) -> str:
    """The most likely worlds with their degrees of belief: ``Loc(2) .60  Loc(3) .27  +2``."""
    ws = b.worlds()
    labels = labels or world_labels(ws)
    parts = []
    for w in ws[:limit]:
        if b.weights is None:
            parts.append(labels[w])
        else:
            parts.append(f"{labels[w]} {prob(b.weights[w], 2)}")
    if len(ws) > limit:
        parts.append(f"+{len(ws) - limit}")
    return "  ".join(parts)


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


def trace_str(trace: Sequence[C.GroundAction], pretty: bool = True) -> str:
    return ", ".join(a.pretty() if pretty else str(a) for a in trace)


# ---------------------------------------------------------------- z_h beside z_l

ZH_WIDTH = 22
WORLD_WIDTH = 24


def _widest(items: Iterable[str]) -> int:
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


def _trace_grid(hl: bool, actions: Sequence[C.GroundAction], label: str) -> tuple[Grid, list[int]]:
    """The left columns of a trace table: z_h (for refined programs), the step number, the action."""
    t = Grid()
    widths: list[int] = []
    if hl:
        t.column("z_h", ZH_WIDTH)
        widths.append(ZH_WIDTH)
    widths.append(max(1, len(str(len(actions) - 1))))
    t.column("#", widths[-1], "right")
    widths.append(max(len(label), _widest(a.pretty() for a in actions)))
    t.column(label, widths[-1])
    return t, widths


def _rest(console: Console, widths: list[int], extra_columns: int) -> int:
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


# ---------------------------------------------------------------- runs


def _segments_of_run(steps: Sequence[object]) -> list[tuple[C.GroundAction | None, int, int]]:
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


def run(
    console: Console,
    r: object,
    *,
    intents: dict[str, list[str]] | None = None,
    show_world: bool = True,
    seed: int | None = None,
    given_world: bool = False,
) -> None:
    """One sampled run: the trace with the belief after each action, the high-level actions beside
    the low-level segments that refine them, and how the run ended."""
    from ..analysis.sampling import Run

    assert isinstance(r, Run)
    hl = r.hl_initial is not None
    how = (
        "given"
        if given_world
        else (f"drawn from the initial belief, seed {seed}" if seed is not None else "drawn from the initial belief")
    )
    console.print(Text.assemble(("true initial world  ", "bold"), world_str(r.initial_world), (f"  ({how})", "dim")))
    console.print(Text.assemble(("initial belief      ", "bold"), belief_inline(r.initial_belief)))
    if hl:
        console.print(Text.assemble(("high-level state    ", "bold"), world_str(r.hl_initial)))  # type: ignore[arg-type]
    t, widths = _trace_grid(hl, [s.action for s in r.steps], "z_l" if hl else "action")
    if show_world:
        widths.append(min(WORLD_WIDTH, max(10, _widest(world_str(s.world) for s in r.steps))))
        t.column("true world", widths[-1])
    t.column("belief after", _rest(console, widths, 1))
    segs = _segments_of_run(r.steps) if hl else [(None, 0, len(r.steps))]
    rows = []
    for tag, a, b in segs:
        after = _state_after(r, b - 1) if b > a and _ends_after(r, b - 1) else None
        rows.append(
            (
                tag,
                a,
                b,
                (intents or {}).get(tag.pretty(), []) if tag is not None else [],
                world_str(after) if after is not None else None,
            )
        )
    zh = zh_cells(rows, len(r.steps)) if hl else []
    for i, st in enumerate(r.steps):
        row: list[object] = [zh[i]] if hl else []
        row.append(str(i))
        row.append(st.action.pretty())
        if show_world:
            row.append(world_str(st.world))
        row.append(belief_inline(st.belief))
        t.row(*row)
    t.render(console)
    status = {
        "terminated": ("terminated", "green"),
        "stuck": ("stuck", "red"),
        "diverged": ("runs for ever without acting", "red"),
        "limit": ("stopped at the action limit", "yellow"),
    }[r.status]
    n = len(r.steps)
    done = f"after {n} action{'s' if n != 1 else ''}"
    if r.status == "diverged":
        console.print(
            Text.assemble(
                ("diverged", "red"),
                f" {done}: the program loops for ever without acting; probability of this run {short(r.probability)}",
            )
        )
    else:
        console.print(Text.assemble(status, f" {done}; probability of this run {short(r.probability)}"))
    if r.reason and r.status != "diverged":
        console.print(f"  {r.reason}", style="red" if r.status == "stuck" else "")
    if hl:
        console.print(
            Text.assemble(
                ("z_h = ", "bold"),
                "⟨" + trace_str(r.hl_trace()) + "⟩",
                f"   ({len(r.hl_trace())} high-level, {n} low-level actions)",
            )
        )
        if r.hl_final is not None:
            console.print(Text.assemble(("final high-level state  ", "bold"), world_str(r.hl_final)))
    for note in r.notes:
        console.print(f"note: {note}", style="yellow")


def _ends_after(r: object, i: int) -> bool:
    steps = r.steps  # type: ignore[attr-defined]
    if i + 1 < len(steps):
        return any(e.kind == "end" for e in steps[i + 1].events)
    return any(e.kind == "end" for e in r.final_events)  # type: ignore[attr-defined]


def _state_after(r: object, i: int) -> World | None:
    steps = r.steps  # type: ignore[attr-defined]
    if i + 1 < len(steps):
        return steps[i + 1].hl_state
    return r.hl_final  # type: ignore[attr-defined]


def samples(console: Console, s: object, top: int = 5) -> None:
    from ..analysis.sampling import SampleSummary

    assert isinstance(s, SampleSummary)
    n = s.runs
    st = s.status
    pct = (lambda k: f"{100 * st[k] / n:.1f}%") if n else (lambda k: "–")
    iv = s.intervals
    console.print(
        Text.assemble(
            (f"{n} runs", "bold"),
            (f" (per-run seeds from {s.seed})" if iv is not None else f" (seed {s.seed})")
            if s.seed is not None
            else "",
            f": terminated {st['terminated']} ({pct('terminated')}), stuck {st['stuck']} "
            f"({pct('stuck')}), action limit {st['limit']} ({pct('limit')})"
            + (f", run for ever without acting {st['diverged']} ({pct('diverged')})" if st["diverged"] else ""),
        )
    )
    if n:
        lens = s.lengths
        console.print(f"run length: mean {s.mean_length():.2f}, min {min(lens)}, max {max(lens)}")
        distribution_chart(console, {k: v / n for k, v in lens.items()})
    if iv is not None:
        _intervals(console, iv, n)
    _frequent(console, "most frequent traces", "trace", s.traces, n, top, iv is not None)
    if s.hl_traces:
        _frequent(console, "high-level traces", "z_h", s.hl_traces, n, top, iv is not None)


def _ci(e: object) -> Text:
    """An interval as plain text (never read as markup: it is in brackets)."""
    lo, hi = e.low, e.high  # type: ignore[attr-defined]
    if lo == -math.inf or hi == math.inf:
        return Text("unbounded (fewer than 2 runs)")
    return Text(f"[{short(lo)}, {short(hi)}]")


def _intervals(console: Console, iv: object, n: int) -> None:
    from ..analysis.shards import Intervals

    assert isinstance(iv, Intervals)
    console.print(Text("95% confidence intervals (Wilson for probabilities, Student's t for the mean)", style="bold"))
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column("what")
    t.add_column("estimate", justify="right")
    t.add_column("interval")
    names = {"terminated": "terminated", "stuck": "stuck", "limit": "action limit", "diverged": "run for ever"}
    for k, e in iv.probabilities.items():
        if k == "diverged" and not e.value:
            continue
        t.add_row(names[k], short(e.value), _ci(e))
    t.add_row("mean run length", f"{iv.mean_length.value:.2f}" if n else "–", _ci(iv.mean_length))
    console.print(t)
    if iv.precision is not None:
        batches = f"{iv.batches} batch" + ("" if iv.batches == 1 else "es")
        if iv.met:
            console.print(f"stopped after {n} runs ({batches}): every half-width is at most {short(iv.precision)}")
        else:
            console.print(
                Text(
                    f"precision {short(iv.precision)} not reached after {n} runs ({batches}): "
                    "raise --samples, or ask for less precision",
                    style="yellow",
                )
            )


def _frequent(console: Console, title: str, column: str, counts: object, n: int, top: int, ci: bool = False) -> None:
    from ..analysis.confidence import wilson

    console.print(Text(title, style="bold"))
    t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    t.add_column("runs", justify="right")
    t.add_column("share", justify="right")
    if ci:
        t.add_column("95% interval")
    t.add_column(column, overflow="fold")
    for tr, c in counts.most_common(top):  # type: ignore[attr-defined]
        e = wilson(c, n)
        cells = [str(c), f"{100 * c / n:.1f}%"] + ([f"{100 * e.low:.1f}–{100 * e.high:.1f}%"] if ci else [])
        t.add_row(*cells, "⟨" + ", ".join(tr) + "⟩")
    console.print(t)


# ---------------------------------------------------------------- exact analysis


def _value(v: object) -> str:
    from ..analysis.statistics import Interval

    if isinstance(v, Interval):
        if v.min == v.max:
            return f"{short(v.min)}  (the same for every strategy)"
        return f"min {short(v.min)}, max {short(v.max)}  (over the agent's choices)"
    if v is None:
        return "∞ (some runs never end)"
    return short(v)  # type: ignore[arg-type]


def between(lo: object, hi: object) -> str:
    """A value proven to lie in [lo, hi]: both ends, or one number and the width when they look alike."""
    a, b = short(lo), short(hi)  # type: ignore[arg-type]
    if a == b:
        return f"{a}  (proven to within {short(hi - lo)})" if hi != lo else a  # type: ignore[operator]
    return f"at least {a}, at most {b}"


def analysis(console: Console, an: object, program: str) -> None:
    from ..analysis.statistics import Analysis, Interval, bounds

    assert isinstance(an, Analysis)
    rep = (
        f"support abstraction ({an.representation_reason})"
        if an.representation == "support"
        else f"beliefs with their weights ({an.representation_reason})"
    )
    console.print(Text.assemble(("exact analysis of ", "bold"), program))
    console.print(f"representation: {rep}")
    console.print(
        f"states: {an.states}, transitions: {an.transitions}; numbers "
        f"{'exact (rationals)' if an.exact else 'in floating point'}"
    )
    if an.partial:
        console.print(
            f"[bold yellow]partial result (interrupted):[/] the numbers below cover the runs explored so far; "
            f"probability of reaching unexplored states: {_value(an.unexplored)}"
        )
    elif an.epsilon is not None:
        console.print(
            f"stopped at --epsilon {an.epsilon:g}: the runs not followed to their end have probability "
            f"{_value(an.unexplored)}; each value below is proven to lie in the interval shown"
        )
    elif an.bound_hit:
        console.print(
            Text.assemble(
                (f"bound hit ({an.bound_hit}):", "yellow"),
                " the numbers below cover only the runs within it; "
                f"probability of reaching unexplored states: {_value(an.unexplored)}",
            )
        )
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column(style="bold")
    t.add_column()
    if an.bound_hit:
        # the unexplored runs may still end either way: each value lies between what the explored part
        # gives and that plus the probability of reaching the unexplored part
        for label, v in (("termination probability", an.termination), ("stuck probability", an.stuck)):
            lo, hi = bounds(v, an.unexplored)
            t.add_row(
                label,
                between(lo, hi) + ("  (over the agent's choices)" if isinstance(v, Interval) else ""),
            )
    else:
        t.add_row("termination probability", _value(an.termination))
        t.add_row("stuck probability", _value(an.stuck))
    t.add_row("diverged probability", _value(an.diverged) + ("  (runs that never end)" if an.diverged else ""))
    ex = an.expected_actions
    if an.bound_hit and ex is None:
        low = an.expected_at_least
        t.add_row(
            "expected number of actions",
            f"at least {_value(low)}  (the unexplored runs, probability {_value(an.unexplored)}, add more)"
            if low is not None
            else _value(None),
        )
    else:
        t.add_row("expected number of actions", _value(ex))
    if an.misread is not None:
        m = an.misread
        t.add_row("misread probability", between(m.probability, m.at_most) if an.bound_hit else _value(m.probability))
    console.print(t)
    if an.misread is not None:
        console.print(
            "note: misread = z_h reads a mapped atom otherwise than the true world at the end of some high-level step",
            style="dim",
        )
    if an.queries:
        console.print(Text("queries (probability that a run terminates with the formula true)", style="bold"))
        q = Table(box=None, show_header=False, pad_edge=False)
        q.add_column(overflow="fold")
        q.add_column()
        for r in an.queries:
            where = "in the true world" if r.about == "world" else "in the final belief"
            if an.bound_hit:
                lo, _ = bounds(r.probability, zero_of(an.exact))
                val = between(lo, r.at_most)
                if isinstance(r.probability, Interval):
                    val += "  (over the agent's choices)"
            else:
                val = _value(r.probability)
            q.add_row(Text(r.text), f"{val}  ({where})")
        console.print(q)
    for note in an.notes:
        console.print(f"note: {note}", style="dim")
    if an.strategy_note:
        console.print(f"note: {an.strategy_note}", style="dim")
    console.print(Text("run length (number of actions)", style="bold"))
    distribution_chart(console, an.length_distribution, an.length_tail)
    if an.hl_traces:
        console.print(Text("high-level traces", style="bold"))
        t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
        t.add_column("probability", justify="right")
        t.add_column("ends", justify="left")
        t.add_column("z_h", overflow="fold")
        for tr, p, how in an.hl_traces[:10]:
            t.add_row(short(p), how, "⟨" + trace_str(tr) + "⟩")
        console.print(t)
    if an.hl_stats:
        console.print(Text("low-level actions per high-level action", style="bold"))
        for h in an.hl_stats:
            console.print(
                f"  {h.action}: runs {short(h.executions)} time(s) per run, "
                f"{short(h.expected_actions)} low-level actions on average"
            )
            distribution_chart(console, h.distribution, h.tail, max_rows=8)
    if not an.traces:
        return
    console.print(
        Text(f"most likely traces (of {len(an.traces)} shown, together {short(an.trace_mass)})", style="bold")
    )
    t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    t.add_column("probability", justify="right")
    t.add_column("length", justify="right")
    t.add_column("trace", overflow="fold")
    for tp in an.traces:
        status = "" if tp.status == "terminated" else f" [{tp.status}]"
        cell = Text("⟨" + trace_str(tp.trace, pretty=False) + "⟩")
        if status:
            cell.append(status, style="red" if tp.status == "stuck" else "yellow")
        t.add_row(short(tp.probability), str(len(tp.trace)), cell)
    console.print(t)


# ---------------------------------------------------------------- explanations


def explanation(console: Console, ex: object, trace_name: str) -> None:
    """A trace's verdict and why, z_h beside z_l with the belief after every step, and the noise."""
    from ..analysis.explain import Explanation

    assert isinstance(ex, Explanation)
    against = ex.program or "any sequence of refinements"
    head = Text.assemble(("explaining ", "bold"), trace_name, (" against ", "bold"), against)
    if ex.mapping:
        head.append_text(Text.assemble((" through ", "bold"), ex.mapping))
    console.print(head)
    style = {"complete": "bold green", "incomplete": "bold yellow", "impossible": "bold red"}[ex.status]
    n = len(ex.trace)
    if ex.status == "complete":
        console.print(Text.assemble(("verdict: complete", style), f" — all {n} actions are a whole run of the program"))
    elif ex.status == "incomplete":
        console.print(
            Text.assemble(
                ("verdict: incomplete", style),
                f" — the {n} actions are a valid beginning of a run, but the program "
                + {
                    None: "would go on",
                    "stuck": "cannot go on: it is stuck",
                    "diverged": "cannot go on: it loops for ever without acting",
                }[ex.stopped],
            )
        )
        console.print(f"  next it would: {', '.join(ex.next_steps) if ex.next_steps else 'nothing'}")
        for w in ex.why:
            console.print(f"  because {w}")
    else:
        f = ex.failure
        assert f is not None
        console.print(
            Text.assemble(("verdict: impossible", style), f" at step {f.index} ({ex.trace[f.index].pretty()})")
        )
        console.print(f"  {f.reason}")
        for d in f.details:
            console.print(f"  because {d}" if f.kind in ("program", "refinement") else f"  {d}")
    for m in ex.misread:
        said = m.atom if m.z_h else f"¬{m.atom}"
        really = f"¬{m.atom}" if m.z_h else m.atom
        where = f"after step {m.step}" if m.step >= 0 else "initially"
        console.print(
            Text.assemble(
                ("misread: ", "bold red"),
                f"z_h reads {said} {where} (at the end of {m.hl_action.pretty()}), believed {short(m.belief)}, "
                f"but actually {really}" + (f": {m.cause}" if m.cause else ""),
            )
        )
    if ex.status != "impossible":
        console.print(f"probability that nature makes exactly these choices: {short(ex.probability)}", style="dim")
    hl = ex.mapping is not None and (bool(ex.segments) or ex.unexplained is not None)
    ws = [st.worlds for st in ex.steps]
    t, widths = _trace_grid(hl, [st.action for st in ex.steps], "z_l")
    widths.append(min(WORLD_WIDTH, max(8, _widest(_actually(st.worlds) for st in ex.steps))))
    t.column("actually", widths[-1])
    noise_w = max((len(f"noise[{k}]") for k in range(1, sum(1 for st in ex.steps if st.noise) + 1)), default=0)
    t.column("belief after", _rest(console, widths + [noise_w], 1))
    if noise_w:
        t.column("", noise_w)
    seg_of: dict[int, object] = {}
    for s in ex.segments:
        for i in range(s.start, s.end):
            seg_of[i] = s
    n = len(ex.steps)
    rows: list[tuple[C.GroundAction | None, int, int, list[str], str | None]] = []
    for k, s in enumerate(ex.segments):
        after = ex.hl_states[k] if s.complete and k < len(ex.hl_states) else None
        rows.append((s.hl_action, s.start, s.end, s.intent, world_str(after) if after is not None else None))
    if ex.unexplained is not None and ex.unexplained.index < n:
        rows.append((None, ex.unexplained.index, n, [], None))
    zh = zh_cells(rows, n) if hl else []
    if hl and ex.unexplained is not None and ex.unexplained.index < n:
        zh[ex.unexplained.index] = Text("(unexplained)", style="red")
    noise_notes = []
    for st in ex.steps:
        row: list[object] = [zh[st.index]] if hl else []
        row.append(str(st.index))
        row.append(st.action.pretty())
        row.append(_actually(ws[st.index]))
        row.append(belief_inline(st.belief))
        if st.noise:
            noise_notes.append((st.index, st.action, st.noise))
            row.append(Text(f"noise[{len(noise_notes)}]", style="magenta"))
        elif noise_w:
            row.append("")
        t.row(*row)
    if ex.steps:
        t.render(console)
    for k, (i, a, note) in enumerate(noise_notes, 1):
        console.print(Text(f"noise[{k}] step {i} {a.pretty()}: {note}", style="magenta"))
    if ex.mapping is not None:
        z_h = "⟨" + trace_str(ex.hl_trace) + "⟩"
        open_seg = [s for s in ex.segments if not s.complete]
        extra = f" and {open_seg[-1].hl_action.pretty()} in progress" if open_seg else ""
        console.print(Text.assemble(("z_h = ", "bold"), z_h, extra))
        if ex.hl_states:
            console.print(Text.assemble(("high-level state after z_h  ", "bold"), world_str(ex.hl_states[-1])))
        readings = [s for s in ex.segments if s.readings]
        if readings:
            console.print(Text("at the end of each high-level step: z_h, the belief, the actual world", style="bold"))
            for s in readings:
                parts = []
                for r in s.readings:
                    said = r.atom if r.z_h else f"¬{r.atom}"
                    if r.actual is None:
                        actual = "the trace does not determine the actual world"
                    elif r.actual == r.z_h:
                        actual = "the actual world agrees"
                    else:
                        actual = "but actually " + ("¬" if r.z_h else "") + r.atom
                    parts.append(f"{said} (B({r.atom}) = {short(r.belief)}, {actual})")
                console.print(Text(f"  {s.hl_action.pretty()} [{s.start}:{s.end}]: " + "; ".join(parts)))
        if ex.segmentations > 1:
            console.print(
                Text.assemble(
                    ("ambiguous:", "yellow"), f" {ex.segmentations} segmentations explain the trace; the others:"
                )
            )
            for alt in ex.alternatives:
                console.print(
                    "  "
                    + ", ".join(
                        f"{s.hl_action.pretty()} [{s.start}:{s.end}]" + ("" if s.complete else " (in progress)")
                        for s in alt
                    )
                )
        elif ex.segments:
            console.print("the segmentation is unique", style="dim")
        if ex.unexplained is not None:
            console.print(
                Text.assemble(("unexplained from step ", "red"), str(ex.unexplained.index), ": ", ex.unexplained.reason)
            )
            for d in ex.unexplained.details:
                console.print(f"  because {d}")
    for note in ex.notes:
        console.print(f"note: {note}", style="yellow")


def _actually(b: Belief | None) -> str:
    if b is None:
        return "–"
    if len(b.support) == 1:
        return world_str(next(iter(b.support)))
    return belief_inline(b, limit=2)


# ---------------------------------------------------------------- verification


def verification(console: Console, v: object) -> None:
    from ..analysis.verify import Verification

    assert isinstance(v, Verification)

    def word(x: bool | None) -> Text:
        if x is None and v.errors:
            return Text("unknown (the exploration stopped at an error)", style="yellow")
        if x is None:
            return Text("no violation (bounded)", style="yellow")
        return Text("yes", style="bold green") if x else Text("no", style="bold red")

    console.print(Text.assemble(("verify-mapping ", "bold"), v.mapping))
    console.print(Text.assemble(("sound: ", "bold"), word(v.sound), ("   complete: ", "bold"), word(v.complete)))
    if v.threshold == 1:
        console.print("m-isomorphism by Know (θ = 1): every high-level atom known true or known false")
    else:
        th = short(v.threshold)
        console.print(
            f"θ-isomorphism, θ = {th}: each high-level atom believed (through m) to at least {th} to be as the "
            "high level says"
        )
    rep = (
        "support abstraction (exact: the refinements' conditions are Know-based)"
        if v.representation == "support"
        else "beliefs with weights"
    )
    console.print(
        f"explored {v.pairs} pair{'s' if v.pairs != 1 else ''} of high-level state and low-level belief, "
        f"{v.hl_actions} ground high-level action{'s' if v.hl_actions != 1 else ''}, {v.ll_states} low-level "
        f"states in their refinements; {rep}"
    )
    if v.errors:
        console.print("the exploration stopped: the theories break a rule of the semantics", style="bold red")
        diagnostics(console, v.errors, v.sources)
    elif v.bounded:
        margin = f"; the smallest belief margin above θ seen is {short(v.margin)}" if v.margin is not None else ""
        console.print(
            Text.assemble(
                ("bounded", "yellow"),
                f" ({v.bound_reason}): the verdict holds for the pairs explored, most likely first, to high-level "
                f"depth {v.depth} ({v.expanded} pairs expanded); {v.queued} pair{'s' if v.queued != 1 else ''} found "
                f"were not explored{margin}",
            )
        )
    elif v.margin is not None:
        console.print(f"the smallest belief margin above θ seen is {short(v.margin)}")
    if not v.errors:
        _action_errors(console, v)
    listed = v.all_violations if v.all_violations is not None else v.violations
    if not listed:
        return
    n = v.found
    groups = len(v.violations) + v.truncated
    head = f"{n} violation{'s' if n != 1 else ''}"
    if v.all_violations is None and n != groups:
        head += f", in {groups} group{'s' if groups != 1 else ''} by kind and high-level action (--all lists every one)"
    console.print(Text(head, style="bold red"))
    for k, x in enumerate(listed, 1):
        again = (
            f" (and {x.occurrences - 1} more of this kind and action; this witness is the shortest)"
            if x.occurrences > 1 and v.all_violations is None
            else ""
        )
        console.print(Text.assemble((f"[{k}] {x.kind}", "bold red"), ": ", x.message, (again, "dim")))
        for d in x.details:
            console.print(f"    {d}", markup=False)
        console.print(f"    high-level trace: ⟨{trace_str(x.hl_trace)}⟩")
        console.print(
            f"    low-level witness: ⟨{trace_str(x.ll_trace)}⟩"
            if x.ll_trace
            else "    low-level witness: ⟨⟩ (the initial belief)"
        )
        if x.ll_trace:
            replay = ", ".join(str(a) for a in x.ll_trace)
            console.print(
                Text(f"    replay: dsctl explain trace '{replay}' --map {v.mapping}", style="dim"), soft_wrap=True
            )
    if v.truncated and v.all_violations is None:
        console.print(f"… and {v.truncated} more group{'s' if v.truncated != 1 else ''} (see --all)", style="dim")


def _action_errors(console: Console, v: object) -> None:
    """The abstraction error per ground high-level action, as a small table."""
    from ..analysis.verify import Verification

    assert isinstance(v, Verification)
    if not v.action_errors:
        return
    if all(e.by_construction for e in v.action_errors):
        console.print("abstraction error: 0 for every action, by construction (θ = 1: what the agent knows is true)")
        return
    table = Table(box=None, padding=(0, 2, 0, 0), show_edge=False)
    table.add_column("action", style="bold")
    table.add_column("abstraction error", justify="right")
    table.add_column("largest after the high-level trace")
    for e in v.action_errors:
        if e.error is None:
            table.add_row(e.action.pretty(), "—", e.note or "")
            continue
        val = short(e.error)
        if e.unexplored:
            val += f" (+ ≤ {short(e.unexplored)} unexplored)"
        if e.by_construction:
            where = "0 by construction"
        elif e.error == 0:
            where = ""
        else:
            where = f"⟨{trace_str(e.hl_trace)}⟩"
        table.add_row(e.action.pretty(), val, where)
    console.print(
        "abstraction error: the probability that the refinement ends where a mapped atom is in fact not as the "
        "high level says"
    )
    console.print(table)
