"""The abstraction error of a high-level action A: the largest probability, over the pairs explored,
that a run of m(A) ends in a true world where a mapped atom disagrees with do(A, s_h).

At one pair it splits by the true world the run starts in (DESIGN.md 1.4): the *inherited* part is
the probability of the runs that start in a world already disagreeing with s_h on some mapped atom
and end wrong; the *introduced* part, of the runs that start in a world agreeing with s_h and end
wrong. Every run starts in one or the other, so the two add up to the error (a run that starts wrong
and ends right counts in neither).

At one pair the true world is drawn from the belief, then nature chooses; for a refinement with
choices the number is an upper bound, the largest over all strategies (even those that see the true
world). With θ = 1 and beliefs kept as their support the error is 0 by construction where no effect
violation was found: what the agent knows is true in the true world, which the belief never excludes.
"""

from __future__ import annotations

from dataclasses import dataclass

from ... import core as C
from ...numbers import zero_of
from ...semantics.belief import Belief
from ...semantics.world import World
from ..chain import Chain
from ..markov import reach
from .isomorphism import Isomorphism
from .results import ActionError, Num


class PathProbs:
    """The probabilities of the breadth-first witness runs of one chain, each state's computed once
    from its parent's: asking for every final state costs the states of the chain, not the states
    times the depth (a refinement whose beliefs never settle has runs as long as the chain)."""

    def __init__(self, chain: Chain, b: Belief, worlds: list[World]):
        self.chain = chain
        self.memo: dict[int, float] = {}
        starts = [t for t, _, _ in chain.trans[0][0].outcomes]
        for k, t in enumerate(starts):
            if t not in self.memo:
                wgt = b.weights[worlds[k]] if b.weights is not None else 1
                self.memo[t] = float(wgt)

    def __call__(self, s: int) -> float:
        chain = self.chain

        def step(p: float, t: int) -> float:
            prev = chain.parents[t][0]
            return p * next((float(q) for tr in chain.trans[prev] for u, q, _ in tr.outcomes if u == t), 1.0)

        return chain.along_path(s, self.memo, step)


@dataclass(frozen=True)
class PairError:
    """The abstraction error of A at one pair, split by the true world the runs start in."""

    introduced: Num  # runs from a world that agrees with s_h on every mapped atom, ending wrong
    inherited: Num  # runs from a world that already disagrees with s_h, ending wrong
    unexplored: Num | None  # the probability of the runs cut off by a bound (None: none were)

    @property
    def total(self) -> Num:
        return self.introduced + self.inherited

    @property
    def bounded(self) -> bool:
        """Exploration was cut: the parts are what the explored runs give, lower bounds of the values."""
        return self.unexplored is not None


def abstraction_error(
    iso: Isomorphism,
    chain: Chain,
    finals: list[int],
    s_h: World,
    s_h2: World,
    b: Belief,
    worlds: list[World],
    exact: bool,
) -> PairError:
    """The probability that m(A), explored as ``chain`` from the belief ``b`` (its start k in the true
    world ``worlds[k]``), ends in a true world where a mapped atom disagrees with ``s_h2`` = do(A, s_h),
    split by whether ``worlds[k]`` already disagrees with ``s_h``; and the probability of the runs cut
    off by a bound."""
    assert b.weights is not None
    wrong = set()
    for s in finals:
        st = chain.states[s]
        assert st is not None
        if iso.wrong(s_h2, st[1]):
            wrong.add(s)
    zero = zero_of(exact)
    starts = [t for t, _, _ in chain.trans[0][0].outcomes]
    mdp = chain.mdp()
    mode = "dtmc" if chain.deterministic else "max"
    introduced: Num = zero
    inherited: Num = zero
    if wrong:
        r = reach(mdp, wrong, mode, exact)
        for w, t in zip(worlds, starts):
            if iso.wrong(s_h, w):
                inherited += b.weights[w] * r[t]
            else:
                introduced += b.weights[w] * r[t]
    gap: Num | None = None
    if chain.frontier:
        r = reach(mdp, set(chain.frontier), mode, exact)
        gap = sum((b.weights[w] * r[t] for w, t in zip(worlds, starts)), zero)
    return PairError(introduced, inherited, gap)


class Errors:
    """The largest abstraction error of each ground high-level action, and where it was seen."""

    def __init__(self, actions: list[C.GroundAction], *, exact: bool, know: bool, support: bool):
        self.actions = actions
        self.exact = exact
        self.know = know
        self.support = support
        self.largest: dict[C.GroundAction, ActionError] = {}
        self.effect_broken: set[C.GroundAction] = set()
        # actions a refinement of which was cut short (a bound, --epsilon) where Poss holds: their
        # numbers are lower bounds, and not 0 by construction (the runs not followed are not known)
        self.cut: set[C.GroundAction] = set()

    def record(self, g: C.GroundAction, hl_trace: list[C.GroundAction], e: PairError) -> None:
        """The error of ``g`` at the pair after ``hl_trace``. The largest over the pairs is kept with its
        parts; it is a lower bound (``bounded``) as soon as one pair's refinement was cut, since the
        runs not followed there might have made that pair's error the largest."""
        got = self.largest.get(g)
        value = e.total
        if e.bounded:
            self.cut.add(g)
        if got is None or got.error is None or value > got.error:
            self.largest[g] = ActionError(
                g, value, hl_trace, False, e.unexplored, introduced=e.introduced, inherited=e.inherited
            )

    def result(self) -> list[ActionError]:
        out = []
        for g in self.actions:
            got = self.largest.get(g)
            cut = g in self.cut
            if got is not None:
                got.bounded = cut
                got.by_construction = self.know and g not in self.effect_broken and not cut
                out.append(got)
            elif self.support and g not in self.effect_broken:
                # θ = 1 and every end belief knows the mapped atoms: they are true in the true world,
                # which the belief never excludes (of the runs followed: all of them unless one was cut)
                out.append(ActionError(g, zero_of(self.exact), [], not cut, bounded=cut))
            elif self.support:
                out.append(ActionError(g, None, [], False, note="not computed: the beliefs are kept as their support"))
            else:
                out.append(ActionError(g, None, [], False, note=f"Poss({g.pretty()}) holds in no pair explored"))
        return out
