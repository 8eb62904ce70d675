"""``dsctl optimize``: the sentences of an optimisation (said alike by the terminal and the JSON),
its JSON object and its text."""

from __future__ import annotations

from typing import Any

from ..analysis.optimize import Optimization
from ..numbers import fraction_text, rational, to_json


def _cost(x: float) -> str:
    return f"{x:.4f}"


def within(res: Optimization) -> float | None:
    """How far the best found is above the lower bound, as a fraction of the bound."""
    lb = res.lower_bound
    if lb is None or lb.value is None or lb.value <= 0:
        return None
    return max(0.0, (res.best.value - lb.value) / lb.value)


def summary(res: Optimization) -> list[str]:
    """Every sentence of the verdict, in order."""
    what = "mapping" if res.kind == "mapping" else "program"
    kept = (
        f"terminates with probability 1 and is sound and complete at θ = {res.threshold}"
        if res.kind == "mapping"
        else "terminates with probability 1"
    )
    out = [f"original: {_cost(res.original.value)} expected low-level actions"]
    if res.improved:
        saving = 1 - res.best.value / res.original.value if res.original.value else 0.0
        out.append(
            f"best found: {_cost(res.best.value)} expected low-level actions ({saving:.1%} fewer); the {what} {kept}"
        )
    else:
        out.append(f"no cheaper {what} found that {kept}")
    rejected = ", ".join(f"{n} {why}" for why, n in sorted(res.rejected.items()))
    searched = f"searched {res.tried} candidates in {res.rounds} round(s)" + (f" ({rejected})" if rejected else "")
    if res.stopped is None:
        searched += "; no single rewrite of the best is cheaper"
    else:
        searched += f"; stopped by {res.stopped}: the best so far"
    out.append(searched)
    exact = res.original.exact is not None and res.best.exact is not None
    out.append(
        "costs: expected low-level actions of the closed chain, "
        + (
            "exact (rationals) for the original and the best, compared by the search in floating point; "
            if exact
            else "in floating point (the chain in exact rationals did not close within --max-states); "
        )
        + "termination decided exactly on the chain's graph"
    )
    lb = res.lower_bound
    if lb is not None:
        if lb.value is None:
            out.append(lb.note)
        else:
            w = within(res)
            assert w is not None
            out.append(
                f"within {w:.0%} of the best possible (lower bound {_cost(lb.value)} from Storm's POMDP module, "
                f"{lb.note.removeprefix('lower bound from Storm' + chr(39) + 's POMDP module ').strip('()')})"
            )
            order = ", in that order" if " then " in lb.target else ""
            out.append(f"the goal bounded: the true world satisfies {lb.target}{order}")
    return out


def _exact(x: object) -> str | None:
    """An exact cost as a fraction's text (None: not known exactly)."""
    return None if x is None or isinstance(x, float) else fraction_text(rational(x))  # type: ignore[arg-type]


def optimization_json(res: Optimization) -> dict[str, Any]:
    lb = res.lower_bound
    return {
        "schema": 1,
        "program": res.program,
        "kind": res.kind,
        "source": res.source,
        "improved": res.improved,
        "original": {"cost": res.original.value, "exact": _exact(res.original.exact), "text": res.original.text},
        "best": {
            "cost": res.best.value,
            "exact": _exact(res.best.exact),
            "text": res.best.text,
            "rewrites": list(res.best.rewrites),
        },
        "threshold": to_json(res.threshold),
        "tried": res.tried,
        "rounds": res.rounds,
        "rejected": dict(sorted(res.rejected.items())),
        "stopped": res.stopped,
        "lower_bound": None
        if lb is None
        else {
            "value": lb.value,
            "note": lb.note,
            "target": lb.target,
            "pomdp_states": lb.states,
            "within": within(res),
        },
        "summary": summary(res),
    }


def optimization_text(res: Optimization) -> list[str]:
    """The report as plain lines: the verdict, the rewrites, then the best program or mapping."""
    head = f"optimize {res.program}" + (f" (its mapping {res.source})" if res.kind == "mapping" else "")
    lines = [head, *summary(res)]
    if res.best.rewrites:
        lines.append("rewrites, in the order applied:")
        lines += [f"  {i}. {r}" for i, r in enumerate(res.best.rewrites, 1)]
    lines.append(f"the best {res.kind} found:" if res.improved else f"the original {res.kind}:")
    lines += ["  " + x if x else "" for x in res.best.text.rstrip("\n").split("\n")]
    return lines


__all__ = ["optimization_json", "optimization_text", "summary", "within"]
