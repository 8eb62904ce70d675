"""Exact exploration: the program, its true world and the agent's belief as a finite Markov chain (a
Markov decision process where the program has choices). What follows from the chain exactly
(DESIGN.md 2) is computed in ``statistics`` and ``traces``."""

from __future__ import annotations

import functools
import gc
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ParamSpec, TypeVar, Union

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational, one_of, rational, zero_of
from ..semantics.belief import Belief, ties
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Config, Option
from ..semantics.world import World
from .frontier import BreadthFirst, Frontier
from .markov import MDP, reach

Num = Union[Rational, float]
V = TypeVar("V")


@dataclass
class Transition:
    """One choice of the agent in a state: the option, and nature's outcomes (successor, probability,
    ground action). A final option has the terminal state as its only outcome."""

    option: Option
    outcomes: list[tuple[int, Num, C.GroundAction | None]]


# The pseudo-option of a state where the program cannot go on (a test fails, or it loops without acting).
BLOCKED = Option(False, None, (), (), (), None, None)


@dataclass
class Chain:
    """The explored state space. State 0 is the start (it picks the true initial world); ``term`` and
    ``stuck`` are absorbing; states not expanded because a bound was hit are in ``frontier``."""

    engine: Engine
    states: list[tuple[Config, World, Belief] | None]
    trans: list[list[Transition]]
    term: int
    stuck: int
    frontier: set[int]
    stuck_reasons: dict[int, str]
    depth: list[int]
    exact: bool
    bound_hit: str | None = None
    parents: list[tuple[int, C.GroundAction | None]] = field(default_factory=list)
    # exploration was interrupted (Ctrl-C): the frontier is wherever it stood
    partial: bool = False
    # the stopping rule, when exploration stopped at it (``--epsilon``)
    epsilon: float | None = None
    # float beliefs (issue 17, item 2): states whose beliefs were taken for one because they agree to
    # 12 digits, with no exact proof that they are equal (only from ``starts`` given as floats): the
    # chain is then "closed by rounding" and nothing from it is exact or proved
    rounded: int = 0
    # beliefs that agree to 12 digits but differ in exact arithmetic, kept as states of their own
    split: int = 0
    # beliefs that agree to 12 digits and were proved equal in exact arithmetic, taken for one
    certified: int = 0
    # the exact beliefs of the states, replayed on demand (``Interning.exact_of``)
    interning: Interning | None = None
    # float comparisons of a degree of belief with a number that the TIE rule decided while exploring
    # (within 1e-9, taken as equal): the chain may then differ from the exact one (DESIGN.md 2)
    ties: int = 0

    def along_path(self, s: int, memo: dict[int, V], step: Callable[[V, int], V]) -> V:
        """A value defined along the breadth-first path to ``s``: ``memo`` holds it for the starts (at
        least), each other state's is ``step(its parent's value, the state)``, and each is computed
        once and kept in ``memo`` (so asking for every state costs the states, not states x depth)."""
        todo = []
        cur = s
        while cur not in memo:
            todo.append(cur)
            cur = self.parents[cur][0]
        v = memo[cur]
        for t in reversed(todo):
            v = memo[t] = step(v, t)
        return v

    @property
    def n_states(self) -> int:
        """Program states explored (the start and the two absorbing states not counted)."""
        return len(self.states) - 3

    @property
    def n_transitions(self) -> int:
        return sum(len(t.outcomes) for ts in self.trans for t in ts)

    @property
    def deterministic(self) -> bool:
        return all(len(ts) <= 1 for ts in self.trans)

    def mdp(self) -> MDP:
        m = MDP()
        for ts in self.trans:
            # a choice costs one action when nature picks an instance; stopping, getting stuck and the
            # start's pick of the true world cost none
            m.choices.append(
                [
                    ([(t, p) for t, p, _ in tr.outcomes], 1 if any(a is not None for _, _, a in tr.outcomes) else 0)
                    for tr in ts
                ]
            )
        return m

    def random_policy_chain(self) -> MDP:
        """The Markov chain of the random strategy (each option equally likely)."""
        m = MDP()
        for ts in self.trans:
            if not ts:
                m.choices.append([])
                continue
            k = len(ts)
            share: Num = rational(1, k) if self.exact else 1.0 / k
            acc: dict[int, Num] = {}
            for tr in ts:
                for t, p, _ in tr.outcomes:
                    acc[t] = acc.get(t, 0) + share * p
            m.choices.append([(list(acc.items()), 1)])  # (rewards of this chain are not used)
        return m


P = ParamSpec("P")
R = TypeVar("R")


def without_collector(fn: Callable[P, R]) -> Callable[P, R]:
    """``fn`` with Python's cycle collector paused while it runs. Exploration and analysis allocate
    millions of small objects that all stay alive, and the collector's repeated passes over them
    took up to half of the time of a large analysis. Reference counting still frees what dies; the
    collector runs as before once ``fn`` returns."""

    @functools.wraps(fn)
    def paused(*args: P.args, **kwargs: P.kwargs) -> R:
        was = gc.isenabled()
        gc.disable()
        try:
            return fn(*args, **kwargs)
        finally:
            if was:
                gc.enable()

    return paused


@without_collector
def explore(
    engine: Engine,
    *,
    max_states: int = 200_000,
    max_actions: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    starts: list[tuple[Config, World, Belief, Num]] | None = None,
    keep_weights: bool = False,
    order: Frontier | None = None,
    exact_start: Callable[[], Belief] | None = None,
) -> Chain:
    """Exploration of (configuration, true world, belief), from the initial belief (each initial world
    with its weight as the true world) or from the given ``starts``: breadth-first to the end, or in
    the ``order`` and up to the stopping rule of the given frontier policy (``BestFirst``). A program
    with choices drops the weights after its last choice, unless ``keep_weights`` (the end beliefs
    are used further). The initial belief has at most ``max_states`` worlds (E901 before any is
    built otherwise). ``progress`` is told the states, the depth reached and what is known of the
    unexplored probability. Ctrl-C stops exploring: the chain comes back ``partial``, its frontier
    where it stood. ``exact_start``: the exact belief of the ``starts`` (all share one), which float
    beliefs that agree to 12 digits are replayed from to prove them equal (see ``Interning``)."""
    exact = engine.exact
    ties_before = ties()
    one: Num = one_of(exact)
    states: list[tuple[Config, World, Belief] | None] = [None, None, None]
    trans: list[list[Transition]] = [[], [], []]
    depth = [0, 0, 0]
    parents: list[tuple[int, C.GroundAction | None]] = [(0, None), (0, None), (0, None)]
    term, stuck = 1, 2
    index: dict[tuple[Config, World, object], int] = {}
    stuck_reasons: dict[int, str] = {}
    frontier: set[int] = set()
    b0 = None
    if starts is None:
        # every initial world is a start state: the initial belief counts against the bound (E901)
        engine.model.bound_initial(max_states, "--max-states")
        b0 = engine.initial_belief()
    start_outcomes: list[tuple[int, Num, C.GroundAction | None]] = []
    queue: Frontier = order if order is not None else BreadthFirst()

    def add_state(cfg: Config, w: World, b: Belief, d: int, parent: int, a: C.GroundAction | None) -> int:
        i = len(states)
        states.append((cfg, w, b))
        trans.append([])
        depth.append(d)
        parents.append((parent, a))
        queue.add(i)
        return i

    # from the initial belief unequal beliefs are kept apart; from given starts (verify-mapping's
    # refinements, explored from every pair) they are merged and counted, which is cheaper and enough
    # for a verdict that says it is bounded
    ids = Interning(
        engine, parents, certify=starts is None or exact_start is not None, start=exact_start, split=starts is None
    )

    def intern(cfg: Config, w: World, b: Belief, d: int, parent: int, a: C.GroundAction | None) -> int:
        key = (cfg, w, b.key())
        i = index.get(key)
        if i is None:
            i = index[key] = add_state(cfg, w, b, d, parent, a)
            return i
        if b.weights is None or exact:
            return i  # the key is exact: the support, or exact weights
        got = ids.same(key, i, parent, a, b)
        if got is None:
            got = add_state(cfg, w, b, d, parent, a)
            ids.kept_apart(key, got)
        return got

    if starts is None:
        assert b0 is not None
        config0 = engine.machine.initial()
        starts = [(config0, w, b0, p) for w, p in engine.initial_worlds()]
    total0 = float(sum((p if exact else float(p) for _, _, _, p in starts), zero_of(exact))) or 1.0
    for cfg0, w, b, p in starts:
        t0 = intern(cfg0, w, b, 0, 0, None)
        start_outcomes.append((t0, p if exact else float(p), None))
        queue.flow(-1, t0, float(p) / total0)
    start = Option(True, None, (), (), (), None, None)
    trans[0] = [Transition(start, start_outcomes)]
    bound_hit = None
    sink = [-1]  # the state that stands for every run going beyond --max-actions
    expanded = 0
    deepest = 0
    partial = False
    s = -1

    def _expand(s: int) -> None:
        nonlocal bound_hit, deepest
        st = states[s]
        assert st is not None
        deepest = max(deepest, depth[s])
        cfg, w, b = st
        try:
            opts, blocked = engine.options(cfg, b)
        except ModelError as exc:
            if exc.diagnostics and exc.diagnostics[0].code == "E731":  # calls nested too deep: a bound
                frontier.add(s)
                bound_hit = bound_hit or f"calls nested deeper than {engine.machine.max_depth}"
                return
            raise with_step(exc, depth[s]) from None
        if not opts:
            loops = [bl for bl in blocked if bl.loops]
            stuck_reasons[s] = (loops or blocked)[0].reason if blocked else "the program cannot continue"
            # a program that can only loop without acting runs for ever (a self-loop); a failed test is stuck
            trans[s] = [Transition(BLOCKED, [(s if loops else stuck, one, None)])]
            return
        at_bound = max_actions is not None and depth[s] >= max_actions
        out: list[Transition] = []
        for opt in opts:
            if opt.final:
                out.append(Transition(opt, [(term, one, None)]))
                continue
            if at_bound:
                # at the bound a run may still stop (that takes no action), but not act again
                if sink[0] < 0:
                    sink[0] = len(states)
                    states.append(None)
                    trans.append([])
                    depth.append(depth[s] + 1)
                    parents.append((s, None))
                    frontier.add(sink[0])
                bound_hit = bound_hit or f"--max-actions {max_actions}"
                out.append(Transition(opt, [(sink[0], one, None)]))
                continue
            nat = engine.nature(opt, w)
            if not nat:
                stuck_reasons.setdefault(s, f"{opt.describe()} is not possible in the true world {w}")
                out.append(Transition(opt, [(stuck, one, None)]))
                continue
            outcomes: list[tuple[int, Num, C.GroundAction | None]] = []
            keep = keep_weights or not engine.hybrid or engine.machine.may_choose(opt.next)
            for a, p in nat:
                b2 = engine.successor_belief(b, a, depth[s], keep)
                t = intern(opt.next, engine.model.do(a, w), b2, depth[s] + 1, s, a)
                outcomes.append((t, p if exact else float(p), a))
                queue.flow(s, t, float(p))
            out.append(Transition(opt, outcomes))
        trans[s] = out

    def check(waiting: set[int]) -> float:
        return _reach_bound(trans, waiting | frontier | ({sink[0]} if sink[0] >= 0 else set()))

    try:
        while True:
            s = -1
            if len(states) > max_states:
                bound_hit = bound_hit or f"--max-states {max_states}"
                break  # every state found and not expanded is the frontier
            why = queue.stop(expanded, check)
            if why is not None:
                bound_hit = bound_hit or why
                break
            nxt = queue.pop()
            if nxt is None:
                break
            s = nxt
            expanded += 1
            _expand(s)
            if progress is not None and expanded % 200 == 0:
                progress(len(states) - 3, deepest, queue.unexplored)
    except KeyboardInterrupt:
        partial = True
        if s >= 0 and not trans[s]:
            frontier.add(s)
    left = queue.pending()
    frontier.update(left)
    epsilon = getattr(queue, "epsilon", None) if bound_hit and bound_hit.startswith("--epsilon") else None
    return Chain(
        engine,
        states,
        trans,
        term,
        stuck,
        frontier,
        stuck_reasons,
        depth,
        exact,
        bound_hit or ("interrupted" if partial else None),
        parents,
        partial,
        epsilon,
        ids.rounded,
        ids.split,
        ids.certified,
        ids,
        ties() - ties_before,
    )


class Interning:
    """Whether a float belief that agrees to 12 digits with a state's (the key of ``Belief.key``) is that
    state's belief, decided in exact arithmetic (issue 17, item 2).

    Floats that agree to 12 digits need not be equal: a belief-threshold loop whose beliefs converge
    gives floats that meet (even bit for bit) where the exact beliefs never do, and taking them for
    one closes an infinite chain. So each candidate is replayed exactly: a state's exact belief is the
    initial belief progressed in rationals along the actions that first led to it (``parents``),
    computed only for the states a candidate meets and kept. Equal: the same state (``certified``; a
    belief with one possible world is the point belief, in floats as in rationals, without replaying).
    Not equal: a state of its own (``split``), and later candidates are compared with each. Without
    an exact start (``certify`` False: exploration from given float beliefs) a candidate is taken for
    the state it meets, and that is counted (``rounded``): the chain is then closed by rounding; so is
    a candidate that is not equal when ``split`` is False."""

    def __init__(
        self,
        engine: Engine,
        parents: list[tuple[int, C.GroundAction | None]],
        *,
        certify: bool,
        start: Callable[[], Belief] | None = None,
        split: bool = True,
    ):
        self.engine = engine
        self.splits = split  # keep unequal beliefs apart (else merge them and count it in ``rounded``)
        self._start = start  # the exact belief of the starts (default: the initial belief)
        self.parents = parents
        self.certify = certify
        self.exact: dict[int, Belief] = {}
        self.apart: dict[object, dict[object, int]] = {}  # key -> exact belief's key -> state
        self.rounded = 0
        self.split = 0
        self.certified = 0
        self._b0: Belief | None = None
        self._pending: Belief | None = None

    def exact_of(self, s: int, like: Belief | None = None) -> Belief:
        """The exact belief of state ``s`` (kept as its support when ``like`` has no weights)."""
        todo = []
        cur = s
        while cur not in self.exact and cur != 0:
            todo.append(cur)
            cur = self.parents[cur][0]
        b = self.exact[cur] if cur != 0 else self._initial()
        for t in reversed(todo):
            b = self.exact[t] = self.step(b, self.parents[t][1])
        return b

    def _initial(self) -> Belief:
        if self._b0 is None:
            self._b0 = self._start() if self._start is not None else Belief.initial(self.engine.model, exact=True)
        return self._b0

    def step(self, b: Belief, a: C.GroundAction | None) -> Belief:
        return self._initial() if a is None else b.progress(self.engine.model, a)

    def same(self, key: object, i: int, parent: int, a: C.GroundAction | None, b: Belief) -> int | None:
        """The state the candidate (reached from ``parent`` by ``a``, float belief ``b``) is, or None
        when it must be a state of its own."""
        if len(b.support) == 1:
            # one possible world: its weight is 1, exactly in floats too (p / p), and the support is exact
            self.certified += 1
            return i
        if not self.certify:
            self.rounded += 1
            return i
        mine = self.step(self.exact_of(parent), a) if a is not None else self._initial()
        group = self.apart.get(key)
        if group is None:
            group = self.apart[key] = {self.exact_of(i).key(): i}
        j = group.get(mine.key())
        if j is not None:
            self.certified += 1
            return j
        if not self.splits:
            self.rounded += 1
            return i
        self.split += 1
        self._pending = mine
        return None

    def kept_apart(self, key: object, s: int) -> None:
        """The candidate ``same`` refused became state ``s``."""
        mine = self._pending
        assert mine is not None
        self.exact[s] = mine
        self.apart[key][mine.key()] = s


def _reach_bound(trans: list[list[Transition]], targets: set[int]) -> float:
    """An upper bound (in floats, rounded up) on the probability of reaching ``targets`` from the
    start of a partly explored chain, over every way of resolving the agent's choices."""
    m = MDP([[([(t, float(p)) for t, p, _ in tr.outcomes], 0) for tr in ts] for ts in trans])
    mode = "max" if any(len(ts) > 1 for ts in trans) else "dtmc"
    v = float(reach(m, targets, mode, exact=False)[0])
    return min(1.0, v * (1 + 1e-9) + 1e-300)


def reach_bound(edges: list[list[tuple[int, float]]], targets: set[int]) -> float:
    """``_reach_bound`` for a Markov chain given by each state's successors (no choices; a state
    without successors is absorbing)."""
    m = MDP([[(list[tuple[int, Num]](succ), 0)] if succ else [] for succ in edges])
    v = float(reach(m, targets, "dtmc", exact=False)[0])
    return min(1.0, v * (1 + 1e-9) + 1e-300)


# ---------------------------------------------------------------- the agent's decision process


def _belief_key(chain: Chain, s: int) -> object:
    """What makes the belief of state ``s`` the same as another's for the agent: its key; in floats,
    for weights over more than one world, the key of the exact belief (replayed on demand), since two
    float beliefs that agree to 12 digits may differ in exact arithmetic (DESIGN.md 2)."""
    st = chain.states[s]
    assert st is not None
    b = st[2]
    ids = chain.interning
    if chain.exact or ids is None or not ids.certify or b.weights is None or len(b.support) < 2:
        # (without an exact start, from given float beliefs, nothing can be replayed: such a chain
        # already counts its merges as ``rounded``, and is bounded by them)
        return b.key()
    return ids.exact_of(s, b).key()


def quotient(chain: Chain) -> tuple[MDP, list[int], set[int]]:
    """The decision process the agent faces: states of the chain that differ only in the true world
    are one state, since the agent's choices can depend only on what it knows (its program position
    and its belief), not on the true world. Within such a state each true world counts with its
    weight in the belief, which is the probability of that world given what the agent observed.

    Returns the process (0 start, 1 terminated, 2 stuck, as in the chain), the state of each chain
    state, and the states that are unexplored."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    n = len(chain.states)
    group = [0, 1, 2] + [-1] * (n - 3)
    members: list[list[int]] = [[0], [1], [2]]
    keys: dict[object, int] = {}
    for s in range(3, n):
        st = chain.states[s]
        # only where the agent chooses must the true world be averaged out; elsewhere a state stays
        # as it is (then no weights are needed: after the last choice they are not kept)
        chooses = st is not None and len(chain.trans[s]) > 1
        key: object = (st[0], _belief_key(chain, s)) if chooses else ("alone", s)  # type: ignore[index]
        g = keys.get(key)
        if g is None:
            g = keys[key] = len(members)
            members.append([])
        group[s] = g
        members[g].append(s)
    frontier = {group[s] for s in chain.frontier}
    q = MDP([[] for _ in members])
    for g, ms in enumerate(members):
        if g in (1, 2) or g in frontier or not chain.trans[ms[0]]:
            # absorbing: the two ends, the unexplored states, and any state an analysis added as a
            # target without a configuration of its own (a query's "terminated with the formula true")
            continue
        if g == 0:
            acc: dict[int, Num] = {}
            total: Num = sum((p for _, p, _ in chain.trans[0][0].outcomes), zero)
            for t, p, _ in chain.trans[0][0].outcomes:
                acc[group[t]] = acc.get(group[t], zero) + p / total
            q.choices[0] = [(list(acc.items()), 0)]
            continue
        weights = []
        for s in ms:
            st = chain.states[s]
            assert st is not None
            b = st[2]
            if len(ms) == 1:
                weights.append(one_of(exact))
                continue
            if b.weights is None:
                raise ModelError(
                    error(
                        "E743",
                        "the agent's choices need its belief with weights; explore with --representation beliefs",
                        None,
                    )
                )
            weights.append(b.weights[st[1]])
        wsum = sum(weights, zero)
        norm = [w / wsum if wsum else 1 / len(ms) for w in weights]
        for c in range(len(chain.trans[ms[0]])):
            succ: dict[int, Num] = {}
            reward: Num = zero
            for s, w in zip(ms, norm):
                tr = chain.trans[s][c]
                if any(a is not None for _, _, a in tr.outcomes):
                    reward += w
                for t, p, _ in tr.outcomes:
                    succ[group[t]] = succ.get(group[t], zero) + w * p
            q.choices[g].append((list(succ.items()), reward))  # type: ignore[arg-type]
    return q, group, frontier
