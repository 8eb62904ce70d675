"""The ``--json`` of an explained trace (``dsctl explain``)."""

from __future__ import annotations

from ...numbers import to_json
from . import SCHEMA_VERSION, belief_json


def explanation_json(ex: object) -> dict[str, object]:
    from ...analysis.explain import Explanation

    assert isinstance(ex, Explanation)

    def fail(f: object) -> object:
        if f is None:
            return None
        return {"index": f.index, "reason": f.reason, "kind": f.kind, "details": f.details}  # type: ignore[attr-defined]

    return {
        "schema": SCHEMA_VERSION,
        "status": ex.status,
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
                "noise": st.noise,
                "hl_action": str(st.tag) if st.tag is not None else None,
            }
            for st in ex.steps
        ],
        "next": ex.next_steps,
        "why": ex.why,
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
        "failure": fail(ex.failure),
        "unexplained": fail(ex.unexplained),
        "hl_states": [w.atom_list() for w in ex.hl_states],
        "notes": ex.notes,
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
                "cause": m.cause or None,
                "cause_step": m.cause_step,
            }
            for m in ex.misread
        ],
    }
