"""The HTML report of a mapping's verification (``verify-mapping --html``): the terminal's
sentences (:mod:`dsctl.output.phrases`): the verdict, θ, what was explored, the bound and the
margin, the abstraction error per action, and each violation with its witness, as a timeline."""

from __future__ import annotations

from collections.abc import Sequence

from ...analysis.verify import Verification, Violation
from ...diagnostics import format_diagnostic
from .. import phrases as say
from .. import violations as words
from ..timeline import Timeline
from .charts import legend, timeline_svg
from .lines import inline, items, para, table
from .page import esc, page

TIMELINES = 50  # violations drawn with their witness as a timeline (the rest: the witness in words)


def listed_violations(v: Verification) -> list[Violation]:
    """The violations the report lists, as the terminal does: every one with --all, else one per group."""
    return v.all_violations if v.all_violations is not None else v.violations


def verification_report(v: Verification, witnesses: Sequence[Timeline | None]) -> str:
    """The HTML report of verify-mapping: the verdict, and each violation with its low-level witness
    as a timeline (``witnesses[k]`` for ``listed_violations(v)[k]``, the first TIMELINES of them)."""
    tips: dict[str, str] = {}
    body = [
        f"<h1>{inline(say.verification_title(v))}</h1>",
        f'<div class="verdict {"ok" if v.ok else "no"}" id="verdict">',
        para(say.verification_verdict(v)),
        para(say.threshold_line(v), id="threshold"),
        para(say.explored_line(v), cls="dim"),
    ]
    if v.errors:
        body.append(para(say.ERRORS_LINE, cls="note"))
        body.append(
            '<pre class="trace">' + esc("\n".join(format_diagnostic(d, sources=v.sources) for d in v.errors)) + "</pre>"
        )
    bound = say.bound_line(v)
    if bound is not None:
        body.append(para(bound, id="bound"))
    body.append("</div>")
    head = say.error_head(v)
    if head is not None:
        body.append(f"<h2>Abstraction error</h2>{para(head)}")
        if head != say.ERROR_BY_CONSTRUCTION:
            columns = say.error_columns(v.action_errors)
            numeric = tuple(range(1, len(columns) - 1))
            body.append(
                table(
                    say.error_rows(v.action_errors), id="errors", header=columns, num=numeric, mono=(len(columns) - 1,)
                )
            )
            note = say.error_note(v.action_errors)
            if note is not None:
                body.append(para(note, cls="dim"))
    vhead = say.violations_head(v)
    if vhead is not None:
        body.append(f"<h2>{esc(vhead)}</h2>")
        body.append(legend())
    for k, x in enumerate(listed_violations(v), 1):
        t = witnesses[k - 1] if k - 1 < len(witnesses) else None
        body.append(
            f'<h2 id="violation-{k}">{esc(say.violation_title(k, x))}</h2>'
            f'<p>{esc(words.message(x))}<span class="dim">{esc(say.violation_again(v, x))}</span></p>'
            f"{items(say.violation_lines(v, x))}"
        )
        again = say.replay(v, x)
        if again is not None:
            body.append(para(again, cls="dim trace"))
        if t is not None and t.columns:
            body.append(f'<div class="scroll">{timeline_svg(t, tips, key=f"v{k}")}</div>')
    more = say.truncated_line(v)
    if more is not None:
        body.append(para(more, cls="dim"))
    body.append('<div id="info">hover over a step for its exact values</div>')
    return page(f"dsctl: verify-mapping {v.mapping}", "\n".join(body), tips)
