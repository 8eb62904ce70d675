"""The ``--json`` of a sampled run and of many (``run --samples``): the trace with the beliefs,
the counts, the run lengths and the confidence intervals."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ...numbers import to_json
from .. import phrases as say
from . import SCHEMA_VERSION, belief_json

if TYPE_CHECKING:
    from ...analysis.confidence import Estimate
    from ...analysis.sampling import Run, SampleSummary


def run_json(r: Run) -> dict[str, object]:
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
        "outcome": str(say.run_outcome(r)),  # the terminal's sentence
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
    if r.hl_initial is not None:
        # at the end of a high-level step z_h disagreed with the true world on a mapped atom
        out["misread"] = [
            {"hl_action": str(m.hl_action), "after": m.after, "atom": m.atom, "z_h": m.z_h} for m in r.misreads
        ]
    return out


def single_run_json(r: Run, seed: int | None) -> dict[str, object]:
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


def samples_json(s: SampleSummary, top: int) -> dict[str, object]:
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
    freq = s.misread_frequency()
    if freq is not None:
        # runs in which z_h misread the true world at the end of some high-level step
        summary["misread_runs"] = s.misread_runs
        summary["misread_frequency"] = {"estimate": freq.value if n else None, "low": freq.low, "high": freq.high}
    if s.intervals is not None:
        _intervals_json(summary, s, top)
    # the terminal's sentences: the outcomes, the run lengths, whether the precision was reached
    sentences = [str(say.samples_head(s))]
    lengths = say.samples_lengths(s)
    if lengths is not None:
        sentences.append(lengths)
    done = say.precision_line(s.intervals, n) if s.intervals is not None else None
    if done is not None:
        sentences.append(str(done))
    summary["sentences"] = sentences
    runs = [{"trace": list(s.trace_ids[i]), "status": st, "probability": to_json(p)} for i, st, p in s.outcomes]
    return {"schema": SCHEMA_VERSION, "runs": runs, "summary": summary}


def _estimate_json(e: Estimate) -> dict[str, object]:

    def f(x: float) -> float | None:  # an unbounded end (fewer than two runs) as null
        return x if math.isfinite(x) else None

    return {"estimate": f(e.value), "low": f(e.low), "high": f(e.high), "method": e.method}


def _intervals_json(summary: dict[str, object], s: SampleSummary, top: int) -> None:
    """With per-run seeds: the seeding, the 95% intervals and the stopping rule (schema in docs/cli.md)."""
    from ...analysis.confidence import LEVEL, wilson

    assert s.intervals is not None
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
