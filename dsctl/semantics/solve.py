"""Solving equations for variables inside arithmetic: the reference evaluator extended so that an
equation such as ``x - z = 1`` or ``abs(x - z) = 1`` yields its values of z instead of z being
tried over its whole sort. Every value found is checked by evaluating the equation, so the
solutions are exactly the reference's.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

from .. import core as C
from ..numbers import Rational
from .evaluate import Env, Evaluator, _admits, _eq
from .world import World


class SolvingEvaluator(Evaluator):
    """The reference evaluator that also solves an equation for a variable inside arithmetic:
    ``x - z = 1`` gives z, ``abs(x - z) = 1`` gives both values of z. Every value found is checked
    by evaluating the equation, so the solutions are exactly the reference's."""

    def _solve_eq(self, a: C.Expr, b: C.Expr, unbound: list[C.VarInfo], env: Env, w: World) -> Iterator[None] | None:
        got = super()._solve_eq(a, b, unbound, env, w)
        if got is not None:
            return got
        ub = set(unbound)
        for x, y in ((a, b), (b, a)):
            if not (C.free_vars(y) & ub) and _invertible(x, ub):
                return self._inverted(x, self.ev(y, env, w), a, b, env, w)
        return None

    def _inverted(self, x: C.Expr, val: C.Value, a: C.Expr, b: C.Expr, env: Env, w: World) -> Iterator[None]:
        found: list[tuple[C.VarInfo, C.Value]] = []
        _invert(self, x, val, env, w, found)
        tried: list[C.Value] = []
        for v, value in found:
            if any(_eq(value, t) for t in tried) or not _admits(v, value):
                continue
            tried.append(value)
            env[v] = value
            try:
                if _eq(self.ev(a, env, w), self.ev(b, env, w)):
                    yield
            finally:
                env.pop(v, None)

    def _generative(self, f: C.Expr, ub: set[C.VarInfo], env: Env) -> bool:
        if isinstance(f, C.Cmp) and f.op == "=":
            for x, y in ((f.left, f.right), (f.right, f.left)):
                if not (C.free_vars(y) & ub) and _invertible(x, ub):
                    return True
        return super()._generative(f, ub, env)


def _invertible(x: C.Expr, ub: set[C.VarInfo]) -> bool:
    """Whether ``x`` is a variable of ``ub`` under +, -, unary minus and abs, with every other
    operand free of ``ub``."""
    match x:
        case C.Var(v):
            return v in ub
        case C.Arith(op, p, q) if op in ("+", "-"):
            pu, qu = bool(C.free_vars(p) & ub), bool(C.free_vars(q) & ub)
            return (pu != qu) and _invertible(p if pu else q, ub)
        case C.Negate(p):
            return _invertible(p, ub)
        case C.Builtin("abs", (p,)):
            return _invertible(p, ub)
    return False


def _num(v: C.Value) -> bool:
    return isinstance(v, (int, Rational)) and not isinstance(v, bool)


def _invert(ev: Evaluator, x: C.Expr, val: C.Value, env: Env, w: World, out: list[tuple[C.VarInfo, C.Value]]) -> None:
    if isinstance(x, C.Var):
        out.append((x.var, val))
        return
    if not _num(val):
        return
    n = cast(int | Rational, val)
    ub = {v for v in C.free_vars(x) if v not in env}
    match x:
        case C.Arith(op, p, q):
            if C.free_vars(p) & ub:
                other = ev.ev(q, env, w)
                if _num(other):
                    _invert(ev, p, n - other if op == "+" else n + other, env, w, out)  # type: ignore[operator]
            else:
                other = ev.ev(p, env, w)
                if _num(other):
                    _invert(ev, q, n - other if op == "+" else other - n, env, w, out)  # type: ignore[operator]
        case C.Negate(p):
            _invert(ev, p, -n, env, w, out)
        case C.Builtin("abs", (p,)):
            if n >= 0:
                _invert(ev, p, n, env, w, out)
                if n:
                    _invert(ev, p, -n, env, w, out)


__all__ = ["SolvingEvaluator"]
