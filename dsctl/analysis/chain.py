"""Exact analysis: the program, its true world and the agent's belief as a finite Markov chain (a
Markov decision process where the program has choices), and what follows from it exactly
(DESIGN.md 2): termination and stuck probabilities, expected number of actions, the distribution
of run lengths, the most likely traces and, for refined programs, the high-level traces."""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Union

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import one_of, zero_of
from ..semantics.belief import Belief
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Config, Event, Option
from ..semantics.model import World
from .markov import INF, MDP, Number, backward_closure, expected_reward, reach

Num = Union[Fraction, float]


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

    def path_to(self, s: int) -> tuple[int, list[C.GroundAction]]:
        """The start state a breadth-first path to ``s`` leaves from (its index among the starts), and
        the shortest trace along it."""
        acts: list[C.GroundAction] = []
        while True:
            prev, a = self.parents[s]
            if prev == 0:
                starts = [t for t, _, _ in self.trans[0][0].outcomes]
                return starts.index(s), list(reversed(acts))
            if a is not None:
                acts.append(a)
            s = prev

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
            share: Num = Fraction(1, k) if self.exact else 1.0 / k
            acc: dict[int, Num] = {}
            for tr in ts:
                for t, p, _ in tr.outcomes:
                    acc[t] = acc.get(t, 0) + share * p
            m.choices.append([(list(acc.items()), 1)])  # (rewards of this chain are not used)
        return m


def explore(
    engine: Engine,
    *,
    max_states: int = 200_000,
    max_actions: int | None = None,
    progress: Callable[[int], None] | None = None,
    starts: list[tuple[Config, World, Belief, Num]] | None = None,
) -> Chain:
    """Breadth-first exploration of (configuration, true world, belief), from the initial belief (each
    initial world with its weight as the true world) or from the given ``starts``."""
    exact = engine.exact
    one: Num = one_of(exact)
    states: list[tuple[Config, World, Belief] | None] = [None, None, None]
    trans: list[list[Transition]] = [[], [], []]
    depth = [0, 0, 0]
    parents: list[tuple[int, C.GroundAction | None]] = [(0, None), (0, None), (0, None)]
    term, stuck = 1, 2
    index: dict[tuple[Config, World, object], int] = {}
    stuck_reasons: dict[int, str] = {}
    frontier: set[int] = set()
    b0 = engine.initial_belief() if starts is None else None
    start_outcomes: list[tuple[int, Num, C.GroundAction | None]] = []
    queue: deque[int] = deque()

    def intern(cfg: Config, w: World, b: Belief, d: int, parent: int, a: C.GroundAction | None) -> int:
        key = (cfg, w, b.key())
        i = index.get(key)
        if i is None:
            i = len(states)
            index[key] = i
            states.append((cfg, w, b))
            trans.append([])
            depth.append(d)
            parents.append((parent, a))
            queue.append(i)
        return i

    if starts is None:
        assert b0 is not None
        config0 = engine.machine.initial()
        starts = [(config0, w, b0, p) for w, p in engine.initial_worlds()]
    for cfg0, w, b, p in starts:
        start_outcomes.append((intern(cfg0, w, b, 0, 0, None), p if exact else float(p), None))
    start = Option(True, None, (), (), (), None, None)
    trans[0] = [Transition(start, start_outcomes)]
    bound_hit = None
    sink = [-1]  # the state that stands for every run going beyond --max-actions
    while queue:
        s = queue.popleft()
        st = states[s]
        assert st is not None
        cfg, w, b = st
        if len(states) > max_states:
            frontier.add(s)
            bound_hit = bound_hit or f"--max-states {max_states}"
            continue
        try:
            opts, blocked = engine.options(cfg, b)
        except ModelError as exc:
            if exc.diagnostics and exc.diagnostics[0].code == "E731":  # calls nested too deep: a bound
                frontier.add(s)
                bound_hit = bound_hit or f"calls nested deeper than {engine.machine.max_depth}"
                continue
            raise with_step(exc, depth[s]) from None
        if not opts:
            loops = [bl for bl in blocked if bl.loops]
            stuck_reasons[s] = (loops or blocked)[0].reason if blocked else "the program cannot continue"
            # a program that can only loop without acting runs for ever (a self-loop); a failed test is stuck
            trans[s] = [Transition(BLOCKED, [(s if loops else stuck, one, None)])]
            continue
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
            keep_weights = not engine.hybrid or engine.machine.may_choose(opt.next)
            for a, p in nat:
                try:
                    b2 = engine.progress(b, a)
                except ModelError as exc:
                    raise with_step(exc, depth[s], a.pretty()) from None
                if not keep_weights and b2.weights is not None:
                    b2 = Belief(b2.support, None)
                t = intern(opt.next, engine.model.do(a, w), b2, depth[s] + 1, s, a)
                outcomes.append((t, p if exact else float(p), a))
            out.append(Transition(opt, outcomes))
        trans[s] = out
        if progress is not None and len(states) % 1000 == 0:
            progress(len(states))
    return Chain(engine, states, trans, term, stuck, frontier, stuck_reasons, depth, exact, bound_hit, parents)


# ---------------------------------------------------------------- the agent's decision process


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
        key: object = (st[0], st[2].key()) if chooses else ("alone", s)  # type: ignore[index]
        g = keys.get(key)
        if g is None:
            g = keys[key] = len(members)
            members.append([])
        group[s] = g
        members[g].append(s)
    frontier = {group[s] for s in chain.frontier}
    q = MDP([[] for _ in members])
    for g, ms in enumerate(members):
        if g in (1, 2) or g in frontier:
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


# ---------------------------------------------------------------- analysis


@dataclass
class Interval:
    """A value of a program with choices: its minimum and maximum over the agent's strategies."""

    min: Num
    max: Num


Value = Union[Num, Interval, None]


@dataclass
class TraceProb:
    trace: list[C.GroundAction]
    probability: Num
    status: str  # "terminated" | "stuck"


@dataclass
class HLStat:
    """Per high-level action: how often it runs per run, and how many low-level actions it takes."""

    action: str
    executions: Num
    expected_actions: Num | None
    distribution: dict[int, Num]
    tail: Num


@dataclass
class Analysis:
    """The exact analysis of a program (the enumerate object of the JSON output)."""

    representation: str
    exact: bool
    states: int
    representation_reason: str
    transitions: int
    has_choices: bool
    termination: Value
    stuck: Value
    unexplored: Value
    expected_actions: Value
    length_distribution: dict[int, Num]
    length_tail: Num
    traces: list[TraceProb]
    trace_mass: Num
    bound_hit: str | None
    hl_traces: list[tuple[list[C.GroundAction], Num, str]] = field(default_factory=list)
    hl_mass: Num = 0
    hl_stats: list[HLStat] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    strategy_note: str | None = None


def bounds(v: Value, unexplored: Value) -> tuple[Num, Num]:
    """A value computed on a cut-off chain, as the interval it is known to lie in: what the explored
    part gives, and that plus the probability of reaching the unexplored part."""
    lo = v.min if isinstance(v, Interval) else v
    hi = v.max if isinstance(v, Interval) else v
    gap = unexplored.max if isinstance(unexplored, Interval) else unexplored
    return lo, min(hi + gap, 1)  # type: ignore[operator, return-value]


def analyse(chain: Chain, *, top: int = 5, max_length: int = 400, hl: bool = True) -> Analysis:
    exact = chain.exact
    det = chain.deterministic
    notes: list[str] = []
    if det:
        mdp = chain.mdp()
        frontier = set(chain.frontier)
    else:
        # the minimum and maximum over the agent's strategies: strategies that see only its belief
        mdp, _, frontier = quotient(chain)
    term, stuck = {chain.term}, {chain.stuck}

    def value(targets: set[int]) -> Value:
        if det:
            return reach(mdp, targets, "dtmc", exact)[0]
        lo = reach(mdp, targets, "min", exact)[0]
        hi = reach(mdp, targets, "max", exact)[0]
        return Interval(lo, hi)

    termination = value(term)
    stuck_v = value(stuck)
    unexplored = value(frontier) if frontier else zero_of(exact)
    absorbing = term | stuck | frontier
    if frontier:
        expected: Value = None
        notes.append("the expected number of actions is unknown: a bound was hit before every run ended")
    elif det:
        expected = _finite_or_none(expected_reward(mdp, absorbing, "dtmc", exact)[0])
    else:
        lo = expected_reward(mdp, absorbing, "min", exact)[0]
        hi = expected_reward(mdp, absorbing, "max", exact)[0]
        expected = Interval(lo, hi)  # type: ignore[arg-type]
    rnd = chain.random_policy_chain() if not det else chain.mdp()
    dist, tail = length_distribution(chain, rnd, max_length)
    traces, mass = top_traces(chain, top)
    an = Analysis(
        chain.engine.rep.name,
        exact,
        chain.n_states,
        chain.engine.rep_reason,
        chain.n_transitions,
        not det,
        termination,
        stuck_v,
        unexplored,
        expected,
        dist,
        tail,
        traces,
        mass,
        chain.bound_hit,
        notes=notes,
        strategy_note=None
        if det
        else "distributions and traces are for the random strategy (each option equally likely)",
    )
    if hl and chain.engine.mapping is not None:
        an.hl_traces, an.hl_mass = hl_trace_distribution(chain, rnd)
        an.hl_stats = hl_statistics(chain, rnd, max_length)
    return an


def _finite_or_none(v: Number) -> Num | None:
    if isinstance(v, float) and v == INF:
        return None
    return v


def length_distribution(chain: Chain, rnd: MDP, max_length: int) -> tuple[dict[int, Num], Num]:
    """P(the run ends, terminated or stuck, after exactly n actions), for n up to ``max_length``, and
    the probability mass left beyond it (runs that are longer, or never end). In floats the bound
    grows until at most 1e-12 of the mass is left (up to 100 times ``max_length``)."""
    if not chain.exact:
        return _length_distribution_float(chain, rnd, max_length)
    exact = chain.exact
    zero: Num = zero_of(exact)
    cur: dict[int, Num] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        cur[t] = cur.get(t, zero) + p
    dist: dict[int, Num] = {}
    absorbing = {chain.term, chain.stuck}
    for n in range(max_length + 1):
        ended = zero
        nxt: dict[int, Num] = {}
        for s, m in cur.items():
            if s in chain.frontier:
                nxt[s] = nxt.get(s, zero) + m  # never resolved: stays in the tail
                continue
            for succ, _r in rnd.choices[s]:
                for t, p in succ:
                    if t in absorbing:
                        ended += m * p
                    else:
                        nxt[t] = nxt.get(t, zero) + m * p
        if ended:
            dist[n] = ended
        cur = {s: m for s, m in nxt.items() if m}
        if not cur:
            break
        if not exact and sum(cur.values()) < 1e-15:
            break
    tail = sum(cur.values(), zero)
    return dist, tail


def _length_distribution_float(chain: Chain, rnd: MDP, max_length: int) -> tuple[dict[int, Num], Num]:
    import numpy as np
    from scipy.sparse import csr_matrix

    n = len(chain.states)
    absorbing = {chain.term, chain.stuck}
    rows, cols, vals = [], [], []
    end = np.zeros(n)
    for s in range(n):
        if s in chain.frontier:
            rows.append(s)
            cols.append(s)
            vals.append(1.0)  # never resolved: stays in the tail
            continue
        for succ, _r in rnd.choices[s]:
            for t, p in succ:
                if t in absorbing:
                    end[s] += float(p)
                else:
                    rows.append(s)
                    cols.append(t)
                    vals.append(float(p))
    step = csr_matrix((vals, (rows, cols)), shape=(n, n)).T.tocsr()  # column vector form: v' = P^T v
    cur = np.zeros(n)
    for t, p, _ in chain.trans[0][0].outcomes:
        cur[t] += float(p)
    dist: dict[int, Num] = {}
    frontier = np.array(sorted(chain.frontier), dtype=int)
    for k in range(100 * max_length + 1):
        ended = float(end @ cur)
        if ended:
            dist[k] = ended
        cur = step @ cur
        live = float(cur.sum()) - (float(cur[frontier].sum()) if len(frontier) else 0.0)
        if live < 1e-15 or (k >= max_length and live < 1e-12):
            break
    return dist, float(cur.sum())


def completion_bounds(chain: Chain) -> list[float]:
    """For each state, an upper bound on the probability of any one completion from it (one
    sequence of actions to the end, terminated or stuck) under the random strategy.

    A trace's next action may come from several options and outcomes at once (two options doing the
    same action), so the bound of a state is the best, over the next action, of the sum over the ways
    to do it: the maximal probability of reaching the end in a decision process whose choices are the
    next actions (and whose missing mass goes to a sink)."""
    n = len(chain.states)
    sink = n
    m = MDP([[] for _ in range(n + 1)])
    for s, ts in enumerate(chain.trans):
        if not ts or s in chain.frontier:
            continue
        share = 1.0 / len(ts)
        by: dict[object, dict[int, float]] = {}
        for tr in ts:
            for t, p, a in tr.outcomes:
                if p:
                    label = a if a is not None else ("end", t)
                    d = by.setdefault(label, {})
                    d[t] = d.get(t, 0.0) + share * float(p)
        for d in by.values():
            mass = sum(d.values())
            succ: list[tuple[int, Num]] = list(d.items())
            if mass < 1.0 - 1e-15:
                succ.append((sink, 1.0 - mass))
            m.choices[s].append((succ, 0))
    ends = {chain.term, chain.stuck} | set(chain.frontier)
    h = reach(m, ends, "max", exact=False)
    return [min(1.0, float(x)) for x in h[:n]]


def top_traces(chain: Chain, k: int, max_expansions: int = 200_000) -> tuple[list[TraceProb], Num]:
    """The ``k`` most likely complete traces (terminated or stuck), by best-first search over trace
    prefixes ordered by an upper bound on their best completion (A*): each prefix's probability times
    the most likely way to end from where it stands. Traces come out in order of probability."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    if k <= 0:
        return [], zero
    bound = completion_bounds(chain)
    start: dict[int, Num] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        start[t] = start.get(t, zero) + p

    def priority(dist: dict[int, Num]) -> float:
        return sum(float(m) * bound[s] for s, m in dist.items())

    counter = itertools.count()
    heap: list[tuple[float, int, tuple[object, ...], dict[int, Num]]] = []
    heapq.heappush(heap, (-priority(start), next(counter), (), start))
    done: list[TraceProb] = []
    total = zero
    expansions = 0
    while heap and len(done) < k and expansions < max_expansions:
        _, _, prefix, dist = heapq.heappop(heap)
        if not dist:
            continue
        expansions += 1
        if prefix and isinstance(prefix[-1], tuple):  # a finished trace, ready when it is the best left
            status = prefix[-1][0]
            p = sum(dist.values(), zero)
            done.append(TraceProb(list(prefix[:-1]), p, status))  # type: ignore[arg-type]
            total += p
            continue
        ext: dict[object, dict[int, Num]] = {}
        for s, m in dist.items():
            ts = chain.trans[s]
            if not ts or s in chain.frontier:
                continue
            share: Num = Fraction(1, len(ts)) if exact else 1.0 / len(ts)
            for tr in ts:
                for t, p, a in tr.outcomes:
                    label: object = a if a is not None else (("terminated",) if t == chain.term else ("stuck",))
                    d = ext.setdefault(label, {})
                    d[t] = d.get(t, zero) + m * p * share
        for label, d in ext.items():
            if isinstance(label, tuple):  # finished: its bound is its probability
                heapq.heappush(heap, (-float(sum(d.values(), zero)), next(counter), prefix + (label,), d))
            else:
                pr = priority(d)
                if pr > 0:
                    heapq.heappush(heap, (-pr, next(counter), prefix + (label,), d))
    # equally likely traces in a fixed order (by their actions), whatever order the search met them in
    done.sort(key=lambda t: (-round(float(t.probability), 12), [str(a) for a in t.trace]))
    return done, total


def _visits(
    chain: Chain, rnd: MDP, entry: dict[int, Num], inner: Callable[[int, Transition], bool]
) -> tuple[dict[int, Num], Num]:
    """Expected visits of each state, starting from ``entry``, following only the transitions for
    which ``inner`` holds (the others leave the region); and the probability of entering a part of
    the region that is never left (runs that go on there for ever, visiting it infinitely often)."""
    from .markov import _solve

    exact = chain.exact
    zero: Num = zero_of(exact)
    # v = entry + v Q  ->  transpose system: v_t = entry_t + sum_s v_s Q[s][t]
    rows: dict[int, dict[int, Num]] = {}
    reachable = set(entry)
    q = deque(entry)
    while q:
        s = q.popleft()
        for tr, _share in _shares(chain, s):
            if not inner(s, tr):
                continue
            for t, _p, _ in tr.outcomes:
                if t in (chain.term, chain.stuck) or t in chain.frontier:
                    continue
                if t not in reachable:
                    reachable.add(t)
                    q.append(t)
    # the states that can leave the region (by a transition that is not inner, or into an end)
    pre: dict[int, set[int]] = {s: set() for s in reachable}
    leaves: set[int] = set()
    for s in reachable:
        for tr, _share in _shares(chain, s):
            if not inner(s, tr):
                leaves.add(s)
                continue
            for t, _p, _ in tr.outcomes:
                if t in pre:
                    pre[t].add(s)
                else:
                    leaves.add(s)
        if s in chain.frontier or not chain.trans[s]:
            leaves.add(s)
    can_leave = backward_closure(pre, leaves)
    for t in can_leave:
        rows[t] = {}
    forever: Num = sum((m for s, m in entry.items() if s not in can_leave), zero)
    for s in can_leave:
        for tr, share in _shares(chain, s):
            if not inner(s, tr):
                continue
            for t, p, _ in tr.outcomes:
                if t in rows:
                    rows[t][s] = rows[t].get(s, zero) + p * share
    visits = _solve(rows, {s: m for s, m in entry.items() if s in can_leave}, exact)  # type: ignore[arg-type]
    for s in can_leave:
        for tr, share in _shares(chain, s):
            if inner(s, tr):
                for t, p, _ in tr.outcomes:
                    if t in reachable and t not in can_leave:
                        forever += visits.get(s, zero) * p * share
    return visits, forever


def _shares(chain: Chain, s: int) -> list[tuple[Transition, Num]]:
    ts = chain.trans[s]
    if not ts:
        return []
    share: Num = Fraction(1, len(ts)) if chain.exact else 1.0 / len(ts)
    return [(tr, share) for tr in ts]


def _ends(events: tuple[Event, ...]) -> tuple[C.GroundAction, ...]:
    return tuple(e.hl for e in events if e.kind == "end")


def hl_trace_distribution(
    chain: Chain, rnd: MDP, max_prefixes: int = 200
) -> tuple[list[tuple[list[C.GroundAction], Num, str]], Num]:
    """The distribution over high-level traces (the high-level actions that completed), with how the
    run ended: exact per prefix, by solving for the expected visits between high-level events."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    start: dict[int, Num] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        start[t] = start.get(t, zero) + p
    work: deque[tuple[tuple[C.GroundAction, ...], dict[int, Num]]] = deque([((), start)])
    results: dict[tuple[tuple[C.GroundAction, ...], str], Num] = {}
    seen = 0

    def inner(s: int, tr: Transition) -> bool:
        return not tr.option.final and not _ends(tr.option.events)

    while work and seen < max_prefixes:
        prefix, entry = work.popleft()
        seen += 1
        visits, forever = _visits(chain, rnd, entry, inner)
        if forever:
            key = (prefix, "never ends")
            results[key] = results.get(key, zero) + forever
        exits: dict[tuple[C.GroundAction, ...], dict[int, Num]] = {}
        for s, v in visits.items():
            if not v:
                continue
            if s in chain.frontier:
                key = (prefix, "unexplored")
                results[key] = results.get(key, zero) + v
                continue
            for tr, share in _shares(chain, s):
                ends = _ends(tr.option.events)
                for t, p, _ in tr.outcomes:
                    m = v * p * share
                    if t == chain.term:
                        key = (prefix + ends, "terminated")
                        results[key] = results.get(key, zero) + m
                    elif t == chain.stuck:
                        key = (prefix + ends, "stuck")
                        results[key] = results.get(key, zero) + m
                    elif ends:
                        d = exits.setdefault(prefix + ends, {})
                        d[t] = d.get(t, zero) + m
        for pre, d in exits.items():
            work.append((pre, d))
    out = sorted(((list(k[0]), v, k[1]) for k, v in results.items() if v), key=lambda x: -float(x[1]))
    return out, sum((v for _, v, _ in out), zero)


def hl_statistics(chain: Chain, rnd: MDP, max_length: int) -> list[HLStat]:
    """For each ground high-level action: its expected number of executions per run, the expected
    number of low-level actions one execution takes, and the distribution of that number."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    start: dict[int, Num] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        start[t] = start.get(t, zero) + p
    visits, forever = _visits(chain, rnd, start, lambda s, tr: True)
    if forever:
        return []  # some runs never end: the expected numbers are infinite
    begins: dict[str, dict[int, Num]] = {}
    count: dict[str, Num] = {}
    tagged: dict[str, Num] = {}
    for s, v in visits.items():
        for tr, share in _shares(chain, s):
            for ev in tr.option.events:
                if ev.kind == "begin":
                    name = ev.hl.pretty()
                    count[name] = count.get(name, zero) + v * share
            if tr.option.tag is not None and not tr.option.final:
                name = tr.option.tag.pretty()
                for _t, p, _ in tr.outcomes:
                    tagged[name] = tagged.get(name, zero) + v * share * p
            # the states where a refinement begins: the option itself is the first step of the segment
            for ev in tr.option.events:
                if ev.kind == "begin":
                    d = begins.setdefault(ev.hl.pretty(), {})
                    d[s] = d.get(s, zero) + v * share
    stats = []
    first_seen = {
        name: i
        for i, name in enumerate(
            dict.fromkeys(
                ev.hl.pretty()
                for s in sorted(visits, key=lambda s: chain.depth[s])
                for tr in chain.trans[s]
                for ev in tr.option.events
                if ev.kind == "begin"
            )
        )
    }
    for name in sorted(count, key=lambda n: first_seen.get(n, 1 << 30)):
        n_exec = count[name]
        exp = tagged.get(name, zero) / n_exec if n_exec else None
        dist, tail = _segment_lengths(chain, begins.get(name, {}), name, max_length)
        stats.append(HLStat(name, n_exec, exp, dist, tail))
    return stats


def _segment_lengths(chain: Chain, entry: dict[int, Num], name: str, max_length: int) -> tuple[dict[int, Num], Num]:
    """The distribution of the number of low-level actions in one execution of high-level action
    ``name``, for a random execution (the entry states weighted by how often it begins there)."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    total = sum(entry.values(), zero)
    if not total:
        return {}, zero
    # mass at states inside the segment, before the option that begins it is taken
    cur: list[tuple[int, Num, bool]] = [(s, m / total, True) for s, m in entry.items()]
    dist: dict[int, Num] = {}
    for n in range(max_length + 1):
        ended = zero
        nxt: dict[int, Num] = {}
        for s, m, first in cur:
            if s in chain.frontier:
                continue
            for tr, share in _shares(chain, s):
                evs = tr.option.events
                if first:
                    # only the options that begin this action count
                    if not any(e.kind == "begin" and e.hl.pretty() == name for e in evs):
                        continue
                    after_begin = _after_last(evs, "begin", name)
                    share_m = m * share / _begin_share(chain, s, name)
                    if any(e.kind == "end" and e.hl.pretty() == name for e in after_begin) or tr.option.final:
                        ended += share_m
                        continue
                    mm = share_m
                elif any(e.kind == "end" and e.hl.pretty() == name for e in evs) or tr.option.final:
                    ended += m * share
                    continue
                else:
                    mm = m * share
                for t, p, _ in tr.outcomes:
                    if t in (chain.term, chain.stuck):
                        ended += mm * p
                    else:
                        nxt[t] = nxt.get(t, zero) + mm * p
        if ended:
            dist[n] = ended
        cur = [(s, m, False) for s, m in nxt.items() if m]
        if not cur or (not exact and sum(m for _, m, _ in cur) < 1e-15):
            break
    tail = sum((m for _, m, _ in cur), zero)
    return dist, tail


def _after_last(events: tuple[Event, ...], kind: str, name: str) -> tuple[Event, ...]:
    idx = max(i for i, e in enumerate(events) if e.kind == kind and e.hl.pretty() == name)
    return events[idx + 1 :]


def _begin_share(chain: Chain, s: int, name: str) -> Num:
    """The fraction of the agent's options in ``s`` that begin ``name`` (under the random strategy)."""
    ts = chain.trans[s]
    k = sum(1 for tr in ts if any(e.kind == "begin" and e.hl.pretty() == name for e in tr.option.events))
    return Fraction(k, len(ts)) if chain.exact else k / len(ts)
