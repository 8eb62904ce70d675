"""The HTML reports of a sampled run (``dsctl run --html``) and of many (``run --samples --html``),
in the terminal's sentences (:mod:`dsctl.output.phrases`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import phrases as say
from ..timeline import Timeline
from .charts import bars_svg, legend, timeline_svg
from .lines import items, para, table
from .page import esc, page

if TYPE_CHECKING:
    from ...analysis.sampling import Run, SampleSummary


def run_report(r: Run, t: Timeline, program: str, seed: int | None, given_world: bool = False) -> str:
    """The HTML report of one sampled run."""
    tips: dict[str, str] = {}
    cls = (
        "complete" if r.status == "terminated" else "impossible" if r.status in ("stuck", "diverged") else "incomplete"
    )
    reason = say.run_reason(r)
    body = [
        f"<h1>A run of {esc(program)}</h1>",
        *(para(x) for x in say.run_head(r, seed, given_world)),
        f'<div class="verdict {cls}" id="verdict">',
        para(say.run_outcome(r)),
        items([reason] if reason else []),
        "</div>",
    ]
    if r.hl_initial is not None:
        body.append(para(say.run_zh(r), id="zh"))
        final = say.run_final(r)
        if final is not None:
            body.append(para(final))
        misreads = say.run_misreads(r)
        if misreads:
            body.append('<div id="misread">' + "".join(para(m) for m in misreads) + "</div>")
    body.append("<h2>Timeline</h2>" + legend(misread=False))
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    for note in r.notes:
        body.append(para(f"note: {note}", cls="note"))
    return page(f"dsctl: a run of {program}", "\n".join(body), tips)


def samples_report(s: SampleSummary, program: str, top: int = 5) -> str:
    """The HTML report of ``run --samples``: the outcomes, the confidence intervals, the length
    distribution, the most frequent traces and high-level traces."""
    tips: dict[str, str] = {}
    n = s.runs
    iv = s.intervals
    body = [
        f"<h1>Sampled runs of {esc(program)}</h1>",
        '<div class="verdict" id="verdict">',
        para(say.samples_head(s)),
    ]
    lengths = say.samples_lengths(s)
    if lengths is not None:
        body.append(para(lengths))
    misread = say.samples_misread(s)
    if misread:
        body.append(para(misread[0], id="misread"))
        body.append(para(misread[1], cls="dim"))
    if iv is not None:
        body.append(para(say.INTERVALS_TITLE))
        body.append(table(say.interval_rows(iv, n), id="intervals", num=(1,)))
        done = say.precision_line(iv, n)
        if done is not None:
            body.append(para(done))
    body.append("</div>")
    body.append('<h2>Run length</h2><div class="scroll" id="lengths">')
    body.append(bars_svg({k: v / n for k, v in s.lengths.items()} if n else {}, "len", tips))
    body.append("</div>")
    ci = iv is not None
    header = ["runs", "share"] + (["95% interval"] if ci else [])
    body.append("<h2>Most frequent traces</h2>")
    body.append(
        table(
            say.frequent_rows(s.traces, n, top, ci),
            id="traces",
            header=header + ["trace"],
            num=(0, 1),
            mono=(len(header),),
        )
    )
    if s.hl_traces:
        body.append("<h2>High-level traces</h2>")
        body.append(
            table(
                say.frequent_rows(s.hl_traces, n, top, ci),
                id="hl",
                header=header + ["z_h"],
                num=(0, 1),
                mono=(len(header),),
            )
        )
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return page(f"dsctl: samples of {program}", "\n".join(body), tips)
