"""The ``--json`` of a mapping's verification (``dsctl verify-mapping``) and of its input errors."""

from __future__ import annotations

from collections.abc import Sequence

from ...diagnostics import Diagnostic
from ...numbers import to_json
from . import SCHEMA_VERSION


def _violation_json(x: object) -> dict[str, object]:
    from ...analysis.verify import Violation

    assert isinstance(x, Violation)
    return {
        "kind": x.kind,
        "hl_trace": [str(a) for a in x.hl_trace],
        "ll_trace": [str(a) for a in x.ll_trace],
        "message": x.message,
        "details": x.details,
        "hl_action": str(x.hl_action) if x.hl_action is not None else None,
        "occurrences": x.occurrences,
        "atoms": [
            {
                "atom": mm.atom.replace(" ", ""),
                "high": mm.high,
                "belief": to_json(mm.belief),
                "holds_in": mm.holds_in,
                "worlds": mm.worlds,
                "against": [w.atom_list() for w in mm.against[:20]],
            }
            for mm in x.mismatches
        ],
    }


def verification_json(v: object) -> dict[str, object]:
    from ...analysis.verify import Verification

    assert isinstance(v, Verification)
    out: dict[str, object] = {
        "schema": SCHEMA_VERSION,
        "mapping": v.mapping,
        "threshold": to_json(v.threshold),
        "sound": v.sound,
        "complete": v.complete,
        "bounded": v.bounded,
        "bound": v.bound_reason,
        "representation": v.representation,
        "pairs": v.pairs,
        "pairs_expanded": v.expanded,
        "pairs_not_explored": v.queued,
        "depth": v.depth,
        "margin": to_json(v.margin),
        "hl_actions": v.hl_actions,
        "ll_states": v.ll_states,
        "actions": [
            {
                "action": str(e.action),
                "error": to_json(e.error),
                "error_by_construction": e.by_construction,
                "error_at": [str(a) for a in e.hl_trace],
                "error_unexplored": to_json(e.unexplored),
                "note": e.note,
            }
            for e in v.action_errors
        ],
        "violations": [_violation_json(x) for x in v.violations],
        "violations_not_listed": v.truncated,
        "violations_found": v.found,
        "errors": [d.to_json() for d in v.errors],
    }
    if v.all_violations is not None:
        out["all_violations"] = [_violation_json(x) for x in v.all_violations]
    return out


def verification_input_error_json(mapping: str, diags: Sequence[Diagnostic]) -> dict[str, object]:
    """verify-mapping could not start: the files have errors (exit status 2). No verdict."""
    return {
        "schema": SCHEMA_VERSION,
        "mapping": mapping,
        "sound": None,
        "complete": None,
        "violations": [],
        "errors": [d.to_json() for d in diags],
    }
