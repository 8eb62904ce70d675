"""The order in which exploration expands states, and when it may stop before the chain is closed.

Breadth-first (the default) expands every reachable state, level by level, until none is left or a
bound is hit. Best-first expands the most probable state first (the probability with which runs
arrive there through what is already expanded) and stops as soon as the probability of reaching
the states not yet expanded is proven to be below ``epsilon``: the way to analyse programs whose
beliefs never repeat (the chain is infinite), giving each value as an interval of that width.

A policy only orders and stops; what a stop means for the numbers is the analysis' business (the
states left over become the chain's unexplored frontier)."""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Callable
from typing import Protocol

# what the stopping check computes: an upper bound on the probability of reaching the given states
UnexploredCheck = Callable[[set[int]], float]


class Frontier(Protocol):
    def add(self, s: int) -> None:
        """A newly found state, to be expanded."""

    def flow(self, s: int, t: int, p: float) -> None:
        """Expanding ``s`` sent runs to ``t`` with probability ``p`` (of going from ``s`` to ``t``)."""

    def pop(self) -> int | None:
        """The next state to expand, or None when every found state is expanded."""

    def pending(self) -> list[int]:
        """The states found but not expanded."""

    def stop(self, expanded: int, check: UnexploredCheck) -> str | None:
        """Why exploration stops now (a bound to name in the result), or None to go on."""

    @property
    def unexplored(self) -> float:
        """What is known of the probability of the unexpanded states (for progress displays)."""


class BreadthFirst:
    """Every state, in the order found; with ``epsilon``, stop once the probability of reaching the
    states not yet expanded is proven below it (checked each time the states expanded have grown by
    half, as ``BestFirst`` does). A chain that closes is explored and numbered as without it: this is
    the order ``export`` writes in, ε-bounded for chains that never close."""

    def __init__(self, epsilon: float | None = None) -> None:
        if epsilon is not None and not epsilon > 0:
            raise ValueError("epsilon must be positive")
        self._queue: deque[int] = deque()
        self.epsilon = epsilon
        self._next_check = 64
        self.proven: float | None = None

    def add(self, s: int) -> None:
        self._queue.append(s)

    def flow(self, s: int, t: int, p: float) -> None:
        return None

    def pop(self) -> int | None:
        return self._queue.popleft() if self._queue else None

    def pending(self) -> list[int]:
        return list(self._queue)

    def stop(self, expanded: int, check: UnexploredCheck) -> str | None:
        if self.epsilon is None or not self._queue or expanded < self._next_check:
            return None
        bound = check(set(self._queue))
        self.proven = bound
        if bound < self.epsilon:
            return f"--epsilon {self.epsilon:g}"
        self._next_check = expanded + expanded // 2 + 8
        return None

    @property
    def unexplored(self) -> float:
        return self.proven if self.proven is not None else float("nan")


class BestFirst:
    """The most probable state first; stop once the unexplored probability is proven below ``epsilon``.

    The probability of a state is the mass that reached it while it waited: each expansion passes its
    mass on along its outcomes. That sum is a lower bound of the probability of reaching the waiting
    states (mass that comes back to an expanded state is not passed on again), so it only tells when
    a proof is worth trying; the proof is ``check``, the probability of reaching them in the explored
    chain (over every strategy of the agent), tried again only after the chain has grown by half."""

    def __init__(self, epsilon: float, start_mass: float = 1.0):
        if not epsilon > 0:
            raise ValueError("epsilon must be positive")
        self.epsilon = epsilon
        self._mass: dict[int, float] = {}
        self._heap: list[tuple[float, int, int]] = []
        self._count = itertools.count()
        self._waiting: set[int] = set()
        self._lower = 0.0
        self._next_check = 1
        self.proven: float | None = None  # the last upper bound proven

    def add(self, s: int) -> None:
        self._waiting.add(s)
        self._mass.setdefault(s, 0.0)
        heapq.heappush(self._heap, (-self._mass[s], next(self._count), s))

    def seed(self, s: int, mass: float) -> None:
        """Runs start in ``s`` with probability ``mass`` (the initial world's weight)."""
        self.flow(-1, s, mass)

    def flow(self, s: int, t: int, p: float) -> None:
        if t not in self._waiting:
            return
        m = (self._mass.get(s, 1.0) if s >= 0 else 1.0) * p
        if m <= 0.0:
            return
        self._mass[t] += m
        self._lower += m
        heapq.heappush(self._heap, (-self._mass[t], next(self._count), t))

    def pop(self) -> int | None:
        while self._heap:
            neg, _, s = heapq.heappop(self._heap)
            if s in self._waiting and -neg == self._mass[s]:
                self._waiting.discard(s)
                self._lower = max(0.0, self._lower - self._mass[s])
                return s
        return None

    def pending(self) -> list[int]:
        return sorted(self._waiting)

    def stop(self, expanded: int, check: UnexploredCheck) -> str | None:
        if not self._waiting:
            return None  # nothing left: the chain is closed
        if self._lower >= self.epsilon or expanded < self._next_check:
            return None
        bound = check(set(self._waiting))
        self.proven = bound
        if bound < self.epsilon:
            return f"--epsilon {self.epsilon:g}"
        self._next_check = expanded + expanded // 2 + 8
        return None

    @property
    def unexplored(self) -> float:
        return self.proven if self.proven is not None and self.proven > self._lower else self._lower
