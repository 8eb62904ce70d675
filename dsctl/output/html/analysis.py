"""The HTML report of the exact analysis (``run --enumerate --html``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import short
from .charts import bars_svg
from .page import esc, page

if TYPE_CHECKING:
    from ...analysis.statistics import Analysis


def analysis_report(an: Analysis, program: str) -> str:
    """The HTML report of ``run --enumerate``: the numbers, the length distribution, the most likely
    traces and high-level traces."""
    from ...analysis.statistics import Interval

    tips: dict[str, str] = {}

    def val(v: object) -> str:
        if isinstance(v, Interval):
            return short(v.min) if v.min == v.max else f"min {short(v.min)}, max {short(v.max)}"
        return "∞" if v is None else short(v)  # type: ignore[arg-type]

    body = [
        f"<h1>Exact analysis of {esc(program)}</h1>",
        f'<div class="verdict" id="verdict"><table>'
        f"<tr><th>termination probability</th><td>{esc(val(an.termination))}</td></tr>"
        f"<tr><th>stuck probability</th><td>{esc(val(an.stuck))}</td></tr>"
        f"<tr><th>expected number of actions</th><td>{esc(val(an.expected_actions))}</td></tr>"
        f"<tr><th>states, transitions</th><td>{an.states}, {an.transitions}</td></tr></table>",
    ]
    if an.bound_hit:
        body.append(f'<p class="note">bound hit ({esc(an.bound_hit)}): the numbers cover only the runs within it</p>')
    if an.interrupted == "analysis":
        body.append('<p class="note">partial result (interrupted during the analysis): see the notes below</p>')
    body.append("</div>")
    if an.length_distribution or an.interrupted != "analysis":  # not computed when interrupted before it
        body.append('<h2>Run length</h2><div class="scroll" id="lengths">')
        body.append(bars_svg({k: float(v) for k, v in an.length_distribution.items()}, "len", tips))
        body.append("</div>")
    if an.hl_traces:
        body.append('<h2>High-level traces</h2><table id="hl"><tr><th>probability</th><th>ends</th><th>z_h</th></tr>')
        for tr, p, how in an.hl_traces[:10]:
            body.append(
                f'<tr><td class="num">{esc(short(p))}</td><td>{esc(how)}</td>'
                f'<td class="trace">⟨{esc(", ".join(a.pretty() for a in tr))}⟩</td></tr>'
            )
        body.append("</table>")
    if an.traces:
        body.append(
            f'<h2>Most likely traces</h2><p class="dim">{len(an.traces)} shown, together {esc(short(an.trace_mass))}</p>'
            '<table id="traces"><tr><th>probability</th><th>length</th><th>trace</th></tr>'
        )
        top = max(float(tp.probability) for tp in an.traces) or 1.0
        for tp in an.traces:
            w = round(120 * float(tp.probability) / top)
            status = "" if tp.status == "terminated" else f" [{tp.status}]"
            body.append(
                f'<tr><td class="num">{esc(short(tp.probability))} <svg width="124" height="10">'
                f'<rect width="{w}" height="10" fill="#2f6fb0"/></svg></td><td class="num">{len(tp.trace)}</td>'
                f'<td class="trace">⟨{esc(", ".join(a.pretty() for a in tp.trace))}⟩{esc(status)}</td></tr>'
            )
        body.append("</table>")
    for note in an.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return page(f"dsctl: exact analysis of {program}", "\n".join(body), tips)
