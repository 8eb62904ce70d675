"""An explained trace (``dsctl explain``): the verdict and why, z_h beside z_l with the belief
after every step, the noise, misreadings and the segmentation."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.text import Text

from ... import core as C
from ...numbers import short
from ...semantics.belief import Belief
from .. import explain_text as say
from .layout import WORLD_WIDTH, rest_width, trace_grid, widest, zh_cells
from .worlds import belief_inline, trace_str, world_str

if TYPE_CHECKING:
    from ...analysis.explain import Explanation


def explanation(console: Console, ex: Explanation, trace_name: str) -> None:
    """A trace's verdict and why, z_h beside z_l with the belief after every step, and the noise."""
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
        console.print(f"  next it would: {', '.join(say.alternatives(ex.next_steps)) or 'nothing'}")
        for d in ex.why:
            console.print(f"  because {say.decision(d)}")
    else:
        f = ex.failure
        assert f is not None
        console.print(
            Text.assemble(("verdict: impossible", style), f" at step {f.index} ({ex.trace[f.index].pretty()})")
        )
        console.print(f"  {say.reason(f)}")
        for line in say.details(f):
            console.print(f"  because {line}" if say.because(f) else f"  {line}")
    for m in ex.misread:
        said = m.atom if m.z_h else f"¬{m.atom}"
        really = f"¬{m.atom}" if m.z_h else m.atom
        where = f"after step {m.step}" if m.step >= 0 else "initially"
        console.print(
            Text.assemble(
                ("misread: ", "bold red"),
                f"z_h reads {said} {where} (at the end of {m.hl_action.pretty()}), believed {short(m.belief)}, "
                f"but actually {really}" + (f": {say.cause(m)}" if m.cause else ""),
            )
        )
    if ex.status != "impossible":
        console.print(f"probability that nature makes exactly these choices: {short(ex.probability)}", style="dim")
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
        console.print(Text(f"noise[{k}] step {i} {a.pretty()}: {note}", style="magenta"))
    if ex.mapping is not None:
        z_h = "⟨" + trace_str(ex.hl_trace) + "⟩"
        open_seg = [s for s in ex.segments if not s.complete]
        extra = f" and {open_seg[-1].hl_action.pretty()} in progress" if open_seg else ""
        console.print(Text.assemble(("z_h = ", "bold"), z_h, extra))
        if ex.hl_blocked is not None:
            console.print(Text(ex.hl_blocked.describe(), style="bold red"))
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
                Text.assemble(
                    ("unexplained from step ", "red"), str(ex.unexplained.index), ": ", say.unexplained(ex.unexplained)
                )
            )
            for line in say.details(ex.unexplained):
                console.print(f"  because {line}")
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
