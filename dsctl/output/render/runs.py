"""A sampled run (``dsctl run``) and the summary of many (``run --samples``): the trace with the
belief after each action, run lengths, confidence intervals, the most frequent traces."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...numbers import short
from ...semantics.world import World
from .layout import WORLD_WIDTH, distribution_chart, rest_width, segments_of_run, trace_grid, widest, zh_cells
from .worlds import belief_inline, trace_str, world_str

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
    how = (
        "given"
        if given_world
        else (f"drawn from the initial belief, seed {seed}" if seed is not None else "drawn from the initial belief")
    )
    console.print(Text.assemble(("true initial world  ", "bold"), world_str(r.initial_world), (f"  ({how})", "dim")))
    console.print(Text.assemble(("initial belief      ", "bold"), belief_inline(r.initial_belief)))
    if hl:
        console.print(Text.assemble(("high-level state    ", "bold"), world_str(r.hl_initial)))  # type: ignore[arg-type]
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
        for m in r.misreads:
            console.print(Text.assemble(("misread: ", "bold red"), m.describe()))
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
    freq = s.misread_frequency()
    if freq is not None and n:
        console.print(
            f"misread in {s.misread_runs} runs ({100 * freq.value:.1f}%), "
            f"95% Wilson interval [{short(freq.low)}, {short(freq.high)}]"
        )
        console.print(
            "note: misread = z_h reads a mapped atom otherwise than the true world at the end of some high-level step",
            style="dim",
        )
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


def _intervals(console: Console, iv: Intervals, n: int) -> None:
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
    from ...analysis.confidence import wilson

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
