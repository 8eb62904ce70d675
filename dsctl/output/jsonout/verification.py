"""The ``--json`` of a mapping's verification (``dsctl verify-mapping``) and of its input errors."""

from __future__ import annotations

from collections.abc import Sequence
from typing import assert_never

from ...analysis.verify import (
    EffectNotIsomorphic,
    LoopsSilently,
    NeverEnds,
    NotAlmostSurely,
    NotIsomorphic,
    PossFalse,
    Reason,
    Stuck,
    Verification,
    Violation,
)
from ...diagnostics import Diagnostic
from ...numbers import to_json
from .. import phrases as say
from .. import violations as words
from . import SCHEMA_VERSION


def _violation_json(x: Violation) -> dict[str, object]:
    return {
        "kind": x.kind,
        "hl_trace": [str(a) for a in x.hl_trace],
        "ll_trace": [str(a) for a in x.ll_trace],
        "message": words.message(x),
        "details": words.details(x),
        "hl_action": str(x.hl_action) if x.hl_action is not None else None,
        "occurrences": x.occurrences,
        "atoms": [
            {
                "atom": mm.atom.replace(" ", ""),
                "high": mm.high,
                "belief": to_json(mm.belief),
                "agree": to_json(mm.agree),
                "margin": to_json(mm.margin),
                "holds_in": mm.holds_in,
                "worlds": mm.worlds,
                "against": [w.atom_list() for w in mm.against[:20]],
                "against_weights": [to_json(p) for p in mm.weights[:20]] if mm.weights is not None else None,
            }
            for mm in x.mismatches
        ],
        "reason": _reason_json(x.reason),
    }


def _reason_json(r: Reason) -> dict[str, object]:
    """What makes the violation, by its ``type`` (docs/cli.md lists the fields of each)."""
    if isinstance(r, NotIsomorphic):
        return {"type": "not isomorphic", "hl_state": r.state.atom_list()}
    out: dict[str, object] = {"action": str(r.action)}
    if isinstance(r, PossFalse):
        out.update(type="not possible", hl_state=r.state.atom_list())
    elif isinstance(r, EffectNotIsomorphic):
        out.update(type="effect not isomorphic", hl_state=r.after.atom_list())
    elif isinstance(r, Stuck):
        out.update(type="stuck", attempt=str(r.attempt) if r.attempt is not None else None, blocked=r.blocked)
    elif isinstance(r, LoopsSilently):
        out.update(type="loops without acting", cause=r.cause)
    elif isinstance(r, NeverEnds):
        loop = [str(a) for a in r.loop] if r.loop is not None else None
        out.update(type="never ends", loop=loop, loop_closes=r.closes)
    elif isinstance(r, NotAlmostSurely):
        out.update(type="not almost surely")
    else:
        assert_never(r)
    out["world"] = r.world.atom_list()
    return out


def verification_json(v: Verification) -> dict[str, object]:
    out: dict[str, object] = {
        "schema": SCHEMA_VERSION,
        "mapping": v.mapping,
        "threshold": to_json(v.threshold),
        "sound": v.sound,
        "complete": v.complete,
        "verdict": str(say.verification_verdict(v)),  # the terminal's sentences
        "sentences": _sentences(v),
        "bounded": v.bounded,
        "bound": v.bound_reason,
        "bounds": list(v.bounds),
        "epsilon": v.epsilon,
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
                "error_introduced": to_json(e.introduced),
                "error_inherited": to_json(e.inherited),
                "error_bounded": e.bounded,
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


def _sentences(v: Verification) -> list[str]:
    """The terminal's sentences under the verdict: θ, what was explored, the bound or the margin, and
    what the abstraction error is."""
    out = [say.threshold_line(v), say.explored_line(v)]
    bound = say.bound_line(v)
    if bound is not None:
        out.append(str(bound))
    head = say.error_head(v)
    if head is not None:
        out.append(head)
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
