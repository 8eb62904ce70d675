"""Markov chains and Markov decision processes: reachability probabilities and expected numbers of
actions, exactly (rationals, by elimination and policy iteration) or in floats (sparse linear
algebra and policy iteration), after the graph precomputations (``mdp``) that make both well
defined. The linear systems are solved in ``linear``."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from ..numbers import ZERO, one_of, rational, zero_of
from .linear import SMALL, solve
from .mdp import (
    MDP,
    Number,
    absorb,
    almost_surely,
    backward_closure,
    can_reach,
    must_reach_positive,
    sccs,
    towards,
)

__all__ = [
    "INF",
    "MDP",
    "SMALL",
    "Number",
    "absorb",
    "almost_surely",
    "backward_closure",
    "can_reach",
    "expected_reward",
    "max_reach_float",
    "must_reach_positive",
    "reach",
    "solve",
]


# ---------------------------------------------------------------- reachability


def reach(
    mdp: MDP, targets: set[int], mode: str = "dtmc", exact: bool = False, policy: list[int] | None = None
) -> list[Number]:
    """The probability of eventually reaching ``targets`` from each state: in the chain (``dtmc``, or
    under a fixed ``policy``), or the ``min``/``max`` over the agent's strategies."""
    mdp = absorb(mdp, targets)
    if mode in ("min", "max") and not mdp.deterministic:
        return _reach_opt(mdp, targets, mode, exact)
    pol = policy or [0] * mdp.n
    return _reach_policy(mdp, targets, pol, exact)


def _reach_policy(mdp: MDP, targets: set[int], pol: Sequence[int], exact: bool) -> list[Number]:
    mdp = absorb(mdp, targets)
    chain = MDP([[mdp.choices[s][pol[s]]] if mdp.choices[s] else [] for s in range(mdp.n)])
    pos = can_reach(chain, targets)
    one = almost_surely(chain, targets, "dtmc")
    x: list[Number] = [zero_of(exact)] * mdp.n
    rows: dict[int, dict[int, Number]] = {}
    rhs: dict[int, Number] = {}
    for s in range(mdp.n):
        if s in one:
            x[s] = one_of(exact)
        elif s in pos:
            succ, _ = chain.choices[s][0]
            row: dict[int, Number] = {}
            acc: Number = zero_of(exact)
            for t, p in succ:
                if t in one:
                    acc += p
                elif t in pos:
                    row[t] = row.get(t, zero_of(exact)) + p
            rows[s] = row
            rhs[s] = acc
    sol = solve(rows, rhs, exact)
    for s, v in sol.items():
        x[s] = v
    return x


def _reach_opt(mdp: MDP, targets: set[int], mode: str, exact: bool) -> list[Number]:
    """Policy iteration for min/max reachability, after the qualitative precomputation (the states of
    value 0 and of value 1 are fixed first, which makes every policy's system well posed)."""
    if mode == "max":
        zero = set(range(mdp.n)) - can_reach(mdp, targets)
    else:
        zero = set(range(mdp.n)) - must_reach_positive(mdp, targets)
    one = almost_surely(mdp, targets, mode)
    # initial policy: for max, a choice that moves towards the targets; for min, any choice
    pol = towards(mdp, targets) if mode == "max" else [0] * mdp.n
    settled = zero | one | targets
    return _improve(
        mdp,
        pol,
        lambda p: _reach_policy_fixed(mdp, targets, p, exact, zero, one),
        lambda s: s in settled,
        mode,
        exact,
        rewards=False,
    )


def _reach_policy_fixed(
    mdp: MDP, targets: set[int], pol: Sequence[int], exact: bool, zero: set[int], one: set[int]
) -> list[Number]:
    # the states of value 0 and 1 are settled: make them absorbing, so that the policy's system
    # uses their values instead of what the policy would do there
    fixed = absorb(mdp, zero | one)
    return _reach_policy(fixed, targets | one, pol, exact)


def max_reach_float(mdp: MDP, targets: set[int]) -> list[float]:
    """The maximal probability of reaching ``targets``, in floats, in time linear in the process
    where it is acyclic: strongly connected components are solved one by one, successors first
    (Tarjan's order); a state outside every cycle is one maximum of sums, and only a component
    with a cycle is solved as a small process of its own, its exits folded into a target and a sink
    with the exits' values."""
    mdp = absorb(mdp, targets)
    n = mdp.n
    h = [0.0] * n
    for comp in sccs(mdp):
        if len(comp) == 1:
            s = comp[0]
            if s in targets:
                h[s] = 1.0
                continue
            # one state, perhaps with a self-loop: a choice taken for ever reaches the targets with
            # its exit value over the mass that leaves (staying for ever reaches nothing)
            best = 0.0
            for succ, _ in mdp.choices[s]:
                v = stay = 0.0
                for t, p in succ:
                    if t == s:
                        stay += float(p)
                    else:
                        v += float(p) * h[t]
                if stay:
                    v = v / (1.0 - stay) if stay < 1.0 else 0.0
                if v > best:
                    best = v
            h[s] = best
            continue
        local = {s: i for i, s in enumerate(comp)}
        k = len(comp)
        sub = MDP([[] for _ in range(k + 2)])
        for s, i in local.items():
            for succ, _ in mdp.choices[s]:
                inside: list[tuple[int, Number]] = []
                win = lose = 0.0
                for t, p in succ:
                    j = local.get(t)
                    if j is not None:
                        inside.append((j, float(p)))
                    else:
                        win += float(p) * h[t]
                        lose += float(p) * (1.0 - h[t])
                if win:
                    inside.append((k, win))
                if lose:
                    inside.append((k + 1, lose))
                sub.choices[i].append((inside, 0))
        vals = max_reach_small(sub, k) if k <= SMALL_COMPONENT else reach(sub, {k}, "max", exact=False)
        for s, i in local.items():
            h[s] = float(vals[i])
    return h


SMALL_COMPONENT = 12
"""Cyclic components up to this many states are solved by ``max_reach_small``; larger ones by
``reach``, its reference."""


def max_reach_small(mdp: MDP, target: int) -> list[float]:
    """The maximal probability of reaching the one absorbing state ``target`` of a small process, in
    floats: the policy iteration of ``reach`` without its general precomputations, each policy's
    system solved densely. States that cannot reach the target have value 0; under a policy, the
    states that reach the target with positive probability form a system with a unique solution,
    and the others have value 0 (``reach(mdp, {target}, "max")`` is the reference)."""
    n = mdp.n
    choices = [[[(t, float(p)) for t, p in succ if p] for succ, _ in chs] for chs in mdp.choices]
    choices[target] = []
    pre: list[set[int]] = [set() for _ in range(n)]
    for s, chs in enumerate(choices):
        for succ in chs:
            for t, _p in succ:
                pre[t].add(s)
    able = backward_closure(pre, {target})
    # the first policy moves towards the target (a choice with a successor nearest to it)
    dist = {target: 0}
    frontier = [target]
    while frontier:
        nxt = []
        for t in frontier:
            for s in pre[t]:
                if s not in dist:
                    dist[s] = dist[t] + 1
                    nxt.append(s)
        frontier = nxt
    far = 1 << 30
    pol = [
        min(range(len(chs)), key=lambda c: min((dist.get(t, far) for t, _p in chs[c]), default=far)) if chs else 0
        for chs in choices
    ]
    for _ in range(10_000):
        vals = _policy_values(choices, pol, target)
        changed = False
        for s, chs in enumerate(choices):
            if len(chs) <= 1 or s not in able or s == target:
                continue
            best_c, best_v = pol[s], vals[s]
            for c, succ in enumerate(chs):
                v = sum(p * vals[t] for t, p in succ)
                if v > best_v + 1e-12:
                    best_c, best_v = c, v
            if best_c != pol[s]:
                pol[s] = best_c
                changed = True
        if not changed:
            return vals
    raise ArithmeticError("policy iteration did not converge")  # pragma: no cover


def _policy_values(choices: list[list[list[tuple[int, float]]]], pol: list[int], target: int) -> list[float]:
    """The probability of reaching ``target`` under ``pol``: 0 where it cannot be reached, else the
    solution of  x = A x + b  over the states that can reach it, by Gaussian elimination with
    partial pivoting."""
    n = len(choices)
    pre: list[list[int]] = [[] for _ in range(n)]
    for s, chs in enumerate(choices):
        if chs and s != target:
            for t, _p in chs[pol[s]]:
                pre[t].append(s)
    live = backward_closure(pre, {target}) - {target}
    vals = [0.0] * n
    vals[target] = 1.0
    if not live:
        return vals
    order = sorted(live)
    idx = {s: i for i, s in enumerate(order)}
    m = len(order)
    a = [[0.0] * (m + 1) for _ in range(m)]
    for s, i in idx.items():
        row = a[i]
        row[i] += 1.0
        for t, p in choices[s][pol[s]]:
            if t == target:
                row[m] += p
            else:
                j = idx.get(t)
                if j is not None:
                    row[j] -= p
    for c in range(m):
        piv = max(range(c, m), key=lambda r: abs(a[r][c]))
        a[c], a[piv] = a[piv], a[c]
        pc = a[c]
        inv = 1.0 / pc[c]
        for r in range(c + 1, m):
            f = a[r][c] * inv
            if f:
                ar = a[r]
                for j in range(c, m + 1):
                    ar[j] -= f * pc[j]
    x = [0.0] * m
    for c in range(m - 1, -1, -1):
        pc = a[c]
        x[c] = (pc[m] - sum(pc[j] * x[j] for j in range(c + 1, m))) / pc[c]
    for s, i in idx.items():
        vals[s] = x[i]
    return vals


# ---------------------------------------------------------------- expected rewards


INF = float("inf")


def expected_reward(mdp: MDP, absorbing: set[int], mode: str = "dtmc", exact: bool = False) -> list[Number]:
    """The expected total reward (number of actions) until an ``absorbing`` state: infinite where
    absorption is not certain (under the chain, the worst strategy for ``max``, the best for ``min``)."""
    mdp = absorb(mdp, absorbing)
    if mode in ("min", "max") and not mdp.deterministic:
        return _reward_opt(mdp, absorbing, mode, exact)
    pol = [0] * mdp.n
    return _reward_policy(mdp, absorbing, pol, exact)


def _reward_policy(mdp: MDP, absorbing: set[int], pol: Sequence[int], exact: bool) -> list[Number]:
    chain = MDP([[mdp.choices[s][pol[s]]] if mdp.choices[s] else [] for s in range(mdp.n)])
    sure = almost_surely(chain, absorbing, "dtmc")
    x: list[Number] = [INF] * mdp.n
    rows: dict[int, dict[int, Number]] = {}
    rhs: dict[int, Number] = {}
    for s in range(mdp.n):
        if s in absorbing:
            x[s] = zero_of(exact)
        elif s in sure:
            succ, r = chain.choices[s][0]
            rows[s] = {}
            for t, p in succ:
                if t not in absorbing and p:
                    rows[s][t] = rows[s].get(t, zero_of(exact)) + p
            rhs[s] = rational(r) if exact else float(r)
    for s, v in solve(rows, rhs, exact).items():
        x[s] = v
    return x


def _reward_opt(mdp: MDP, absorbing: set[int], mode: str, exact: bool) -> list[Number]:
    if mode == "max":
        sure = almost_surely(mdp, absorbing, "min")  # every strategy is absorbed
    else:
        sure = almost_surely(mdp, absorbing, "max")  # some strategy is absorbed
    # restrict choices to those that keep absorption certain
    restricted = MDP(
        [
            [
                (succ, r)
                for succ, r in mdp.choices[s]
                if s not in sure or all(t in sure or t in absorbing for t, p in succ if p)
            ]
            for s in range(mdp.n)
        ]
    )
    # for min, start from a policy that is absorbed for sure (every state moves towards absorption)
    pol = towards(restricted, absorbing) if mode == "min" else [0] * mdp.n

    def evaluate(p: list[int]) -> list[Number]:
        vals = _reward_policy(restricted, absorbing, p, exact)
        for s in range(mdp.n):
            if s not in sure and s not in absorbing:
                vals[s] = INF
        return vals

    return _improve(restricted, pol, evaluate, lambda s: s not in sure, mode, exact, rewards=True)


# ---------------------------------------------------------------- policy iteration


def _improve(
    mdp: MDP,
    pol: list[int],
    evaluate: Callable[[list[int]], list[Number]],
    settled: Callable[[int], bool],
    mode: str,
    exact: bool,
    *,
    rewards: bool,
) -> list[Number]:
    """Policy iteration, for min/max reachability and min/max expected rewards alike: evaluate the
    policy ``pol`` (changed in place), then switch every state that is not ``settled`` to a choice
    that is better by more than the tolerance (none in rationals, 1e-12 in floats), until no state
    switches. A choice's value is the expectation of the successors' values, plus its reward when
    ``rewards``. Returns the values of the last policy."""
    better = (lambda a, b: a > b) if mode == "max" else (lambda a, b: a < b)
    eps = ZERO if exact else 1e-12
    margin = eps if mode == "max" else -eps
    zero = zero_of(exact)
    for _ in range(10_000):
        vals = evaluate(pol)
        changed = False
        for s in range(mdp.n):
            chs = mdp.choices[s]
            if len(chs) <= 1 or settled(s):
                continue
            best_c, best_v = pol[s], vals[s]
            for c, (succ, r) in enumerate(chs):
                # (a successor of probability 0 may have an infinite value: it does not count)
                v = sum((p * vals[t] for t, p in succ if p), zero)
                if rewards:
                    v = r + v
                if better(v, best_v + margin):
                    best_c, best_v = c, v
            if best_c != pol[s]:
                pol[s] = best_c
                changed = True
        if not changed:
            return vals
    raise ArithmeticError("policy iteration did not converge")  # pragma: no cover
