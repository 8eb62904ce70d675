"""The HTML report of a mapping's verification (``verify-mapping --html``)."""

from __future__ import annotations

from collections.abc import Sequence

from ...analysis.verify import Verification
from ...numbers import short
from .. import violations as words
from ..render.worlds import trace_str
from ..timeline import Timeline
from .charts import legend, timeline_svg
from .page import bullet_list, esc, page


def verification_report(v: Verification, witnesses: Sequence[Timeline | None]) -> str:
    """The HTML report of verify-mapping: the verdict, and each violation with its low-level witness
    as a timeline (``witnesses[k]`` for ``v.violations[k]``)."""
    tips: dict[str, str] = {}

    def word(x: bool | None) -> str:
        return "bounded" if x is None else "yes" if x else "no"

    body = [
        f"<h1>verify-mapping {esc(v.mapping)}</h1>",
        f'<div class="verdict {"ok" if v.ok else "no"}" id="verdict"><b class="word">sound: {word(v.sound)}, '
        f'complete: {word(v.complete)}</b><div class="dim">explored {v.pairs} pairs, {v.hl_actions} ground '
        f"high-level actions, {v.ll_states} low-level states</div>",
    ]
    if v.bounded:
        body.append(f'<p class="note">the answer is bounded ({esc(", ".join(v.bounds or [v.bound_reason or ""]))})</p>')
    body.append("</div>")
    body.append(_action_errors(v))
    for k, (x, t) in enumerate(zip(v.violations, witnesses), 1):
        body.append(
            f'<h2 id="violation-{k}">[{k}] {esc(x.kind)}</h2><p>{esc(words.message(x))}</p>{bullet_list(words.details(x))}'
        )
        body.append(
            f'<p>high-level trace: <span class="trace">⟨{esc(", ".join(a.pretty() for a in x.hl_trace))}⟩</span></p>'
        )
        if t is not None and t.columns:
            body.append(f'<div class="scroll">{timeline_svg(t, tips, key=f"v{k}")}</div>')
        else:
            body.append('<p class="dim">low-level witness: ⟨⟩ (the initial belief)</p>')
    if v.violations:
        body.insert(3, legend())
    body.append('<div id="info">hover over a step for its exact values</div>')
    return page(f"dsctl: verify-mapping {v.mapping}", "\n".join(body), tips)


def _action_errors(v: Verification) -> str:
    """The abstraction error per ground high-level action, as the terminal shows it."""
    if not v.action_errors:
        return ""
    rows = []
    for e in v.action_errors:
        if e.error is None:
            cells = ["—", "", "", e.note or ""]
        else:
            val = ("at least " if e.bounded else "") + short(e.error)
            if e.unexplored:
                val += f" (+ ≤ {short(e.unexplored)} unexplored)"  # the terminal's column "unexplored"
            where = "0 by construction" if e.by_construction else "" if e.error == 0 else f"⟨{trace_str(e.hl_trace)}⟩"
            cells = [val, *(short(x) if x is not None else "" for x in (e.introduced, e.inherited)), where]
        rows.append(f"<tr><td>{esc(e.action.pretty())}</td>" + "".join(f"<td>{esc(c)}</td>" for c in cells) + "</tr>")
    head = (
        "<tr><th>action</th><th>abstraction error</th><th>introduced</th><th>inherited</th>"
        "<th>largest after the high-level trace</th></tr>"
    )
    return f'<h2 id="errors">abstraction error</h2><table class="errors">{head}{"".join(rows)}</table>'
