"""The HTML report of ``check-property --html``: the property table (each property, its value with
its bounds, its verdict) and the witnesses, in the terminal's words (:mod:`dsctl.output.phrases`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import phrases as say
from .lines import para, table
from .page import esc, page

if TYPE_CHECKING:
    from ...analysis.properties import PropertyResult


def properties_report(
    results: list[PropertyResult], program: str, bound_hit: str | None, mapping: str | None = None
) -> str:
    body = [f"<h1>properties of {esc(program)}</h1>"]
    rows = [(r.property.text, say.property_value(r), str(say.property_verdict(r))) for r in results]
    body.append(table(rows, id="properties", header=("property", "value", "verdict"), mono=(0,)))
    if any(r.unexplored for r in results):
        note = say.PROPERTIES_NOTE_UNEXPLORED + (f"; exploration stopped at {bound_hit}" if bound_hit else "")
        body.append(para(note, cls="note"))
    witnesses = [(r, say.property_witness(r)) for r in results]
    if any(w for _, w in witnesses):
        body.append("<h2>Witnesses</h2>")
        for r, w in witnesses:
            if w is None:
                continue
            body.append(para(r.property.text, cls="trace"))
            body.append(para(w))
            rep = say.property_replay(r, program, mapping)
            if rep is not None:
                body.append(para(rep, cls="dim"))
    return page(f"dsctl: properties of {program}", "\n".join(body), {})
