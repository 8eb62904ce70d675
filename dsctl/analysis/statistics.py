"""What follows exactly from an explored chain (DESIGN.md 2): termination and stuck probabilities,
the expected number of actions, and the distribution of run lengths."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Union

from .. import core as C
from ..numbers import Rational, one_of, zero_of
from .chain import Chain, quotient, without_collector
from .markov import INF, MDP, SMALL, Number, can_reach, expected_reward, reach
from .traces import HLStat, TraceProb, hl_statistics, hl_trace_distribution, top_traces

if TYPE_CHECKING:
    from .queries import MisreadResult, Query, QueryResult

Num = Union[Rational, float]


@dataclass
class Interval:
    """A value of a program with choices: its minimum and maximum over the agent's strategies."""

    min: Num
    max: Num


Value = Union[Num, Interval, None]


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
    solver: str = "dsctl"  # who computed the probabilities and expected actions: "dsctl" | "storm"
    # runs that never end: they loop without acting, or act for ever where no end can be reached;
    # termination + stuck + diverged + unexplored = 1 (for each strategy of the agent)
    diverged: Value = 0
    # the expected actions of the explored part: a lower bound of expected_actions (equal when closed);
    # None when some explored runs never end (then the expectation is infinite)
    expected_at_least: Value = None
    partial: bool = False  # interrupted: what the exploration had reached
    # where Ctrl-C stopped it: "exploration" (the values cover the runs explored so far) or
    # "analysis" (the chain is whole; the values printed are exact, what came after was not computed)
    interrupted: str | None = None
    epsilon: float | None = None  # exploration stopped when the unexplored probability fell below it
    queries: list[QueryResult] = field(default_factory=list)
    misread: MisreadResult | None = None  # P(z_h misreads the true world at the end of some high-level step)
    # where exploration stopped early: what termination and stuck may grow to with the unexplored runs
    # (for a program with choices an Interval: the upper bound of the minimum and that of the maximum,
    # each strategy's chance of the end or the unexplored part); None when nothing is unexplored
    termination_at_most: Value = None
    stuck_at_most: Value = None
    # states taken for one because their float beliefs agree to 12 digits, not proved equal (only a
    # chain explored from given float beliefs has them): then no value is exact (DESIGN.md 2)
    rounded: int = 0
    # float comparisons of a degree of belief that the TIE rule decided while exploring (DESIGN.md 2)
    ties: int = 0


def bounds(v: Value, unexplored: Value) -> tuple[Num, Num]:
    """A value computed on a cut-off chain, as the interval it is known to lie in: what the explored
    part gives, and that plus the probability of reaching the unexplored part."""
    lo = v.min if isinstance(v, Interval) else v
    hi = v.max if isinstance(v, Interval) else v
    gap = unexplored.max if isinstance(unexplored, Interval) else unexplored
    top = hi + gap  # type: ignore[operator]
    if top > 1:
        # 1 of the value's own kind (an exact result stays a rational, written "1", not the integer 1)
        top = 1.0 if isinstance(top, float) else one_of(True)
    return lo, top  # type: ignore[return-value]


@without_collector
def analyse(
    chain: Chain, *, top: int = 5, max_length: int = 400, hl: bool = True, queries: tuple[Query, ...] = ()
) -> Analysis:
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
    diverged = _diverged(mdp, absorbing, det, exact)
    # the actions of the explored part, each run counted until it ends or leaves the explored part:
    # the expected number of actions itself when nothing is unexplored, and a lower bound otherwise
    # (the unexplored runs take at least the actions that brought them there)
    if det:
        explored_part: Value = _finite_or_none(expected_reward(mdp, absorbing, "dtmc", exact)[0])
    else:
        lo = expected_reward(mdp, absorbing, "min", exact)[0]
        hi = expected_reward(mdp, absorbing, "max", exact)[0]
        explored_part = Interval(lo, hi)
    expected: Value = None if frontier else explored_part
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
        {},
        zero_of(exact),
        [],
        zero_of(exact),
        chain.bound_hit,
        notes=notes,
        expected_at_least=explored_part,
        partial=chain.partial,
        interrupted="exploration" if chain.partial else None,
        epsilon=chain.epsilon,
        strategy_note=None
        if det
        else "distributions and traces are for the random strategy (each option equally likely)",
        diverged=diverged,
        rounded=chain.rounded,
        ties=chain.ties,
    )
    if frontier:
        an.termination_at_most, an.stuck_at_most = (
            _at_most(v, unexplored, mdp, t, frontier, det, exact) for v, t in ((termination, term), (stuck_v, stuck))
        )
    # The probabilities above are the result; what follows describes the runs further. Ctrl-C here
    # keeps the result and says what was not computed (issue 18, item 7); before, it propagates.
    stage = "the run lengths"
    try:
        rnd = chain.random_policy_chain() if not det else mdp
        an.length_distribution, an.length_tail = length_distribution(chain, rnd, max_length)
        stage = "the most likely traces"
        an.traces, an.trace_mass = top_traces(chain, top)
        if queries:
            from .queries import query_probability

            stage = "the queries"
            an.queries = [query_probability(chain, q) for q in queries]
        if hl and chain.engine.mapping is not None:
            from .queries import misread_probability

            stage = "the misread probability and the high-level traces"
            an.misread = misread_probability(chain)
            an.hl_traces, an.hl_mass = hl_trace_distribution(chain, rnd)
            an.hl_stats = hl_statistics(chain, rnd, max_length)
    except KeyboardInterrupt:
        an.partial = True
        an.interrupted = "analysis"
        an.notes.append(f"interrupted during the analysis: {stage} and what follows them were not computed")
    return an


def _at_most(
    v: Value, unexplored: Value, mdp: MDP, targets: set[int], frontier: set[int], det: bool, exact: bool
) -> Value:
    """The upper bound of a probability computed on a cut-off chain: the chance of reaching the
    targets or the unexplored part; for a program with choices, for the minimum and the maximum
    apart (each no more than 1, in the value's own kind of number)."""
    if det:
        return bounds(v, unexplored)[1]
    one = one_of(exact)
    both = targets | frontier
    return Interval(min(reach(mdp, both, "min", exact)[0], one), min(reach(mdp, both, "max", exact)[0], one))


def _diverged(mdp: MDP, ends: set[int], det: bool, exact: bool) -> Value:
    """The probability of a run that never ends: one that reaches a state from which no end
    (terminated, stuck, or the unexplored part) can be reached, such as a loop that takes no action.
    In a finite chain every other run reaches an end with probability 1, so this is what
    termination, stuck and unexplored leave of 1."""
    if det:
        never = set(range(mdp.n)) - can_reach(mdp, ends)
        return reach(mdp, never, "dtmc", exact)[0] if never else zero_of(exact)
    # the agent's strategies: diverging is avoiding every end, 1 - the chance of reaching one (a
    # strategy may cycle for ever even where an end can always be reached)
    one = one_of(exact)
    lo = reach(mdp, ends, "max", exact)[0]
    hi = reach(mdp, ends, "min", exact)[0]
    return Interval(max(one - lo, zero_of(exact)), max(one - hi, zero_of(exact)))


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
    tail = sum(cur.values(), zero)
    return dist, tail


def _length_distribution_float(chain: Chain, rnd: MDP, max_length: int) -> tuple[dict[int, Num], Num]:
    if len(chain.states) <= SMALL:
        return _length_distribution_py(chain, rnd, max_length)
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
    # the mass that ends in a step is gathered from the few states next to an end, by numpy's own
    # sum (a BLAS dot product over every state, with its threads, cost ten times the step itself)
    ends = np.flatnonzero(end)
    end_p = end[ends]
    for k in range(100 * max_length + 1):
        ended = float((cur[ends] * end_p).sum())
        if ended:
            dist[k] = ended
        cur = step @ cur
        live = float(cur.sum()) - (float(cur[frontier].sum()) if len(frontier) else 0.0)
        if live < 1e-15 or (k >= max_length and live < 1e-12):
            break
    return dist, float(cur.sum())


def _length_distribution_py(chain: Chain, rnd: MDP, max_length: int) -> tuple[dict[int, Num], Num]:
    """The float length distribution of a small chain in pure Python (the same iteration as with
    sparse matrices: no numpy to import for a chain of a few hundred states)."""
    absorbing = {chain.term, chain.stuck}
    frontier = chain.frontier
    step: list[list[tuple[int, float]]] = []
    end = [0.0] * len(chain.states)
    for s in range(len(chain.states)):
        out: list[tuple[int, float]] = []
        if s in frontier:
            out.append((s, 1.0))  # never resolved: stays in the tail
        else:
            for succ, _r in rnd.choices[s]:
                for t, p in succ:
                    if t in absorbing:
                        end[s] += float(p)
                    else:
                        out.append((t, float(p)))
        step.append(out)
    cur: dict[int, float] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        cur[t] = cur.get(t, 0.0) + float(p)
    dist: dict[int, Num] = {}
    for k in range(100 * max_length + 1):
        ended = 0.0
        for s, m in cur.items():
            if end[s]:
                ended += end[s] * m
        if ended:
            dist[k] = ended
        nxt: dict[int, float] = {}
        for s, m in cur.items():
            for t, p in step[s]:
                nxt[t] = nxt.get(t, 0.0) + p * m
        cur = {s: m for s, m in nxt.items() if m}
        live = sum(cur.values()) - sum(m for s, m in cur.items() if s in frontier)
        if live < 1e-15 or (k >= max_length and live < 1e-12):
            break
    return dist, sum(cur.values())
