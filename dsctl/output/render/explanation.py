"""An explained trace (``dsctl explain``): the verdict and why, z_h beside z_l with the belief
after every step, the noise, misreadings and the segmentation."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.text import Text

from ... import core as C
from ...semantics.belief import Belief
from .. import explain_text as say
from .. import phrases as words
from .layout import WORLD_WIDTH, rest_width, trace_grid, widest, zh_cells
from .lines import text
from .worlds import belief_inline, world_str

if TYPE_CHECKING:
    from ...analysis.explain import Explanation


def explanation(console: Console, ex: Explanation, trace_name: str) -> None:
    """A trace's verdict and why, z_h beside z_l with the belief after every step, and the noise."""
    console.print(text(words.explanation_title(ex, trace_name)))
    console.print(text(words.verdict(ex)))
    for x in words.verdict_reasons(ex):
        console.print(f"  {x}")
    for m in ex.misread:
        console.print(text(words.misread(m)))
    chance = words.nature_probability(ex)
    if chance is not None:
        console.print(chance, style="dim")
    hl = ex.mapping is not None and (bool(ex.segments) or ex.unexplained is not None)
    ws = [st.worlds for st in ex.steps]
    t, widths = trace_grid(hl, [st.action for st in ex.steps], "z_l")
    widths.append(min(WORLD_WIDTH, max(8, widest(_actually(st.worlds) for st in ex.steps))))
    t.column("actually", widths[-1])
    noise_w = max((len(f"noise[{k}]") for k in range(1, sum(1 for st in ex.steps if st.noise) + 1)), default=0)
    t.column("belief after", rest_width(console, widths + [noise_w], 1))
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
            noise_notes.append((st.index, st.action, say.noise(st.noise)))
            row.append(Text(f"noise[{len(noise_notes)}]", style="magenta"))
        elif noise_w:
            row.append("")
        t.row(*row)
    if ex.steps:
        t.render(console)
    for k, (i, a, note) in enumerate(noise_notes, 1):
        console.print(Text(words.noise_note(k, i, a.pretty(), note), style="magenta"))
    if ex.mapping is not None:
        console.print(text(words.zh_line(ex)))
        blocked = words.hl_blocked_line(ex)
        if blocked is not None:
            console.print(text(blocked))
        state = words.hl_state_line(ex)
        if state is not None:
            console.print(text(state))
        readings = words.reading_lines(ex)
        if readings:
            console.print(Text(words.READINGS_TITLE, style="bold"))
            for r in readings:
                console.print(Text(f"  {r}"))
        for said in words.segmentation_lines(ex) + words.unexplained_lines(ex):
            console.print(text(said))
    for note in ex.notes:
        if ex.hl_blocked is not None and note == ex.hl_blocked.describe():
            continue  # said under z_h
        console.print(f"note: {note}", style="yellow")


def _actually(b: Belief | None) -> str:
    if b is None:
        return "–"
    if len(b.support) == 1:
        return world_str(next(iter(b.support)))
    return belief_inline(b, limit=2)
