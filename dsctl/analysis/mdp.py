"""Markov decision processes as dsctl's analyses see them (states 0..n-1, choices of (successor,
probability) lists with a reward), and the graph computations on them that need no arithmetic:
which states can or must reach a set, with positive probability or almost surely, strongly
connected components, and distances."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Union

from ..numbers import Rational

Number = Union[Rational, float]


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


def backward_closure(pre: Sequence[Iterable[int]] | Mapping[int, Iterable[int]], seeds: set[int]) -> set[int]:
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


def towards(mdp: MDP, targets: set[int]) -> list[int]:
    """A policy that picks, in every state, a choice with a successor closest to the targets."""
    dist = distances(mdp, targets)
    far = 1 << 30
    pol = [0] * mdp.n
    for s in range(mdp.n):
        chs = mdp.choices[s]
        if chs:
            pol[s] = min(range(len(chs)), key=lambda c: min((dist.get(t, far) for t, p in chs[c][0] if p), default=far))
    return pol


def distances(mdp: MDP, targets: set[int]) -> dict[int, int]:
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


def sccs(mdp: MDP) -> list[list[int]]:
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
