"""Markov chains and Markov decision processes: reachability probabilities and expected numbers of
actions, exactly (rationals, by elimination and policy iteration) or in floats (sparse linear
algebra and value iteration), with the graph precomputations that make both well defined."""

from __future__ import annotations

import heapq
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Union

from ..numbers import one_of, zero_of

Number = Union[Fraction, float]


@dataclass
class MDP:
    """States 0..n-1; ``choices[s]`` lists the agent's choices in s, each a list of (successor,
    probability) pairs with a reward (the number of actions it takes: 1 or 0). A state without
    choices is absorbing."""

    choices: list[list[tuple[list[tuple[int, Number]], int]]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.choices)

    @property
    def deterministic(self) -> bool:
        """A Markov chain: at most one choice everywhere."""
        return all(len(c) <= 1 for c in self.choices)

    def predecessors(self) -> list[set[int]]:
        pre: list[set[int]] = [set() for _ in range(self.n)]
        for s, chs in enumerate(self.choices):
            for succ, _ in chs:
                for t, p in succ:
                    if p:
                        pre[t].add(s)
        return pre


def absorb(mdp: MDP, states: set[int]) -> MDP:
    """The same process with ``states`` made absorbing: once a target is reached, what follows it
    does not matter."""
    if not any(mdp.choices[s] for s in states):
        return mdp
    return MDP([[] if s in states else chs for s, chs in enumerate(mdp.choices)])


# ---------------------------------------------------------------- graph precomputations


def backward_closure(pre: Sequence[set[int]] | dict[int, set[int]], seeds: set[int]) -> set[int]:
    """``seeds`` and every state with a path into them, given each state's predecessors."""
    seen = set(seeds)
    q = deque(seeds)
    while q:
        t = q.popleft()
        for s in pre[t]:
            if s not in seen:
                seen.add(s)
                q.append(s)
    return seen


def can_reach(mdp: MDP, targets: set[int]) -> set[int]:
    """States from which some choice sequence reaches ``targets`` with positive probability."""
    return backward_closure(mdp.predecessors(), targets)


def must_reach_positive(mdp: MDP, targets: set[int]) -> set[int]:
    """States from which *every* strategy reaches ``targets`` with positive probability (the
    complement of Prob0A: the states where no strategy can avoid the targets forever for sure)."""
    # Prob0A: the greatest set of non-target states where some choice keeps every successor inside.
    avoid = set(range(mdp.n)) - set(targets)
    changed = True
    while changed:
        changed = False
        for s in list(avoid):
            chs = mdp.choices[s]
            if not chs:
                continue  # absorbing, not a target: avoids forever
            if not any(all(t in avoid for t, p in succ if p) for succ, _ in chs):
                avoid.discard(s)
                changed = True
    return set(range(mdp.n)) - avoid


def almost_surely(mdp: MDP, targets: set[int], mode: str) -> set[int]:
    """States that reach ``targets`` with probability 1: under the best strategy (``max``), under
    every strategy (``min``), or in the chain (``dtmc``)."""
    mdp = absorb(mdp, targets)
    if mode == "max":
        # Prob1E: greatest fixpoint of states with a choice staying in the set and reaching targets.
        u = set(range(mdp.n))
        while True:
            r = set(targets)
            changed = True
            while changed:
                changed = False
                for s in u:
                    if s in r:
                        continue
                    for succ, _ in mdp.choices[s]:
                        live = [t for t, p in succ if p]
                        if live and all(t in u for t in live) and any(t in r for t in live):
                            r.add(s)
                            changed = True
                            break
            if r == u:
                return u
            u = r
    # min / dtmc: the states from which no strategy can reach a state that misses the targets.
    reach_t = must_reach_positive(mdp, targets) if mode == "min" else can_reach(mdp, targets)
    bad = set(range(mdp.n)) - reach_t
    # states that can reach a bad state (under some strategy) are not almost sure
    can_bad = can_reach(mdp, bad) if bad else set()
    return set(range(mdp.n)) - can_bad


# ---------------------------------------------------------------- linear systems


def _solve_exact(rows: dict[int, dict[int, Fraction]], rhs: dict[int, Fraction]) -> dict[int, Fraction]:
    """Solve  x_i = sum_j rows[i][j] x_j + rhs[i]  over the states in ``rows`` (a contraction), by
    sparse Gaussian elimination in rationals."""
    return _eliminate(rows, rhs, Fraction(0))  # type: ignore[arg-type, return-value]


def _eliminate(rows: dict[int, dict[int, Number]], rhs: dict[int, Number], zero: Number) -> dict[int, Number]:
    """Sparse Gaussian elimination of  (I - A) x = b,  fewest occurrences first (small fill-in), in
    the arithmetic of ``zero``: rationals, or floats for small systems (I - A of a substochastic A
    needs no pivoting)."""
    eq: dict[int, dict[int, Number]] = {}
    b: dict[int, Number] = {}
    for i, row in rows.items():
        r = {j: -p for j, p in row.items() if p}
        r[i] = r.get(i, zero) + 1
        eq[i] = r
        b[i] = rhs.get(i, zero)
    cols: dict[int, set[int]] = {}
    for i, r in eq.items():
        for j in r:
            cols.setdefault(j, set()).add(i)
    order: list[int] = []
    remaining = set(eq)
    # the variable with the fewest occurrences first, from a heap of (occurrences, variable) whose
    # stale entries are skipped
    heap = [(len(cols.get(k, ())), k) for k in remaining]
    heapq.heapify(heap)
    while remaining:
        c, i = heapq.heappop(heap)
        if i not in remaining:
            continue
        now = len(cols.get(i, ()))
        if now != c:
            heapq.heappush(heap, (now, i))
            continue
        remaining.discard(i)
        order.append(i)
        piv_row = eq[i]
        piv = piv_row.get(i, zero)
        if piv == 0:
            raise ArithmeticError("singular system")
        inv = 1 / piv
        piv_row = {j: v * inv for j, v in piv_row.items()}
        piv_row[i] = zero + 1  # exactly (in floats v * (1 / v) need not be 1)
        eq[i] = piv_row
        b[i] *= inv
        for k in list(cols.get(i, ())):
            if k == i or k not in remaining:
                continue
            rk = eq[k]
            f = rk.pop(i, None)
            if not f:
                continue
            cols[i].discard(k)
            for j, v in piv_row.items():
                if j == i:
                    continue
                nv = rk.get(j, zero) - f * v
                if nv:
                    rk[j] = nv
                    col = cols.setdefault(j, set())
                    if k not in col:
                        col.add(k)
                        if j in remaining:
                            heapq.heappush(heap, (len(col), j))
                else:
                    rk.pop(j, None)
                    cols.get(j, set()).discard(k)
            b[k] -= f * b[i]
    x: dict[int, Number] = {}
    for i in reversed(order):
        r = eq[i]
        val = b[i]
        for j, v in r.items():
            if j != i:
                val -= v * x[j]
        x[i] = val
    return x


def _solve_float(rows: dict[int, dict[int, float]], rhs: dict[int, float]) -> dict[int, float]:
    idx = {s: k for k, s in enumerate(rows)}
    n = len(idx)
    if n == 0:
        return {}

    if n <= SMALL:
        # no numpy or BLAS for a small system: their import costs more than the solve
        return {s: float(v) for s, v in _eliminate(rows, rhs, 0.0).items()}  # type: ignore[arg-type]
    import numpy as np
    from scipy.sparse import csr_matrix, identity
    from scipy.sparse.linalg import spsolve

    ri, ci, vals = [], [], []
    for s, row in rows.items():
        for t, p in row.items():
            ri.append(idx[s])
            ci.append(idx[t])
            vals.append(p)
    mat = identity(n, format="csr") - csr_matrix((vals, (ri, ci)), shape=(n, n))
    bvec = np.array([rhs.get(s, 0.0) for s in rows])
    sol = spsolve(mat.tocsc(), bvec)
    return {s: float(sol[idx[s]]) for s in rows}


SMALL = 2000
"""Systems up to this many unknowns are solved in pure Python (sparse elimination), larger ones by
scipy's sparse solver."""


def _solve(rows: dict[int, dict[int, Number]], rhs: dict[int, Number], exact: bool) -> dict[int, Number]:
    if exact:
        return dict(_solve_exact(rows, rhs))  # type: ignore[arg-type]
    return dict(_solve_float(rows, rhs))  # type: ignore[arg-type]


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
    sol = _solve(rows, rhs, exact)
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
    pol = _towards(mdp, targets) if mode == "max" else [0] * mdp.n
    better = (lambda a, b: a > b) if mode == "max" else (lambda a, b: a < b)
    eps = Fraction(0) if exact else 1e-12
    for _ in range(10_000):
        vals = _reach_policy_fixed(mdp, targets, pol, exact, zero, one)
        changed = False
        for s in range(mdp.n):
            chs = mdp.choices[s]
            if len(chs) <= 1 or s in zero or s in one or s in targets:
                continue
            cur = vals[s]
            best_c, best_v = pol[s], cur
            for c, (succ, _) in enumerate(chs):
                v = sum((p * vals[t] for t, p in succ), zero_of(exact))
                if better(v, best_v + (eps if mode == "max" else -eps)):
                    best_c, best_v = c, v
            if best_c != pol[s]:
                pol[s] = best_c
                changed = True
        if not changed:
            return vals
    raise ArithmeticError("policy iteration did not converge")  # pragma: no cover


def _reach_policy_fixed(
    mdp: MDP, targets: set[int], pol: Sequence[int], exact: bool, zero: set[int], one: set[int]
) -> list[Number]:
    # the states of value 0 and 1 are settled: make them absorbing, so that the policy's system
    # uses their values instead of what the policy would do there
    fixed = absorb(mdp, zero | one)
    return _reach_policy(fixed, targets | one, pol, exact)


def _towards(mdp: MDP, targets: set[int]) -> list[int]:
    """A policy that picks, in every state, a choice with a successor closest to the targets."""
    dist = _distances(mdp, targets)
    far = 1 << 30
    pol = [0] * mdp.n
    for s in range(mdp.n):
        chs = mdp.choices[s]
        if chs:
            pol[s] = min(range(len(chs)), key=lambda c: min((dist.get(t, far) for t, p in chs[c][0] if p), default=far))
    return pol


def _distances(mdp: MDP, targets: set[int]) -> dict[int, int]:
    pre = mdp.predecessors()
    dist = {t: 0 for t in targets}
    q = deque(targets)
    while q:
        t = q.popleft()
        for s in pre[t]:
            if s not in dist:
                dist[s] = dist[t] + 1
                q.append(s)
    return dist


def max_reach_float(mdp: MDP, targets: set[int]) -> list[float]:
    """The maximal probability of reaching ``targets``, in floats, in time linear in the process
    where it is acyclic: strongly connected components are solved one by one, successors first
    (Tarjan's order); a state outside every cycle is one maximum of sums, and only a component
    with a cycle is solved as a small process of its own, its exits folded into a target and a sink
    with the exits' values."""
    mdp = absorb(mdp, targets)
    n = mdp.n
    h = [0.0] * n
    for comp in _sccs(mdp):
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
        vals = reach(sub, {k}, "max", exact=False)
        for s, i in local.items():
            h[s] = float(vals[i])
    return h


def _sccs(mdp: MDP) -> list[list[int]]:
    """The strongly connected components of the process's graph (edges of positive probability),
    each after every component it can reach (Tarjan's algorithm, without recursion)."""
    n = mdp.n
    succs = [[t for succ, _ in chs for t, p in succ if p] for chs in mdp.choices]
    index = [-1] * n
    low = [0] * n
    on = [False] * n
    stack: list[int] = []
    out: list[list[int]] = []
    counter = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        work = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on[root] = True
        while work:
            v, i = work[-1]
            sv = succs[v]
            if i < len(sv):
                work[-1] = (v, i + 1)
                w = sv[i]
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on[w] = True
                    work.append((w, 0))
                elif on[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            work.pop()
            if work:
                u = work[-1][0]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on[w] = False
                    comp.append(w)
                    if w == v:
                        break
                out.append(comp)
    return out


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
            rhs[s] = Fraction(r) if exact else float(r)
    for s, v in _solve(rows, rhs, exact).items():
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
    pol = _towards(restricted, absorbing) if mode == "min" else [0] * mdp.n
    better = (lambda a, b: a > b) if mode == "max" else (lambda a, b: a < b)
    eps = Fraction(0) if exact else 1e-12
    for _ in range(10_000):
        vals = _reward_policy(restricted, absorbing, pol, exact)
        for s in range(mdp.n):
            if s not in sure and s not in absorbing:
                vals[s] = INF
        changed = False
        for s in range(mdp.n):
            chs = restricted.choices[s]
            if len(chs) <= 1 or s not in sure:
                continue
            best_c, best_v = pol[s], vals[s]
            for c, (succ, r) in enumerate(chs):
                v = r + sum((p * vals[t] for t, p in succ if p), zero_of(exact))
                if better(v, best_v + (eps if mode == "max" else -eps)):
                    best_c, best_v = c, v
            if best_c != pol[s]:
                pol[s] = best_c
                changed = True
        if not changed:
            return vals
    raise ArithmeticError("policy iteration did not converge")  # pragma: no cover
