"""The agent's epistemic state: a weight function over worlds with its support kept as a set of its own,
progression after an observed action, and the evaluation of Know, B and E (DESIGN.md 1.2)."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from typing import Union, assert_never, cast

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import HALF, Num, Rational, less, one_of, zero_of
from .evaluate import Env
from .model import Model
from .world import World

Number = Union[Rational, float]


class Belief:
    """Normalised weights over the worlds the agent considers possible.

    ``support`` is decided exactly (a world is in it iff it is reachable with positive exact
    likelihood), independently of the weights, so that a float weight that underflows can never
    change what the agent knows. With ``weights`` None the belief is only its support (the support
    abstraction)."""

    __slots__ = ("support", "weights", "_key", "_order", "_sorted")

    def __init__(self, support: frozenset[World], weights: dict[World, Number] | None):
        self.support = support
        self.weights = weights
        self._key: object = None
        self._order: list[World] | None = None
        self._sorted: list[World] | None = None

    @staticmethod
    def initial(model: Model, exact: bool = True, support_only: bool = False) -> Belief:
        b0 = model.initial_belief()
        support = frozenset(w for w, _ in b0)
        if support_only:
            return Belief(support, None)
        return Belief(support, {w: (p if exact else float(p)) for w, p in b0})

    @staticmethod
    def point(w: World, exact: bool = True, support_only: bool = False) -> Belief:
        if support_only:
            return Belief(frozenset((w,)), None)
        return Belief(frozenset((w,)), {w: one_of(exact)})

    @property
    def exact(self) -> bool:
        if self.weights is None:
            return False
        return all(isinstance(p, Rational) for p in self.weights.values())

    def ordered(self) -> list[World]:
        """The support in the order of the worlds' atoms: the order in which sums are taken, the same
        in every process (float addition depends on the order)."""
        if self._sorted is None:
            self._sorted = sorted(self.support, key=lambda w: w.order)
        return self._sorted

    def worlds(self) -> list[World]:
        """The support in a stable order (most likely first when weights are known)."""
        if self._order is None:
            ws = sorted(self.support, key=lambda w: w.sort_key())
            if self.weights is not None:
                ws.sort(key=lambda w: -self.weights[w])  # type: ignore[index]
            self._order = ws
        return self._order

    def weight(self, w: World) -> Number:
        if self.weights is None:
            raise ModelError(error("E721", "this belief is kept as its support only; it has no weights"))
        return self.weights.get(w, zero_of(self.exact))

    def key(self) -> object:
        """A hashable identity: the support, and the weights when known (floats to 12 digits)."""
        if self._key is None:
            if self.weights is None:
                self._key = self.support
            else:
                self._key = frozenset(
                    (w, p if isinstance(p, Rational) else float(f"{p:.12g}")) for w, p in self.weights.items()
                )
        return self._key

    def progress(self, model: Model, a: C.GroundAction) -> Belief:
        """The belief after the agent did ``a`` and observed its oi class (DESIGN.md 1.2)."""
        new_support: set[World] = set()
        acc: dict[World, Number] = {}
        for s in self.ordered():
            for b, p in model.observed(a, s):
                s2 = model.do(b, s)
                new_support.add(s2)
                if self.weights is not None:
                    ws = self.weights[s]
                    acc[s2] = acc.get(s2, 0) + ws * (p if isinstance(ws, Rational) else float(p))
        if not new_support:
            raise ModelError(
                error(
                    "E720",
                    f"the agent observes {a.pretty()}, which has probability 0 in every world it considers possible",
                    None,
                    notes=(f"it considered possible: {', '.join(str(w) for w in self.worlds()[:6])}",),
                )
            )
        support = frozenset(new_support)
        if self.weights is None:
            return Belief(support, None)
        total = sum(acc[w] for w in sorted(acc, key=lambda w: w.order))
        if total == 0:  # pragma: no cover - only float underflow gets here
            n = len(support)
            return Belief(support, {w: 1.0 / n for w in support})
        return Belief(support, {w: p / total for w, p in acc.items()})

    def rows(self) -> list[tuple[World, Number | None]]:
        return [(w, self.weights[w] if self.weights is not None else None) for w in self.worlds()]

    def __repr__(self) -> str:
        if self.weights is None:
            return "Belief{" + ", ".join(str(w) for w in self.worlds()) + "}"
        return "Belief{" + ", ".join(f"{w}: {C.format_value(p)}" for w, p in self.rows()) + "}"


_BETWEEN = object()  # B(phi) strictly between 0 and 1, when only the support is known


def degree(b: Belief, sat: list[World]) -> object:
    """B(phi) from the possible worlds ``sat`` where phi holds: exactly 1 (0) when it holds in every
    (no) possible world, decided from the support whatever the weights say; else the weights' sum
    (``_BETWEEN`` when only the support is kept)."""
    if len(sat) == len(b.support):
        return 1
    if not sat:
        return 0
    if b.weights is None:
        return _BETWEEN
    total: Number = 0
    for w in sat:
        total += b.weights[w]
    return total


class View:
    """Evaluates program conditions against a belief: Know, B and E, and the objective parts that
    are allowed (rigid ones, or any when the agent is sure of the world)."""

    def __init__(self, model: Model, belief: Belief):
        self.model = model
        self.belief = belief

    def holds(self, e: C.Expr, env: Env) -> bool:
        return bool(self.value(e, env))

    def value(self, e: C.Expr, env: Env) -> object:
        m = self.model
        if not C.is_subjective(e):
            if not C.mentions_fluents(e):
                return m.ev.ev(e, env, m.empty_world)
            if len(self.belief.support) == 1:
                (w,) = self.belief.support
                return m.ev.ev(e, env, w)
            raise ModelError(
                error(
                    "E722",
                    "a condition reads the state directly, but the agent is not sure which world it is in",
                    e.span,
                    hint="wrap it in Know(...)",
                )
            )
        match e:
            case C.Know(f):
                return self.know(f, env)
            case C.Bel(f):
                return self.degree(f, env)
            case C.Expect(t):
                return self.expect(t, env)
            case C.NotF(a):
                return not self.value(a, env)
            case C.AndF(parts):
                return all(self.value(p, env) for p in parts)
            case C.OrF(parts):
                return any(self.value(p, env) for p in parts)
            case C.IffF(a, b):
                return bool(self.value(a, env)) == bool(self.value(b, env))
            case C.Cmp(op, a, b):
                return _compare(op, self.value(a, env), self.value(b, env), e)
            case C.Exists(vs, body):
                return any(self.value(body, env2) for env2 in _assignments(vs, env))
            case C.Arith(op, a, b):
                x, y = cast(C.Value, self._num(a, env)), cast(C.Value, self._num(b, env))
                return m.ev.ev(C.Arith(op, C.Const(x), C.Const(y)), env, m.empty_world)
            case C.Negate(a):
                return -self._num(a, env)  # type: ignore[operator]
            case C.Builtin() | C.DefCall() | C.IfTerm():
                raise ModelError(
                    error(
                        "E723",
                        "B(...) and E(...) cannot stand inside a definition call or conditional term here",
                        e.span,
                    )
                )
            case C.Const() | C.Var() | C.ActionTerm() | C.FluentValue() | C.Atom() | C.Mapped():  # pragma: no cover
                # subjective only through an argument, which the checker does not allow
                raise AssertionError(f"cannot evaluate {e!r} against a belief")
        assert_never(e)

    def _num(self, e: C.Expr, env: Env) -> object:
        v = self.value(e, env)
        if v is _BETWEEN:
            raise ModelError(
                error("E724", "this condition needs the degree of belief, but only the support is known", e.span)
            )
        return v

    def know(self, f: C.Expr, env: Env) -> bool:
        ev = self.model.ev
        return all(ev.holds(f, env, w) for w in self.belief.support)

    def degree(self, f: C.Expr, env: Env) -> object:
        """B(f). It is exactly 1 (or 0) when f holds in every (no) possible world, decided from the
        support whatever the weights say; otherwise the weights' sum."""
        ev = self.model.ev
        b = self.belief
        return degree(b, [w for w in b.ordered() if ev.holds(f, env, w)])

    def expect(self, t: C.Expr, env: Env) -> object:
        b = self.belief
        if b.weights is None:
            raise ModelError(error("E724", "E(...) needs the weights of the belief", t.span))
        total: Number = 0
        for w in b.ordered():
            v = self.model.ev.ev(t, env, w)
            if isinstance(v, bool) or not isinstance(v, (int, Rational, float)):
                raise ModelError(error("E725", f"E(...) needs a number, got {C.format_value(v)}", t.span))
            total += b.weights[w] * (v if isinstance(b.weights[w], Rational) else float(v))
        return total


def _assignments(vs: tuple[C.VarInfo, ...], env: Env) -> Iterable[Env]:
    doms = []
    for v in vs:
        if v.sort is None or not v.sort.finite:
            raise ModelError(error("E717", f"cannot try every value of {v.name}", v.span))
        doms.append(v.sort.values)
    for combo in itertools.product(*doms):
        e = dict(env)
        e.update(zip(vs, combo))
        yield e


def _compare(op: str, x: object, y: object, e: C.Expr) -> bool:
    if x is _BETWEEN or y is _BETWEEN:
        other = y if x is _BETWEEN else x
        if isinstance(other, bool) or other not in (0, 1):
            raise ModelError(
                error("E724", "this condition needs the degree of belief, but only the support is known", e.span)
            )
        # Against 0 or 1, any degree strictly between them compares alike: take 1/2.
        half = HALF
        x, y = (half if x is _BETWEEN else x), (half if y is _BETWEEN else y)
    if isinstance(x, float) or isinstance(y, float):
        # A degree of belief or an expected value in floating point that is within rounding of the
        # number it is compared with counts as equal to it, as it would in exact arithmetic:
        # 0.35 / 0.5 is 0.69999999999999996 in floats, and B(phi) >= 0.7 must still hold.
        if abs(float(x) - float(y)) <= TIE * max(1.0, abs(float(x)), abs(float(y))):  # type: ignore[arg-type]
            if x != y:
                _TIES[0] += 1  # decided by this rule, not by the numbers: see ties()
            return op in ("=", "<=", ">=")
    if op == "=":
        return x == y
    if op == "!=":
        return x != y
    # a float degree against a rational constant: exactly, whatever the rational arithmetic
    a, b = cast(Num, x), cast(Num, y)
    if op == "<":
        return less(a, b)
    if op == "<=":
        return not less(b, a)
    if op == ">":
        return less(b, a)
    return not less(a, b)


TIE = 1e-9

# How many float comparisons the TIE rule decided (the numbers differed, by less than TIE): a count
# over the whole process, read as a difference around a piece of work (``ties()`` before and after)
# by the engines that must not call a result exact or proved when rounding decided it (DESIGN.md 2).
_TIES = [0]


def ties() -> int:
    """The float comparisons decided by the TIE rule so far in this process."""
    return _TIES[0]
