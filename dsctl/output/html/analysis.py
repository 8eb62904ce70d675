"""The HTML report of the exact analysis (``run --enumerate --html``): the same sentences and
numbers as the terminal (:mod:`dsctl.output.phrases`), bounds and all, with the length distribution
as bars."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import short
from .. import phrases as say
from .charts import bars_svg
from .lines import inline, para, table
from .page import esc, page

if TYPE_CHECKING:
    from ...analysis.statistics import Analysis


def analysis_report(an: Analysis, program: str) -> str:
    """The HTML report of ``run --enumerate``: the numbers (with their bounds when exploration
    stopped), queries, the length distribution, the most likely traces and high-level traces."""
    tips: dict[str, str] = {}
    body = [f"<h1>{inline(say.analysis_title(program))}</h1>", '<div class="verdict" id="verdict">']
    body += [para(x) for x in say.analysis_head(an)]
    body.append(table(say.analysis_rows(an), id="numbers"))
    if an.misread is not None:
        body.append(para(say.MISREAD_NOTE, cls="dim"))
    body.append("</div>")
    if an.queries:
        body.append(f"<h2>{esc(say.QUERIES_TITLE)}</h2>")
        body.append(table(say.query_rows(an), id="queries"))
    for note in say.analysis_notes(an):
        body.append(para(note, cls="note"))
    if an.length_distribution or an.interrupted != "analysis":  # not computed when interrupted before it
        body.append('<h2>Run length (number of actions)</h2><div class="scroll" id="lengths">')
        body.append(bars_svg({k: float(v) for k, v in an.length_distribution.items()}, "len", tips))
        body.append("</div>")
    if an.length_tail:
        body.append(para(f"{float(an.length_tail):.2e} beyond the last length computed", cls="dim"))
    if an.hl_traces:
        body.append("<h2>High-level traces</h2>")
        body.append(table(say.hl_trace_rows(an), id="hl", header=("probability", "ends", "z_h"), num=(0,), mono=(2,)))
    if an.hl_stats:
        body.append("<h2>Low-level actions per high-level action</h2>")
        body.append("".join(para(x.strip()) for x in say.hl_stat_lines(an)))
    if an.traces:
        body.append(
            f"<h2>Most likely traces</h2>{para(say.traces_title(an), cls='dim')}"
            '<table id="traces"><tr><th>probability</th><th>length</th><th>trace</th></tr>'
        )
        top = max(float(tp.probability) for tp in an.traces) or 1.0
        for tp in an.traces:
            w = round(120 * float(tp.probability) / top)
            body.append(
                f'<tr><td class="num">{esc(short(tp.probability))} <svg width="124" height="10">'
                f'<rect width="{w}" height="10" fill="#2f6fb0"/></svg></td><td class="num">{len(tp.trace)}</td>'
                f'<td class="trace">⟨{esc(", ".join(str(a) for a in tp.trace))}⟩'
                f"{esc(say.trace_status(tp.status))}</td></tr>"
            )
        body.append("</table>")
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return page(f"dsctl: exact analysis of {program}", "\n".join(body), tips)
