"""A sampled run (``dsctl run``) and the summary of many (``run --samples``): the trace with the
belief after each action, run lengths, confidence intervals, the most frequent traces."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...semantics.world import World
from .. import phrases as words
from .layout import WORLD_WIDTH, distribution_chart, rest_width, segments_of_run, trace_grid, widest, zh_cells
from .lines import text
from .worlds import belief_inline, world_str

if TYPE_CHECKING:
    from ...analysis.sampling import Run, SampleSummary
    from ...analysis.shards import Intervals


def run(
    console: Console,
    r: Run,
    *,
    intents: dict[str, list[str]] | None = None,
    show_world: bool = True,
    seed: int | None = None,
    given_world: bool = False,
) -> None:
    """One sampled run: the trace with the belief after each action, the high-level actions beside
    the low-level segments that refine them, and how the run ended."""
    hl = r.hl_initial is not None
    for x in words.run_head(r, seed, given_world):
        console.print(text(x))
    t, widths = trace_grid(hl, [s.action for s in r.steps], "z_l" if hl else "action")
    if show_world:
        widths.append(min(WORLD_WIDTH, max(10, widest(world_str(s.world) for s in r.steps))))
        t.column("true world", widths[-1])
    t.column("belief after", rest_width(console, widths, 1))
    segs = segments_of_run(r.steps) if hl else [(None, 0, len(r.steps))]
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
    console.print(text(words.run_outcome(r)))
    reason = words.run_reason(r)
    if reason is not None:
        console.print(f"  {reason}", style="red" if r.status == "stuck" else "")
    if hl:
        console.print(text(words.run_zh(r)))
        final = words.run_final(r)
        if final is not None:
            console.print(text(final))
        for m in words.run_misreads(r):
            console.print(text(m))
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


def samples(console: Console, s: SampleSummary, top: int = 5) -> None:
    n = s.runs
    iv = s.intervals
    console.print(text(words.samples_head(s)))
    lengths = words.samples_lengths(s)
    if lengths is not None:
        console.print(lengths)
        distribution_chart(console, {k: v / n for k, v in s.lengths.items()})
    for k, said in enumerate(words.samples_misread(s)):
        console.print(said, style="dim" if k else "")
    if iv is not None:
        _intervals(console, iv, n)
    _frequent(console, "most frequent traces", "trace", s.traces, n, top, iv is not None)
    if s.hl_traces:
        _frequent(console, "high-level traces", "z_h", s.hl_traces, n, top, iv is not None)


def _intervals(console: Console, iv: Intervals, n: int) -> None:
    console.print(Text(words.INTERVALS_TITLE, style="bold"))
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column("what")
    t.add_column("estimate", justify="right")
    t.add_column("interval")
    for what, estimate, interval in words.interval_rows(iv, n):
        t.add_row(what, estimate, Text(interval))  # never read as markup: it is in brackets
    console.print(t)
    done = words.precision_line(iv, n)
    if done is not None:
        console.print(text(done))


def _frequent(console: Console, title: str, column: str, counts: object, n: int, top: int, ci: bool = False) -> None:
    console.print(Text(title, style="bold"))
    t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    t.add_column("runs", justify="right")
    t.add_column("share", justify="right")
    if ci:
        t.add_column("95% interval")
    t.add_column(column, overflow="fold")
    for row in words.frequent_rows(counts, n, top, ci):
        t.add_row(*row)
    console.print(t)
