"""Which steps of a trace are noise: nature's choice is not the most likely one in the actual world
the trace implies (a move that went off, a reading the actual world makes unlikely), whatever the
agent believed; without an actual world, the agent's most likely world stands in for it."""

from __future__ import annotations

from ... import core as C
from ...diagnostics import ModelError
from ...numbers import ZERO
from ...semantics.belief import Belief
from ...semantics.model import Model
from ...semantics.world import World
from .reasons import Noise


def noise_of(model: Model, a: C.GroundAction, before: Belief, actual: World | None = None) -> Noise | None:
    """Why the step ``a`` (after the belief ``before``) is noisy, or None when it is not. ``actual``:
    the actual world before it, when the trace determines it."""
    act = model.theory.actions[a.name]
    if not act.nature_params:
        return None
    if actual is not None:
        try:
            nat = model.nature(act, model.agent_args(a), actual)
        except ModelError:
            return None
        if not nat:
            return None
        best = max(p for _, p in nat)
        tops = [g for g, p in nat if p == best]
        if a in tops:
            return None
        mine = next((p for g, p in nat if g == a), ZERO)
        reading = tops[0] not in model.oi_class(a)  # the agent sees which it was
        return Noise("unlikely" if reading else "went off", True, actual, tops[0], best, mine)
    ws = before.worlds()
    if before.weights is not None:  # every world tied for most likely
        top = before.weights[ws[0]]
        ws = [w for w in ws if before.weights[w] == top]
    else:
        ws = ws[:1]
    found = None
    for w in ws:
        try:
            nat = model.nature(act, model.agent_args(a), w)
        except ModelError:
            return None
        if not nat:
            continue
        best = max(p for _, p in nat)
        tops = [g for g, p in nat if p == best]
        if a in tops:
            return None  # as expected in one of the most likely worlds
        if found is None:
            found = (w, nat, best, tops)
    if found is None:
        return None
    w, nat, best, tops = found
    mine = next((p for g, p in nat if g == a), ZERO)
    return Noise("disagrees" if not act.agent_params else "went off", False, w, tops[0], best, mine)
