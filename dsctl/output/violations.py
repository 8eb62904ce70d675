"""The words for verify-mapping's violations, from their reasons (dsctl.analysis.verify.results):
one message and its detail lines, shared by the terminal, JSON ("message", "details") and HTML views.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import assert_never

from ..analysis.verify.results import (
    EffectNotIsomorphic,
    LoopsSilently,
    Mismatch,
    NeverEnds,
    NotAlmostSurely,
    NotIsomorphic,
    Num,
    PossFalse,
    Stuck,
    Violation,
)
from ..numbers import prob, short
from ..semantics.world import World


def message(v: Violation) -> str:
    """The violation in one sentence."""
    r = v.reason
    if isinstance(r, NotIsomorphic):
        return mismatch_text(r.mismatches[0], v.threshold)
    m = f"m({r.action.pretty()})"
    if isinstance(r, PossFalse):
        g = r.action.pretty()
        return f"{m} can terminate, but Poss({g}) is false at the high level in {hl_state(r.state)}"
    if isinstance(r, EffectNotIsomorphic):
        which = "m-isomorphic" if v.know else "θ-isomorphic"
        return f"{m} ends in a belief that is not {which} to the high-level state after it, {hl_state(r.after)}"
    if isinstance(r, Stuck):
        return f"{m} gets stuck: {stuck_cause(r)}"
    if isinstance(r, LoopsSilently):
        return f"{m} can run forever: {r.cause}"
    if isinstance(r, NeverEnds):
        return f"{m} can run forever: after this trace it can never terminate (true world {atoms(r.world)})"
    if isinstance(r, NotAlmostSurely):
        return f"{m} does not terminate with probability 1 from the true world {atoms(r.world)}"
    assert_never(r)


def details(v: Violation) -> list[str]:
    """The lines under the message: the other atoms that are not θ-isomorphic, or how a run loops."""
    r = v.reason
    if isinstance(r, NotIsomorphic):
        return [mismatch_text(mm, v.threshold) for mm in r.mismatches[1:]]
    if isinstance(r, EffectNotIsomorphic):
        return [mismatch_text(mm, v.threshold) for mm in r.mismatches]
    if isinstance(r, NeverEnds) and r.loop is not None:
        return [loop_text(r)]
    return []


def mismatch_text(mm: Mismatch, threshold: Num) -> str:
    """Why one atom is not θ-isomorphic: its truth at the high level, the belief, the worlds against."""
    atom = mm.atom
    if mm.belief is None:
        degree = f"it holds in {mm.holds_in} of the {mm.worlds} possible worlds"
    else:
        degree = f"B(m({atom})) = {short(mm.belief)}"
    worlds = worlds_text(mm.against, mm.weights)
    if threshold == 1:
        if mm.high:
            return (
                f"{atom} holds at the high level, but the agent does not know m({atom}): "
                f"{degree}; it is false in {worlds}"
            )
        return (
            f"{atom} is false at the high level, but the agent does not know ¬m({atom}): "
            f"{degree}; m({atom}) is true in {worlds}"
        )
    th = short(threshold)
    if mm.high:
        return f"{atom} holds at the high level, but B(m({atom})) < {th}: {degree}; it is false in {worlds}"
    return f"{atom} is false at the high level, but B(¬m({atom})) < {th}: {degree}; m({atom}) is true in {worlds}"


def worlds_text(ws: Sequence[World], weights: Sequence[Num] | None) -> str:
    """Up to four worlds, each as its true atoms, with its weight when there are weights."""
    parts = []
    for k, w in enumerate(ws[:4]):
        label = ", ".join(w.atom_list()) or "{}"
        label = "{" + label + "}" if label != "{}" else label
        parts.append(f"{label} ({prob(weights[k])})" if weights is not None else label)
    return ", ".join(parts) + (" …" if len(ws) > 4 else "")


def stuck_cause(r: Stuck) -> str:
    if r.attempt is not None:
        return f"{r.attempt.pretty()} is not possible in the true world {r.world}"
    return r.blocked or "it cannot continue"


def loop_text(r: NeverEnds) -> str:
    path = ", ".join(a.pretty() for a in r.loop or ())
    if r.closes:
        return f"it can go on: {path}, … (and never knows enough to stop)"
    return f"it can go on: {path}, …"


def hl_state(s: World) -> str:
    """A high-level state as its true atoms."""
    return ", ".join(s.atom_list()) or "the state where no atom is true"


def atoms(w: World) -> str:
    return ", ".join(w.atom_list())
