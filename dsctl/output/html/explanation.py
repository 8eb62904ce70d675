"""The HTML report of an explained trace (``dsctl explain --html``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import short
from .. import explain_text as say
from ..timeline import Timeline
from .charts import legend, timeline_svg
from .page import bullet_list, esc, page

if TYPE_CHECKING:
    from ...analysis.explain import Explanation


def explanation_report(ex: Explanation, t: Timeline, trace_name: str) -> str:
    """The HTML report of an explanation, with its timeline ``t`` (see timeline.from_explanation)."""
    tips: dict[str, str] = {}
    against = ex.program or "any sequence of refinements"
    head = (
        f'<h1>Explaining {esc(trace_name)}</h1><p class="dim">against {esc(against)}'
        + (f" through {esc(ex.mapping)}" if ex.mapping else "")
        + "</p>"
    )
    n = len(ex.trace)
    body = [head, f'<div class="verdict {esc(ex.status)}" id="verdict">']
    if ex.status == "complete":
        body.append(f'<b class="word">complete</b> — all {n} actions are a whole run of the program.')
    elif ex.status == "incomplete":
        body.append(
            f'<b class="word">incomplete</b> — the {n} actions are a valid beginning of a run, but the program '
            "would go on."
        )
        body.append(bullet_list(say.alternatives(ex.next_steps), "next it would: "))
        body.append(bullet_list([say.decision(d) for d in ex.why], "because "))
    else:
        f = ex.failure
        assert f is not None
        body.append(f'<b class="word">impossible</b> at step {f.index} ({esc(ex.trace[f.index].pretty())})')
        prefix = "because " if say.because(f) else ""
        body.append(bullet_list([say.reason(f)] + [prefix + d for d in say.details(f)]))
    if ex.status != "impossible":
        body.append(
            f'<div class="dim">probability that nature makes exactly these choices: {esc(short(ex.probability))}</div>'
        )
    body.append("</div>")
    if ex.mapping is not None:
        zh = ", ".join(a.pretty() for a in ex.hl_trace)
        open_seg = [s for s in ex.segments if not s.complete]
        extra = f" and {open_seg[-1].hl_action.pretty()} in progress" if open_seg else ""
        body.append(f'<p id="zh">z_h = <span class="trace">⟨{esc(zh)}⟩</span>{esc(extra)}')
        if ex.hl_states:
            body.append(f"; high-level state after it: <b>{esc(', '.join(ex.hl_states[-1].atom_list()))}</b>")
        if ex.segmentations > 1:
            body.append(f' <span class="note">(ambiguous: {ex.segmentations} segmentations)</span>')
        body.append("</p>")
        if ex.unexplained is not None:
            body.append(
                f'<p class="note">unexplained from step {ex.unexplained.index}: {esc(say.unexplained(ex.unexplained))}</p>'
            )
    body.append("<h2>Timeline</h2>" + legend())
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    noisy = [c for c in t.columns if c.noise or c.misread]
    if noisy:
        body.append('<h2>Noise</h2><table id="noise"><tr><th>step</th><th>action</th><th>what</th></tr>')
        for c in noisy:
            what = "; ".join(x for x in (c.noise and f"noise: {c.noise}", c.misread and f"misread: {c.misread}") if x)
            body.append(
                f'<tr><td class="num">{c.index}</td><td class="trace">{esc(c.action)}</td><td>{esc(what)}</td></tr>'
            )
        body.append("</table>")
    for note in ex.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    return page(f"dsctl: {trace_name}", "\n".join(body), tips)
