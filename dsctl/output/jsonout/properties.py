"""The ``--json`` of ``check-property``: one result per property, its value with its proven upper
bound, and for a bounded property whether it holds."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import to_json
from . import SCHEMA_VERSION, compact

if TYPE_CHECKING:
    from ...analysis.properties import PropertyResult


def property_json(r: PropertyResult) -> dict[str, object]:
    from ...analysis.statistics import Interval

    out: dict[str, object] = {"property": r.property.text}
    if isinstance(r.value, Interval):
        top = r.at_most if isinstance(r.at_most, Interval) else Interval(None, None)  # type: ignore[arg-type]
        out["value"] = {"min": to_json(r.value.min), "max": to_json(r.value.max)}
        out["min_at_most"] = to_json(top.min)
        out["max_at_most"] = to_json(top.max)
    else:
        out["value"] = to_json(r.value)
        out["value_at_most"] = to_json(r.at_most)
    out["bounded"] = r.property.bounded
    out["holds"] = r.holds
    out["exact"] = r.exact
    out["unexplored"] = r.unexplored
    w = r.witness
    out["witness"] = (
        None
        if w is None
        else {
            "trace": [compact(str(a)) for a in w.trace],
            "probability": to_json(w.probability),
            "satisfies": w.satisfies,
            "ends": w.ends,
        }
    )
    return out


def properties_json(results: list[PropertyResult], program: str, bound_hit: str | None) -> dict[str, object]:
    return {
        "schema": SCHEMA_VERSION,
        "program": program,
        "results": [property_json(r) for r in results],
        "bound_hit": bound_hit,
    }
