"""The HTML report of an explained trace (``dsctl explain --html``): the terminal's sentences
(:mod:`dsctl.output.phrases`) above the timeline, the misreadings in the verdict box and on the z_h
band."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import phrases as say
from ..timeline import Timeline
from .charts import legend, timeline_svg
from .lines import inline, items, para
from .page import esc, page

if TYPE_CHECKING:
    from ...analysis.explain import Explanation


def explanation_report(ex: Explanation, t: Timeline, trace_name: str) -> str:
    """The HTML report of an explanation, with its timeline ``t`` (see timeline.from_explanation)."""
    tips: dict[str, str] = {}
    body = [
        f"<h1>{inline(say.explanation_title(ex, trace_name))}</h1>",
        f'<div class="verdict {esc(ex.status)}" id="verdict">',
        para(say.verdict(ex)),
        items(say.verdict_reasons(ex)),
    ]
    if ex.misread:
        body.append(f'<div id="misread">{items(say.misread(m) for m in ex.misread)}</div>')
    chance = say.nature_probability(ex)
    if chance is not None:
        body.append(para(chance, cls="dim"))
    body.append("</div>")
    if ex.mapping is not None:
        body.append(para(say.zh_line(ex), id="zh"))
        blocked = say.hl_blocked_line(ex)
        if blocked is not None:
            body.append(para(blocked, id="hl-blocked"))
        state = say.hl_state_line(ex)
        if state is not None:
            body.append(para(state))
        readings = say.reading_lines(ex)
        if readings:
            body.append(f'<div id="readings">{para(say.READINGS_TITLE)}{items(readings)}</div>')
        body += [para(x) for x in say.segmentation_lines(ex) + say.unexplained_lines(ex)]
    body.append("<h2>Timeline</h2>" + legend())
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    noisy = [c for c in t.columns if c.noise]
    if noisy:
        body.append('<h2>Noise</h2><table id="noise"><tr><th>step</th><th>action</th><th>what</th></tr>')
        for k, c in enumerate(noisy, 1):
            body.append(
                f'<tr><td class="num">{c.index}</td><td class="trace">{esc(c.action)}</td>'
                f"<td>{esc(say.noise_note(k, c.index, c.action, c.noise or ''))}</td></tr>"
            )
        body.append("</table>")
    for note in ex.notes:
        body.append(para(f"note: {note}", cls="note"))
    return page(f"dsctl: {trace_name}", "\n".join(body), tips)
