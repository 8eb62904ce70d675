"""Traces of an explored chain: the most likely ones, bounds on the mass of what completes, and, for
refined programs, the high-level traces and per-action statistics."""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, Union

from .. import core as C
from ..numbers import Rational, rational, zero_of
from ..semantics.machine import Event
from .chain import BLOCKED, Chain, Transition
from .linear import solve
from .markov import MDP, backward_closure, max_reach_float

Num = Union[Rational, float]


@dataclass
class TraceProb:
    trace: list[C.GroundAction]
    probability: Num
    status: Literal["terminated", "stuck", "diverged"]


@dataclass
class HLStat:
    """Per high-level action: how often it runs per run, and how many low-level actions it takes."""

    action: str
    executions: Num
    expected_actions: Num | None
    distribution: dict[int, Num]
    tail: Num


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
    ends = {chain.term, chain.stuck} | set(chain.frontier) | _idle_loops(chain)
    h = max_reach_float(m, ends)
    return [min(1.0, x) for x in h[:n]]


def top_traces(chain: Chain, k: int, max_expansions: int = 200_000) -> tuple[list[TraceProb], Num]:
    """The ``k`` most likely complete traces (terminated or stuck), by best-first search over trace
    prefixes ordered by an upper bound on their best completion (A*): each prefix's probability times
    the most likely way to end from where it stands. Traces come out in order of probability."""
    exact = chain.exact
    zero: Num = zero_of(exact)
    if k <= 0:
        return [], zero
    bound = completion_bounds(chain)
    idle = _idle_loops(chain)
    start: dict[int, Num] = {}
    for t, p, _ in chain.trans[0][0].outcomes:
        start[t] = start.get(t, zero) + p

    def priority(dist: dict[int, Num]) -> float:
        return sum(float(m) * bound[s] for s, m in dist.items())

    # Entries are ordered by their bound to 12 digits, then by their actions' names: equally likely
    # prefixes are expanded in a fixed order, whatever the last bits of the bounds.
    counter = itertools.count()
    heap: list[tuple[float, tuple[str, ...], int, tuple[object, ...], dict[int, Num]]] = []
    heapq.heappush(heap, (-round(priority(start), 12), (), next(counter), (), start))
    done: list[TraceProb] = []
    expansions = 0
    while heap and len(done) < k and expansions < max_expansions:
        _, names, _, prefix, dist = heapq.heappop(heap)
        if not dist:
            continue
        expansions += 1
        if prefix and isinstance(prefix[-1], tuple):  # a finished trace, ready when it is the best left
            status = prefix[-1][0]
            p = sum(dist.values(), zero)
            done.append(TraceProb(list(prefix[:-1]), p, status))  # type: ignore[arg-type]
            continue
        ext: dict[object, dict[int, Num]] = {}
        for s, m in dist.items():
            ts = chain.trans[s]
            if not ts or s in chain.frontier:
                continue
            share: Num = rational(1, len(ts)) if exact else 1.0 / len(ts)
            for tr in ts:
                for t, p, a in tr.outcomes:
                    label: object = a if a is not None else (_end_label(chain, t, idle),)
                    d = ext.setdefault(label, {})
                    d[t] = d.get(t, zero) + m * p * share
        for label, d in ext.items():
            if isinstance(label, tuple):  # finished: its bound is its probability
                pr = float(sum(d.values(), zero))
                name = "~" + label[0]  # (after every action's name)
            else:
                pr = priority(d)
                name = str(label)
                if pr <= 0:
                    continue
            heapq.heappush(heap, (-round(pr, 12), names + (name,), next(counter), prefix + (label,), d))
    # equally likely traces in a fixed order (by their actions), whatever order the search met them in
    done.sort(key=lambda t: (-round(float(t.probability), 12), [str(a) for a in t.trace]))
    return done, sum((t.probability for t in done), zero)


def _idle_loops(chain: Chain) -> set[int]:
    """The states where the program loops for ever without acting (a transition to itself)."""
    return {
        s for s, ts in enumerate(chain.trans) if len(ts) == 1 and ts[0].option is BLOCKED and ts[0].outcomes[0][0] == s
    }


def _end_label(chain: Chain, t: int, idle: set[int]) -> str:
    """How a run ends when it takes no further action into ``t``: it terminates, is stuck, or loops
    there for ever without acting (a state whose only transition is to itself without an action)."""
    if t == chain.term:
        return "terminated"
    if t in idle:
        return "diverged"
    return "stuck"


def _visits(
    chain: Chain, rnd: MDP, entry: dict[int, Num], inner: Callable[[int, Transition], bool]
) -> tuple[dict[int, Num], Num]:
    """Expected visits of each state, starting from ``entry``, following only the transitions for
    which ``inner`` holds (the others leave the region); and the probability of entering a part of
    the region that is never left (runs that go on there for ever, visiting it infinitely often)."""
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
    visits = solve(rows, {s: m for s, m in entry.items() if s in can_leave}, exact)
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
    share: Num = rational(1, len(ts)) if chain.exact else 1.0 / len(ts)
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
            key = (prefix, "diverged")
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
    return rational(k, len(ts)) if chain.exact else k / len(ts)
