"""One high-level action A from one pair (s_h, b): run its refinement m(A) from every world b
considers possible, and check soundness and completeness there (DESIGN.md 1.4).

  soundness: if a run of m(A) terminates, Poss(A) holds in s_h and every terminating run ends in a
    belief θ-isomorphic to do(A, s_h);
  completeness: if Poss(A) holds in s_h, m(A) terminates with probability 1 and never gets stuck,
    from every true world in the support of b.

The result lists the violations found (with their reasons as data), the successor pairs, and the
abstraction error of A at this pair when beliefs are kept with their weights.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field

from ... import core as C
from ...diagnostics import ModelError, error
from ...numbers import one_of, short
from ...semantics.belief import Belief
from ...semantics.engine import Engine
from ...semantics.model import Model, model_error_with
from ...semantics.world import World
from ..chain import BLOCKED, Chain, explore, quotient
from ..frontier import BestFirst
from ..markov import almost_surely, can_reach
from .error import PairError, PathProbs, abstraction_error
from .isomorphism import Isomorphism
from .results import (
    EffectNotIsomorphic,
    LoopsSilently,
    NeverEnds,
    NotAlmostSurely,
    Num,
    PossFalse,
    Reason,
    Stuck,
    Violation,
    ViolationKind,
)

Found = Callable[[ViolationKind, list[C.GroundAction], Reason], None]  # a violation and its witness


@dataclass(frozen=True, eq=False)
class Trail:
    """A low-level trace kept as its last action and the trail before it: the witnesses of the end
    states of one refinement share their common prefixes, so keeping one per end state costs one node
    per state, not the states times the depth (under θ a refinement whose beliefs never settle has
    runs as long as its chain)."""

    before: Trail | None
    action: C.GroundAction | None

    def to_list(self) -> list[C.GroundAction]:
        acts: list[C.GroundAction] = []
        cur: Trail | None = self
        while cur is not None:
            if cur.action is not None:
                acts.append(cur.action)
            cur = cur.before
        return list(reversed(acts))


EMPTY = Trail(None, None)  # the empty trace


@dataclass
class Pair:
    """A pair explored: a high-level state, a low-level belief, and how they were reached."""

    s_h: World
    b: Belief
    hl_trace: list[C.GroundAction]
    witness: dict[World, Trail]  # a low-level trace reaching b with each true world
    depth: int
    prob: float  # probability of its witness run: the priority of best-first exploration
    # float beliefs with weights: the exact belief, replayed on demand, to prove merges (issue 17, item 2)
    exact: Callable[[], Belief] | None = None


@dataclass
class StepResult:
    """What checking one high-level action from one pair found."""

    successors: list[tuple[World, Belief, dict[World, Trail], float]] = field(default_factory=list)
    # for each successor, its exact belief replayed on demand (None: the belief is exact or a support)
    successor_exact: list[Callable[[], Belief] | None] = field(default_factory=list)
    rounded: int = 0  # final beliefs taken for one because they agree to 12 digits, not proved equal
    violations: list[Violation] = field(default_factory=list)  # in the order found
    sound_broken: bool = False
    complete_broken: bool = False
    effect_broken: bool = False  # some run ends in a belief not θ-isomorphic to do(A, s_h)
    bound: str | None = None
    error: PairError | None = None  # the abstraction error here, its parts and the unexplored part
    poss: bool = False  # Poss(A) holds in s_h: the refinement was checked where the high level allows A


class Refinements:
    """The refinements m(A) of the ground high-level actions, checked from one pair at a time."""

    def __init__(
        self,
        mapping: C.MappingDef,
        high: Model,
        engines: dict[C.GroundAction, Engine],
        iso: Isomorphism,
        *,
        exact: bool,
        threshold: Num,
        support: bool,
        max_states: int,
        max_total_states: int | None = None,
        epsilon: float | None = None,
    ):
        self.mapping = mapping
        self.high = high
        self.engines = engines
        self.iso = iso
        self.exact = exact
        self.threshold = threshold  # θ as shown
        self.support = support
        self.max_states = max_states
        self.max_total_states = max_total_states  # for the bound's name only (the budget comes per step)
        # beliefs with weights: each refinement is explored most probable state first and stops once the
        # probability of reaching a state not expanded is proven below epsilon, as run --enumerate does
        # (None, or the support abstraction, whose chains are finite: breadth-first to the end)
        self.epsilon = epsilon
        self.ll_states = 0  # states of the refinements explored, over all steps

    def hl_deterministic(self, g: C.GroundAction, s_h: World) -> None:
        """The high-level theory must be deterministic (DESIGN.md 1.4), as `check` demands: a possible
        action has likelihood 1."""
        p = self.high.likelihood(g, s_h)
        if p != 1:
            ax = self.mapping.high.likelihood
            raise ModelError(
                error(
                    "E744",
                    f"the high-level theory must be deterministic, but the likelihood of {g.pretty()} is "
                    f"{short(p)}, not 1, in the high-level state {{{', '.join(s_h.atom_list())}}}",
                    ax.span if ax is not None else None,
                    hint="a high-level theory has no noise: make the likelihood of every possible action 1",
                )
            )

    def step(
        self, pair: Pair, g: C.GroundAction, report: Callable[[int], None] | None = None, *, budget: int | None = None
    ) -> StepResult:
        """Check ``g`` from ``pair``; ``report(n)`` is told how many states of m(g) are explored;
        ``budget``: what is left of --max-total-states, a bound beside --max-states."""
        limit = self.max_states if budget is None else min(self.max_states, budget)
        eng = self.engines[g]
        cfg0 = eng.machine.initial()
        worlds = pair.b.worlds()
        one = one_of(self.exact)
        starts = [(cfg0, w, pair.b, one) for w in worlds]
        try:
            # the weights are kept to the end (a later refinement may choose, or θ < 1 may need them)
            chain = explore(
                eng,
                max_states=limit,
                starts=starts,
                keep_weights=not self.support,
                order=BestFirst(self.epsilon) if self.epsilon is not None and not self.support else None,
                exact_start=pair.exact,
                progress=(lambda n, _depth, _unexplored: report(n)) if report is not None else None,
            )
        except ModelError as exc:
            hl = ", ".join(a.pretty() for a in pair.hl_trace)
            raise model_error_with(exc, f"in m({g.pretty()}) after the high-level trace ⟨{hl}⟩") from None
        self.ll_states += chain.n_states
        res = StepResult(rounded=chain.rounded)
        if chain.frontier:
            if chain.epsilon is not None:
                res.bound = f"--epsilon {chain.epsilon:g}"
            elif limit == self.max_states:
                res.bound = f"--max-states {self.max_states}"
            else:
                res.bound = f"--max-total-states {self.max_total_states}"
        poss = self.high.poss(g, pair.s_h)
        res.poss = poss
        if poss:
            self.hl_deterministic(g, pair.s_h)
        s_h2 = self.high.do(g, pair.s_h) if poss else None
        # the states where a run of m(A) terminates (a program that cannot go on is stuck, not terminated)
        finals = [
            s
            for s in range(3, len(chain.states))
            if any(tr.option.final and tr.outcomes[0][0] == chain.term for tr in chain.trans[s])
        ]

        trails: dict[int, Trail] = {}
        for k, t in enumerate(t for t, _, _ in chain.trans[0][0].outcomes):
            trails.setdefault(t, pair.witness.get(worlds[k], EMPTY))

        def step(tr: Trail, t: int) -> Trail:
            a = chain.parents[t][1]
            return Trail(tr, a) if a is not None else tr

        def trail(s: int) -> Trail:
            """The breadth-first witness run to ``s`` (after the pair's own), each state's made once."""
            return chain.along_path(s, trails, step)

        def witness(s: int) -> list[C.GroundAction]:
            return trail(s).to_list()

        def found(kind: ViolationKind, ll: list[C.GroundAction], reason: Reason) -> None:
            res.violations.append(Violation(kind, pair.hl_trace + [g], ll, reason, self.threshold, hl_action=g))

        # soundness
        if finals and not poss:
            res.sound_broken = True
            s = finals[0]
            found("precondition", witness(s), PossFalse(g, pair.s_h, _true_world(chain, s)))
        succ: dict[object, tuple[Belief, dict[World, Trail], float]] = {}
        succ_state: dict[object, int] = {}
        path_prob = PathProbs(chain, pair.b, worlds)
        for s in finals:
            st = chain.states[s]
            assert st is not None
            _, w, b = st
            if poss and s_h2 is not None:
                mms = self.iso.mismatches(s_h2, b)
                if mms:
                    res.sound_broken = True
                    if not res.effect_broken:
                        found("effect", witness(s), EffectNotIsomorphic(g, s_h2, w, tuple(mms)))
                    res.effect_broken = True
                key = b.key()
                entry = succ.get(key)
                p = path_prob(s)
                if entry is None:
                    succ[key] = (b, {w: trail(s)}, p)
                    succ_state[key] = s
                else:
                    if b is not entry[0] and b.weights is not None and not self.exact and len(b.support) > 1:
                        ids = chain.interning
                        if (
                            ids is None
                            or not ids.certify
                            or ids.exact_of(s).key() != ids.exact_of(succ_state[key]).key()
                        ):
                            res.rounded += 1
                    if w not in entry[1]:
                        entry[1][w] = trail(s)
                    succ[key] = (entry[0], entry[1], max(entry[2], p))
        if poss and s_h2 is not None:
            ids = chain.interning if pair.exact is not None else None
            for key, (b, wit, p) in succ.items():
                res.successors.append((s_h2, b, wit, p))
                res.successor_exact.append(
                    functools.partial(ids.exact_of, succ_state[key]) if ids is not None and b.weights else None
                )
            if not self.support:
                res.error = abstraction_error(self.iso, chain, finals, pair.s_h, s_h2, pair.b, worlds, self.exact)
            # completeness: from every world the agent considers possible, m(A) terminates with probability
            # 1 and never gets stuck (for a refinement with choices: under the agent's best strategy)
            self._completeness(pair, g, chain, worlds, res, witness, found)
        return res

    def _completeness(
        self,
        pair: Pair,
        g: C.GroundAction,
        chain: Chain,
        worlds: list[World],
        res: StepResult,
        witness: Callable[[int], list[C.GroundAction]],
        found: Found,
    ) -> None:
        if chain.frontier:
            return
        mdp = chain.mdp()
        starts_idx = [t for t, _, _ in chain.trans[0][0].outcomes]
        if chain.deterministic:
            sure = almost_surely(mdp, {chain.term}, "dtmc")
            bad = [k for k, t in enumerate(starts_idx) if t not in sure]
        else:
            # some strategy of the agent, choosing by what it believes (not by the true world),
            # terminates from every world it considers possible. Every start counts: where the
            # refinement does not choose at its first step, the starts are states of their own.
            q, group, _ = quotient(chain)
            qsure = almost_surely(q, {chain.term}, "max")
            bad = [k for k, t in enumerate(starts_idx) if group[t] not in qsure]
        if not bad:
            return
        res.complete_broken = True
        live = set(range(3, len(chain.states)))
        stuck_states = sorted(
            (s for s in live if any(t == chain.stuck for tr in chain.trans[s] for t, _, _ in tr.outcomes)),
            key=lambda x: chain.depth[x],
        )
        # a program that loops without acting is a state that only goes back to itself
        silent = sorted(
            (
                s
                for s in live
                if chain.trans[s] and chain.trans[s][0].option is BLOCKED and chain.trans[s][0].outcomes[0][0] == s
            ),
            key=lambda x: chain.depth[x],
        )
        if stuck_states:
            s = stuck_states[0]
            found("stuck", witness(s), _stuck(chain, s, g))
        # runs that go on for ever: states from which no run ends, terminated or stuck
        ends = can_reach(mdp, {chain.term, chain.stuck})
        forever = sorted((s for s in live if s not in ends), key=lambda x: chain.depth[x])
        if silent:
            s = silent[0]
            found("non-termination", witness(s), LoopsSilently(g, _true_world(chain, s), chain.stuck_reasons[s]))
        elif forever:
            s = forever[0]
            loop, closes = _cycle(chain, s)
            found("non-termination", witness(s), NeverEnds(g, _true_world(chain, s), loop, closes))
        elif not stuck_states:
            w = worlds[bad[0]]
            found("non-termination", pair.witness.get(w, EMPTY).to_list(), NotAlmostSurely(g, w))


def _true_world(chain: Chain, s: int) -> World:
    st = chain.states[s]
    assert st is not None
    return st[1]


def _stuck(chain: Chain, s: int, g: C.GroundAction) -> Stuck:
    """Why the run is stuck at ``s``: the first action the program tries there that is not possible in
    the true world (as the exploration found it), or the program's account of why it has none."""
    w = _true_world(chain, s)
    for tr in chain.trans[s]:
        opt = tr.option
        if opt is BLOCKED:
            return Stuck(g, w, None, chain.stuck_reasons.get(s))
        if not opt.final and opt.action is not None and [t for t, _, _ in tr.outcomes] == [chain.stuck]:
            return Stuck(g, w, C.GroundAction(opt.action.name, opt.args))
    return Stuck(g, w, None, chain.stuck_reasons.get(s))


def _cycle(chain: Chain, s: int) -> tuple[tuple[C.GroundAction, ...] | None, bool]:
    """How one run goes on forever from ``s``: the actions it takes (up to 12 steps; None when the run
    cannot be followed), and whether it comes back to a state it was in."""
    seen = {s}
    path = []
    cur = s
    for _ in range(12):
        ts = chain.trans[cur]
        if not ts or not ts[0].outcomes:
            return None, False
        t, _, a = ts[0].outcomes[0]
        if a is not None:
            path.append(a)
        if t in seen:
            return tuple(path), True
        seen.add(t)
        cur = t
    return tuple(path), False
