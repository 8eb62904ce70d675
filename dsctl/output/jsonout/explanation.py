"""The ``--json`` of an explained trace (``dsctl explain``)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from ... import core as C
from ...numbers import Num, to_json
from .. import explain_text as say
from .. import phrases as words
from . import SCHEMA_VERSION, belief_json, ground

if TYPE_CHECKING:
    from ...analysis.explain import Alternative, DecisionReason, Explanation, Failure, Noise, WorldWeight

WORLDS_LISTED = 20  # of the worlds where a Know(phi) fails, the most likely


def explanation_json(ex: Explanation) -> dict[str, object]:
    exact = ex.initial_belief.exact
    return {
        "schema": SCHEMA_VERSION,
        "status": ex.status,
        "verdict": str(words.verdict(ex)),  # the terminal's sentences
        "verdict_reasons": words.verdict_reasons(ex),
        "stopped": ex.stopped,
        "program": ex.program,
        "mapping": ex.mapping,
        "trace": [str(a) for a in ex.trace],
        "probability": to_json(ex.probability),
        "initial_belief": belief_json(ex.initial_belief),
        "steps": [
            {
                "index": st.index,
                "action": str(st.action),
                "belief": belief_json(st.belief),
                "worlds": belief_json(st.worlds) if st.worlds is not None else None,
                "noise": say.noise(st.noise) if st.noise is not None else None,
                "noise_reason": noise_json(st.noise, exact),
                "hl_action": str(st.tag) if st.tag is not None else None,
            }
            for st in ex.steps
        ],
        "next": say.alternatives(ex.next_steps),
        "options": [option_json(a) for a in ex.next_steps],
        "why": [say.decision(d) for d in ex.why],
        "decisions": [decision_json(d) for d in ex.why],
        "hl_trace": [str(a) for a in ex.hl_trace],
        "segments": [
            {
                "hl_action": str(s.hl_action),
                "start": s.start,
                "end": s.end,
                "complete": s.complete,
                # at the segment's end: the degree of belief in each mapped atom, and whether the actual
                # world agrees with z_h on all of them (null: the trace does not determine it)
                "belief": {r.atom: to_json(r.belief) for r in s.readings},
                "actual_agrees": s.actual_agrees,
            }
            for s in ex.segments
        ],
        "segmentations": ex.segmentations,
        "alternatives": [
            [{"hl_action": str(s.hl_action), "start": s.start, "end": s.end, "complete": s.complete} for s in alt]
            for alt in ex.alternatives
        ],
        "failure": failure_json(ex.failure, exact),
        "unexplained": failure_json(ex.unexplained, exact, unexplained=True),
        "hl_states": [w.atom_list() for w in ex.hl_states],
        "notes": ex.notes,
        # z_h is not executable at the high level: the first action whose precondition fails there
        "hl_executable": None if ex.mapping is None else ex.hl_blocked is None,
        "hl_not_possible": None
        if ex.hl_blocked is None
        else {
            "index": ex.hl_blocked.index,
            "hl_action": str(ex.hl_blocked.hl_action),
            "state": ex.hl_blocked.state.atom_list(),
            "complete": ex.hl_blocked.complete,
        },
        "actual_world_known": ex.actual_known,
        "misread": [
            {
                "segment": m.segment,
                "hl_action": str(m.hl_action),
                "step": m.step,
                "atom": m.atom,
                "z_h": m.z_h,
                "belief": to_json(m.belief),
                "actual": not m.z_h,
                "cause": say.cause(m) or None,
                "cause_kind": m.cause,
                "cause_step": m.cause_step,
                "message": str(words.misread(m)),
            }
            for m in ex.misread
        ],
    }


def _worlds(xs: Iterable[WorldWeight]) -> list[dict[str, object]]:
    return [
        {"world": x.world.atom_list(), "probability": to_json(x.weight) if x.weight is not None else None} for x in xs
    ]


def option_json(a: Alternative) -> dict[str, object]:
    """What a program could do: an action with the agent's arguments, terminate, or nothing (and why)."""
    action = f"{a.action}({','.join(C.format_value(v) for v in a.args)})" if a.kind == "action" else None
    return {"kind": a.kind, "action": action, "blocked": list(a.blocked)}


def decision_json(d: DecisionReason) -> dict[str, object]:
    """A decided condition: its value, each Know(phi) with B(phi) and the worlds where phi is false
    (the 20 most likely, and how many), and the degrees of belief it compares."""
    return {
        "condition": d.condition,
        "value": d.value,
        "know": [
            {
                "formula": k.formula,
                "holds": k.holds,
                "belief": to_json(k.belief) if k.belief is not None else None,
                "false_in": _worlds(k.false_in[:WORLDS_LISTED]),
                "false_in_count": len(k.false_in),
            }
            for k in d.knows
        ],
        "degrees": [{"kind": g.kind, "formula": g.formula, "value": to_json(g.value)} for g in d.degrees],
    }


def failure_json(f: Failure | None, exact: bool, unexplained: bool = False) -> dict[str, object] | None:
    """Why a trace cannot go on (or is not explained) at a step: in words, and the data beside them."""
    if f is None:
        return None
    words = say.unexplained(f) if unexplained else say.reason(f)
    return {
        "index": f.index,
        "message": words,  # the same words as "reason", under the key every result's reasons use
        "reason": words,
        "kind": f.kind,
        "details": say.details(f),
        "action": ground(f.action),
        "instead": [option_json(a) for a in f.instead],
        "decisions": [decision_json(d) for d in f.decisions],
        "considered": _worlds(f.considered),
        "where": [w.atom_list() for w in f.where],
        "likelihoods": [
            {
                "world": x.world.atom_list(),
                "possible": x.possible,
                "likelihood": _model_number(x.likelihood, exact) if x.likelihood is not None else None,
            }
            for x in f.likelihoods
        ],
        "agent_too": f.agent_too,
    }


def noise_json(n: Noise | None, exact: bool) -> dict[str, object] | None:
    """Why a step is noise: the world it is judged in, nature's likeliest choice there, this one's probability."""
    if n is None:
        return None
    return {
        "kind": n.kind,
        "actual": n.actual,
        "world": n.world.atom_list(),
        "likeliest": ground(n.likeliest),
        "likeliest_probability": _model_number(n.likeliest_probability, exact),
        "probability": _model_number(n.probability, exact),
    }


def _model_number(x: Num, exact: bool) -> object:
    """A number the theory gives exactly (a likelihood, nature's probability), in the arithmetic of the
    result: a JSON number unless ``--exact``."""
    return to_json(x if exact else float(x))
