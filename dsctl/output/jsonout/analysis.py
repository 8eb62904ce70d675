"""The ``--json`` of the exact analysis (``run --enumerate``): probabilities, expectations, bounds,
queries, run lengths and the likely traces."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...numbers import to_json
from .. import phrases as say
from . import SCHEMA_VERSION, compact

if TYPE_CHECKING:
    from ...analysis.statistics import Analysis


def _val(v: object) -> object:
    from ...analysis.statistics import Interval

    if isinstance(v, Interval):
        return {"min": to_json(v.min), "max": to_json(v.max)}
    return to_json(v)  # type: ignore[arg-type]


def analysis_json(an: Analysis) -> dict[str, object]:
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
        "interrupted": an.interrupted,  # "exploration", "analysis" or null
        "epsilon": an.epsilon,
        # merges of float beliefs equal only to 12 digits (0 but for chains explored from given floats)
        "rounding_merges": an.rounded,
        "rounding_ties": an.ties,
    }
    # the terminal's words for the numbers above (bounds included) and the sentence that says why
    # they are bounds (null: the chain was explored to its end)
    out["summary"] = [{"label": label, "text": text} for label, text in say.analysis_rows(an)]
    stop = say.analysis_stop(an)
    out["bound_sentence"] = str(stop) if stop is not None else None
    if an.queries:
        out["queries"] = [
            {
                "query": q.text,
                "about": q.about,
                "probability": _val(q.probability),
                # with the unexplored runs; for a program with choices {"min", "max"}: the upper
                # bound of each (equal to probability when nothing is unexplored)
                "probability_at_most": _val(q.at_most),
                "text": text,
            }
            for q, (_, text) in zip(an.queries, say.query_rows(an))
        ]
    if an.bound_hit:
        # cut off: the values above are lower bounds; the unexplored runs may add up to this much
        from ...analysis.statistics import Interval, bounds

        for key, v, top in (
            ("termination", an.termination, an.termination_at_most),
            ("stuck", an.stuck, an.stuck_at_most),
        ):
            if isinstance(top, Interval):
                # a program with choices: the upper bound of the maximum (over every strategy), and
                # that of the minimum
                out[f"{key}_probability_at_most"] = to_json(top.max)
                out[f"{key}_probability_min_at_most"] = to_json(top.min)
            else:
                out[f"{key}_probability_at_most"] = to_json(top if top is not None else bounds(v, an.unexplored)[1])
    if an.bound_hit:
        # the unexplored runs may diverge too (for a program with choices {"min", "max"})
        out["diverged_probability_at_most"] = _val(say.diverged_at_most(an))
    if an.misread is not None:
        # P(z_h misreads the true world at the end of some high-level step), and with the unexplored runs
        out["misread_probability"] = _val(an.misread.probability)
        out["misread_probability_at_most"] = _val(an.misread.at_most)
    if an.hl_traces or an.hl_stats:
        out["hl_traces"] = [
            {"trace": [str(a) for a in tr], "probability": to_json(p), "status": how} for tr, p, how in an.hl_traces
        ]
        out["hl_actions"] = [
            {
                "hl_action": compact(h.action),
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


def interrupted_json(states: int, transitions: int) -> dict[str, object]:
    """Ctrl-C in the analysis before its first probability: the exploration's size, and no value."""
    return {
        "schema": SCHEMA_VERSION,
        "states": states,
        "transitions": transitions,
        "partial": True,
        "interrupted": "analysis",
        "notes": ["interrupted during the analysis: the chain was explored in full, but no probability was computed"],
    }
