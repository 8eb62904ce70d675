"""The ``--json`` output: the same result values the terminal shows, as a documented, stable schema.

Ground actions and atoms are written without spaces (``move(-1,0)``, ``Loc(3)``); with ``--exact``
numbers are strings ``"p/q"``; an infinite expected value is ``null``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence

from .. import core as C
from ..diagnostics import Diagnostic
from ..numbers import long_numbers, to_json
from ..semantics.belief import Belief

SCHEMA_VERSION = 1


# json escapes the C0 controls itself; these others a terminal would act on too (DEL, C1 controls,
# bidirectional overrides, zero-width marks): written as \\u escapes, which read back the same
_JSON_ACTIVE = {
    c: f"\\u{c:04x}"
    for c in (0x7F, *range(0x80, 0xA0), 0x061C, *range(0x200B, 0x2010), *range(0x2028, 0x202F), *range(0x2066, 0x206A))
} | {0xFEFF: "\\ufeff"}


def dumps(obj: object) -> str:
    """Indented for reading; very large results (long traces) on one line, which is much faster.
    Numbers of any size; no character that a terminal would act on."""
    with long_numbers():
        text = json.dumps(obj, ensure_ascii=False, separators=(",", ":"))
        if len(text) <= 2_000_000:
            text = json.dumps(obj, indent=2, ensure_ascii=False)
    return text.translate(_JSON_ACTIVE)


def line(obj: object) -> str:
    """One JSON object on one line (for JSON-lines streams)."""
    return json.dumps(obj, ensure_ascii=False, separators=(",", ":"))


def belief_json(b: Belief) -> list[dict[str, object]]:
    out = []
    for w in b.worlds():
        entry: dict[str, object] = {"world": w.atom_list()}
        entry["probability"] = to_json(b.weights[w]) if b.weights is not None else None
        out.append(entry)
    return out


def diagnostics_json(diags: Sequence[Diagnostic], files: Iterable[str]) -> dict[str, object]:
    return {
        "schema": SCHEMA_VERSION,
        "files": list(files),
        "errors": sum(1 for d in diags if d.is_error),
        "warnings": sum(1 for d in diags if d.severity == "warning"),
        "diagnostics": [d.to_json() for d in diags],
    }


def run_json(r: object) -> dict[str, object]:
    from ..analysis.sampling import Run

    assert isinstance(r, Run)
    steps = []
    for st in r.steps:
        s: dict[str, object] = {
            "index": st.index,
            "action": str(st.action),
            "likelihood": to_json(st.likelihood),
            "world": st.world.atom_list(),
            "belief": belief_json(st.belief),
        }
        if st.tag is not None:
            s["hl_action"] = str(st.tag)
        steps.append(s)
    out: dict[str, object] = {
        "trace": [str(a) for a in r.trace],
        "status": r.status,
        "probability": to_json(r.probability),
        "initial_world": r.initial_world.atom_list(),
        "initial_belief": belief_json(r.initial_belief),
        "steps": steps,
    }
    if r.reason:
        out["reason"] = r.reason
    if r.hl_initial is not None:
        out["hl_trace"] = [str(a) for a in r.hl_trace()]
        out["hl_final_state"] = r.hl_final.atom_list() if r.hl_final is not None else None
    if r.notes:
        out["notes"] = r.notes
    return out


def single_run_json(r: object, seed: int | None) -> dict[str, object]:
    rj = run_json(r)
    return {
        "schema": SCHEMA_VERSION,
        "runs": [rj],
        "summary": {
            "runs": 1,
            "seed": seed,
            "terminated": int(rj["status"] == "terminated"),
            "stuck": int(rj["status"] == "stuck"),
            "limit": int(rj["status"] == "limit"),
            "diverged": int(rj["status"] == "diverged"),
        },
    }


def samples_json(s: object, top: int) -> dict[str, object]:
    from ..analysis.sampling import SampleSummary

    assert isinstance(s, SampleSummary)
    n = s.runs
    summary: dict[str, object] = {
        "runs": n,
        "seed": s.seed,
        "terminated": s.status["terminated"],
        "stuck": s.status["stuck"],
        "limit": s.status["limit"],
        "diverged": s.status["diverged"],
        "termination_rate": s.termination_rate,
        "mean_length": s.mean_length(),
        "length_distribution": {str(k): v / n for k, v in sorted(s.lengths.items())},
        "traces": [{"trace": list(t), "runs": c, "frequency": c / n} for t, c in s.traces.most_common(top)],
        "representation": s.representation,
    }
    if s.hl_traces:
        summary["hl_traces"] = [
            {"trace": list(t), "runs": c, "frequency": c / n} for t, c in s.hl_traces.most_common(top)
        ]
    if s.intervals is not None:
        _intervals_json(summary, s, top)
    runs = [{"trace": list(s.trace_ids[i]), "status": st, "probability": to_json(p)} for i, st, p in s.outcomes]
    return {"schema": SCHEMA_VERSION, "runs": runs, "summary": summary}


def _estimate_json(e: object) -> dict[str, object]:
    from ..analysis.confidence import Estimate

    assert isinstance(e, Estimate)

    def f(x: float) -> float | None:  # an unbounded end (fewer than two runs) as null
        return x if math.isfinite(x) else None

    return {"estimate": f(e.value), "low": f(e.low), "high": f(e.high), "method": e.method}


def _intervals_json(summary: dict[str, object], s: object, top: int) -> None:
    """With per-run seeds: the seeding, the 95% intervals and the stopping rule (schema in docs/cli.md)."""
    from ..analysis.confidence import LEVEL, wilson
    from ..analysis.sampling import SampleSummary

    assert isinstance(s, SampleSummary) and s.intervals is not None
    iv = s.intervals
    summary["seeding"] = "per-run"
    summary["confidence"] = {
        "level": LEVEL,
        **{k: _estimate_json(e) for k, e in iv.probabilities.items()},
        "mean_length": _estimate_json(iv.mean_length),
    }
    for key in ("traces", "hl_traces"):
        for entry in summary.get(key, []):  # type: ignore[attr-defined]
            e = wilson(entry["runs"], s.runs)
            entry["interval"] = [e.low, e.high]
    if iv.precision is not None:
        summary["precision"] = {"target": iv.precision, "met": iv.met, "batches": iv.batches}


def _val(v: object) -> object:
    from ..analysis.statistics import Interval

    if isinstance(v, Interval):
        return {"min": to_json(v.min), "max": to_json(v.max)}
    return to_json(v)  # type: ignore[arg-type]


def analysis_json(an: object) -> dict[str, object]:
    from ..analysis.statistics import Analysis

    assert isinstance(an, Analysis)
    out: dict[str, object] = {
        "schema": SCHEMA_VERSION,
        "representation": an.representation,
        "exact": an.exact,
        "states": an.states,
        "transitions": an.transitions,
        "termination_probability": _val(an.termination),
        "stuck_probability": _val(an.stuck),
        "diverged_probability": _val(an.diverged),
        "expected_actions": _val(an.expected_actions),
        "length_distribution": {str(k): to_json(v) for k, v in sorted(an.length_distribution.items())},
        "length_tail": to_json(an.length_tail),
        "traces": [
            {"trace": [str(a) for a in t.trace], "probability": to_json(t.probability), "status": t.status}
            for t in an.traces
        ],
        "bounded": an.bound_hit is not None,
        "bound": an.bound_hit,
        "unexplored_probability": _val(an.unexplored),
        # the explored part's expected actions: equal to expected_actions when nothing is unexplored,
        # a lower bound otherwise (null: some runs never end)
        "expected_actions_at_least": _val(an.expected_at_least),
        "partial": an.partial,
        "epsilon": an.epsilon,
    }
    if an.queries:
        out["queries"] = [
            {
                "query": q.text,
                "about": q.about,
                "probability": _val(q.probability),
                "probability_at_most": to_json(q.at_most),
            }
            for q in an.queries
        ]
    if an.bound_hit:
        # cut off: the values above are lower bounds; the unexplored runs may add up to this much
        from ..analysis.statistics import bounds

        out["termination_probability_at_most"] = to_json(bounds(an.termination, an.unexplored)[1])
        out["stuck_probability_at_most"] = to_json(bounds(an.stuck, an.unexplored)[1])
    if an.misread is not None:
        # P(z_h misreads the true world at the end of some high-level step), and with the unexplored runs
        out["misread_probability"] = _val(an.misread.probability)
        out["misread_probability_at_most"] = to_json(an.misread.at_most)
    if an.hl_traces or an.hl_stats:
        out["hl_traces"] = [
            {"trace": [str(a) for a in tr], "probability": to_json(p), "status": how} for tr, p, how in an.hl_traces
        ]
        out["hl_actions"] = [
            {
                "hl_action": _compact(h.action),
                "executions": to_json(h.executions),
                "expected_actions": to_json(h.expected_actions),
                "length_distribution": {str(k): to_json(v) for k, v in sorted(h.distribution.items())},
                "length_tail": to_json(h.tail),
            }
            for h in an.hl_stats
        ]
    if an.notes:
        out["notes"] = an.notes
    if an.solver != "dsctl":
        out["solver"] = an.solver
    if an.strategy_note:
        out["strategy"] = "random"
    return out


def _compact(s: str) -> str:
    return s.replace(", ", ",")


def ground(a: C.GroundAction) -> str:
    return str(a)


def explanation_json(ex: object) -> dict[str, object]:
    from ..analysis.explain import Explanation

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


def _violation_json(x: object) -> dict[str, object]:
    from ..analysis.verify import Violation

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
    from ..analysis.verify import Verification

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
