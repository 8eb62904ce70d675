"""The HTML reports of a sampled run (``dsctl run --html``) and of many (``run --samples --html``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import short
from ..timeline import Timeline
from .charts import bars_svg, legend, timeline_svg
from .page import bullet_list, esc, page

if TYPE_CHECKING:
    from ...analysis.sampling import Run, SampleSummary


def run_report(r: Run, t: Timeline, program: str, seed: int | None) -> str:
    """The HTML report of one sampled run."""
    tips: dict[str, str] = {}
    cls = (
        "complete" if r.status == "terminated" else "impossible" if r.status in ("stuck", "diverged") else "incomplete"
    )
    words = {
        "terminated": "terminated",
        "stuck": "stuck",
        "diverged": "runs for ever without acting",
        "limit": "stopped at the action limit",
    }
    body = [
        f"<h1>A run of {esc(program)}</h1>",
        f'<p class="dim">true initial world {esc(", ".join(r.initial_world.atom_list()) or "{}")}'
        + (f", seed {seed}" if seed is not None else "")
        + "</p>",
        f'<div class="verdict {cls}" id="verdict"><b class="word">{esc(words[r.status])}</b> after {len(r.steps)} '
        f"actions; probability of this run {esc(short(r.probability))}",
        bullet_list([r.reason] if r.reason else []),
        "</div>",
    ]
    if r.hl_initial is not None:
        zh = ", ".join(a.pretty() for a in r.hl_trace())
        body.append(f'<p id="zh">z_h = <span class="trace">⟨{esc(zh)}⟩</span></p>')
        if r.misreads:
            body.append('<div id="misread">' + bullet_list([f"misread: {m.describe()}" for m in r.misreads]) + "</div>")
    body.append("<h2>Timeline</h2>" + legend())
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    for note in r.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    return page(f"dsctl: a run of {program}", "\n".join(body), tips)


def samples_report(s: SampleSummary, program: str, top: int = 5) -> str:
    """The HTML report of ``run --samples``: the outcomes, the length distribution, the frequent traces."""
    tips: dict[str, str] = {}
    n = s.runs
    body = [
        f"<h1>{n} sampled runs of {esc(program)}</h1>",
        '<div class="verdict" id="verdict">'
        + ", ".join(f"{esc(k)} {v}" for k, v in sorted(s.status.items()) if v)
        + (f" (seed {s.seed})" if s.seed is not None else "")
        + "</div>",
        *(_misread_line(s) if n else []),
        '<h2>Run length</h2><div class="scroll" id="lengths">',
        bars_svg({k: v / n for k, v in s.lengths.items()} if n else {}, "len", tips),
        "</div>",
        '<h2>Most frequent traces</h2><table id="traces"><tr><th>runs</th><th>trace</th></tr>',
    ]
    for tr, c in s.traces.most_common(top):
        body.append(f'<tr><td class="num">{c}</td><td class="trace">⟨{esc(", ".join(tr))}⟩</td></tr>')
    body.append("</table>")
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return page(f"dsctl: samples of {program}", "\n".join(body), tips)


def _misread_line(s: SampleSummary) -> list[str]:
    freq = s.misread_frequency()
    if freq is None:
        return []
    return [
        f'<p id="misread">misread in {s.misread_runs} runs ({100 * freq.value:.1f}%), 95% Wilson interval '
        f"[{esc(short(freq.low))}, {esc(short(freq.high))}] (z_h reads a mapped atom otherwise than the true "
        "world at the end of some high-level step)</p>"
    ]
