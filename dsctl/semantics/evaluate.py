"""Evaluating resolved formulas and terms in a world, and finding the values that make a formula true.

``Evaluator.solve`` enumerates the assignments of some variables that satisfy a formula. It finds
values the way a person reads an axiom: from the true atoms of the world (``Loc(l)`` gives l), from
equations (``x = l + z`` gives x), and by matching an action term against a ground action
(``a = move(y, z)`` gives y and z); only a variable that nothing determines is tried over its sort.
That keeps successor state, precondition and likelihood axioms cheap to evaluate.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Generator, Iterator
from typing import assert_never

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational, rational, whole
from .world import World

Env = dict[C.VarInfo, C.Value]
GroundFn = Callable[[C.ActionSig, tuple[C.Value, ...]], C.GroundAction]


class EvaluationError(ModelError):
    """A formula that cannot be evaluated (a division by zero, a functional fluent without a value, ...)."""


def _fail(msg: str, span: object = None, hint: str | None = None) -> EvaluationError:
    return EvaluationError(error("E700", msg, span, hint=hint))  # type: ignore[arg-type]


def _num(v: C.Value, what: str, span: object) -> int | Rational | float:
    if isinstance(v, bool) or not isinstance(v, (int, Rational, float)):
        raise _fail(f"{what} needs a number, got {C.format_value(v)}", span)
    return v


class Evaluator:
    """Evaluates core expressions of one theory; ``ground`` builds ground actions."""

    def __init__(self, ground: GroundFn):
        self.ground = ground

    # ------------------------------------------------------------ values

    def ev(self, e: C.Expr, env: Env, w: World) -> C.Value:
        """The value of a term, or the truth value of a formula, in world ``w``."""
        match e:
            case C.Const(v):
                return v
            case C.Var(v):
                try:
                    return env[v]
                except KeyError:
                    raise _fail(f"the variable {v.name} has no value here", e.span) from None
            case C.Cmp(op, a, b):
                x, y = self.ev(a, env, w), self.ev(b, env, w)
                if op == "=":
                    return _eq(x, y)
                if op == "!=":
                    return not _eq(x, y)
                xn, yn = _num(x, f"'{op}'", e.span), _num(y, f"'{op}'", e.span)
                if op == "<":
                    return xn < yn
                if op == "<=":
                    return xn <= yn
                if op == ">":
                    return xn > yn
                return xn >= yn
            case C.Atom(f, args):
                return tuple(self.ev(a, env, w) for a in args) in w.ext(f.name)
            case C.AndF(parts):
                return all(self.ev(p, env, w) for p in parts)
            case C.OrF(parts):
                return any(self.ev(p, env, w) for p in parts)
            case C.NotF(a):
                return not self.ev(a, env, w)
            case C.IffF(a, b):
                return bool(self.ev(a, env, w)) == bool(self.ev(b, env, w))
            case C.Exists(vs, body):
                return self.exists(vs, body, env, w)
            case C.Arith(op, a, b):
                x = _num(self.ev(a, env, w), f"'{op}'", e.span)
                y = _num(self.ev(b, env, w), f"'{op}'", e.span)
                if isinstance(x, float) != isinstance(y, float):
                    x, y = float(x), float(y)  # a float belief with a number: in floats, as Python mixes them
                if op == "+":
                    return x + y
                if op == "-":
                    return x - y
                if op == "*":
                    return x * y
                if y == 0:
                    raise _fail("division by zero", e.span)
                if isinstance(x, int) and isinstance(y, int):
                    q = rational(x, y)
                    return whole(q)
                return x / y
            case C.Negate(a):
                return -_num(self.ev(a, env, w), "'-'", e.span)
            case C.Builtin(name, args):
                vals = [_num(self.ev(a, env, w), name, e.span) for a in args]
                if name == "abs":
                    return abs(vals[0])  # type: ignore[return-value]
                best: int | Rational | float = vals[0]
                for x in vals[1:]:
                    if (x < best) if name == "min" else (x > best):
                        best = x
                return best
            case C.DefCall(defn, args):
                assert defn.body is not None
                inner: Env = {p: self.ev(a, env, w) for p, a in zip(defn.params, args)}
                return self.ev(defn.body, inner, w)
            case C.IfTerm(branches, otherwise):
                for c, t in branches:
                    if self.ev(c, env, w):
                        return self.ev(t, env, w)
                return self.ev(otherwise, env, w)
            case C.ActionTerm(act, args):
                return self.ground(act, tuple(self.ev(a, env, w) for a in args))
            case C.FluentValue(f, args):
                key = tuple(self.ev(a, env, w) for a in args)
                return w.value_of(f, key, e.span)
            case C.Mapped(entry, args):
                inner = {p: self.ev(a, env, w) for p, a in zip(entry.params, args)}
                return self.ev(entry.formula, inner, w)
            case C.Know() | C.Bel() | C.Expect():
                raise _fail("Know, B and E need the agent's belief, not a single world", e.span)
        assert_never(e)

    def holds(self, f: C.Expr, env: Env, w: World) -> bool:
        return bool(self.ev(f, env, w))

    def exists(self, vs: tuple[C.VarInfo, ...], body: C.Expr, env: Env, w: World) -> bool:
        g = self.solve(body, vs, env, w)
        try:
            for _ in g:
                return True
            return False
        finally:
            g.close()

    # ------------------------------------------------------------ solving

    def solutions(self, f: C.Expr, targets: tuple[C.VarInfo, ...], env: Env, w: World) -> set[tuple[C.Value, ...]]:
        """All assignments of ``targets`` (as tuples, in order) that make ``f`` true in ``w``."""
        out: set[tuple[C.Value, ...]] = set()
        for _ in self.solve(f, targets, env, w):
            out.add(tuple(env[v] for v in targets))
        return out

    def solve(
        self, f: C.Expr, targets: tuple[C.VarInfo, ...] | list[C.VarInfo], env: Env, w: World
    ) -> Generator[None, None, None]:
        """Yield once per satisfying assignment of ``targets``, with ``env`` extended by it (in place;
        the bindings are removed again when the generator moves on or is closed)."""
        todo = [v for v in targets if v not in env]
        fv = C.free_vars(f)
        inside = [v for v in todo if v in fv]
        outside = [v for v in todo if v not in fv]
        if outside:
            for _ in self._solve_in(f, inside, env, w):
                yield from self._enumerate(outside, env)
            return
        yield from self._solve_in(f, inside, env, w)

    def _enumerate(self, vs: list[C.VarInfo], env: Env) -> Iterator[None]:
        doms = [_domain(v) for v in vs]
        for combo in itertools.product(*doms):
            for v, val in zip(vs, combo):
                env[v] = val
            try:
                yield
            finally:
                for v in vs:
                    env.pop(v, None)

    def _bind(self, v: C.VarInfo, val: C.Value, env: Env) -> Iterator[None]:
        if not _admits(v, val):
            return
        env[v] = val
        try:
            yield
        finally:
            env.pop(v, None)

    def _solve_in(self, f: C.Expr, targets: list[C.VarInfo], env: Env, w: World) -> Iterator[None]:
        unbound = [v for v in targets if v not in env]
        if not unbound:
            if self.ev(f, env, w):
                yield
            return
        match f:
            case C.Atom(fl, args):
                yield from self._solve_atom(fl, args, f, unbound, env, w)
                return
            case C.Cmp("=", a, b):
                got = self._solve_eq(a, b, unbound, env, w)
                if got is not None:
                    yield from got
                    return
            case C.AndF(parts):
                yield from self._solve_and(list(parts), unbound, env, w)
                return
            case C.OrF(parts):
                for p in parts:
                    yield from self.solve(p, unbound, env, w)
                return
            case C.Exists(vs, body):
                for _ in self.solve(body, list(unbound) + list(vs), env, w):
                    yield
                return
        yield from self._fallback(f, unbound, env, w)

    def _fallback(self, f: C.Expr, unbound: list[C.VarInfo], env: Env, w: World) -> Iterator[None]:
        for _ in self._enumerate(unbound, env):
            if self.ev(f, env, w):
                yield

    def _solve_atom(
        self, fl: C.FluentSig, args: tuple[C.Expr, ...], f: C.Expr, unbound: list[C.VarInfo], env: Env, w: World
    ) -> Iterator[None]:
        ub = set(unbound)
        plan: list[tuple[int, C.VarInfo | None, C.Expr]] = []
        complex_unbound = False
        for i, a in enumerate(args):
            if isinstance(a, C.Var) and a.var in ub:
                plan.append((i, a.var, a))
            else:
                if C.free_vars(a) & ub:
                    complex_unbound = True
                plan.append((i, None, a))
        if complex_unbound and not any(v is not None for _, v, _ in plan):
            yield from self._fallback(f, unbound, env, w)
            return
        for tup in w.ext(fl.name):
            bound: list[C.VarInfo] = []
            ok = True
            for i, v, _a in plan:
                val = tup[i]
                if v is not None:
                    if v in env:
                        if not _eq(env[v], val):
                            ok = False
                            break
                    elif _admits(v, val):
                        env[v] = val
                        bound.append(v)
                    else:
                        ok = False
                        break
            if ok:
                try:
                    rest = [v for v in unbound if v not in env]
                    if rest:
                        for _ in self._fallback(f, rest, env, w):
                            yield
                    elif all(_eq(self.ev(a, env, w), tup[i]) for i, v, a in plan if v is None):
                        yield
                finally:
                    for v in bound:
                        env.pop(v, None)
            else:
                for v in bound:
                    env.pop(v, None)

    def _solve_eq(self, a: C.Expr, b: C.Expr, unbound: list[C.VarInfo], env: Env, w: World) -> Iterator[None] | None:
        ub = set(unbound)
        for x, y in ((a, b), (b, a)):
            if isinstance(x, C.Var) and x.var in ub and not (C.free_vars(y) & ub):
                return self._bind(x.var, self.ev(y, env, w), env)
        for x, y in ((a, b), (b, a)):
            if isinstance(x, C.ActionTerm) and not (C.free_vars(y) & ub):
                return self._unify_action(x, self.ev(y, env, w), unbound, env, w)
        return None

    def _unify_action(
        self, term: C.ActionTerm, val: C.Value, unbound: list[C.VarInfo], env: Env, w: World
    ) -> Iterator[None]:
        if not isinstance(val, C.GroundAction) or val.name != term.action.name or len(val.args) != len(term.args):
            return
        bound: list[C.VarInfo] = []
        try:
            for arg, x in zip(term.args, val.args):
                if isinstance(arg, C.Var) and arg.var not in env:
                    if not _admits(arg.var, x):
                        return
                    env[arg.var] = x
                    bound.append(arg.var)
                elif C.free_vars(arg) - set(env):
                    continue  # checked below, once the simple arguments are bound
                elif not _eq(self.ev(arg, env, w), x):
                    return
            rest = [v for v in unbound if v not in env]
            if rest:
                for _ in self._fallback(C.Cmp("=", term, C.Const(val)), rest, env, w):
                    yield
            elif _eq(self.ev(term, env, w), val):
                yield
        finally:
            for v in bound:
                env.pop(v, None)

    def _solve_and(self, parts: list[C.Expr], targets: list[C.VarInfo], env: Env, w: World) -> Iterator[None]:
        unbound = [v for v in targets if v not in env]
        if not unbound:
            if all(self.ev(p, env, w) for p in parts):
                yield
            return
        ub = set(unbound)
        open_parts = []
        for p in parts:
            if C.free_vars(p) & ub:
                open_parts.append(p)
            elif not self.ev(p, env, w):
                return
        pick = None
        for p in open_parts:
            if self._generative(p, ub, env):
                pick = p
                break
        if pick is None:
            # Nothing determines a value: try the variable with the smallest sort.
            v = min(unbound, key=lambda u: len(_domain(u)))
            for _ in self._enumerate([v], env):
                yield from self._solve_and(open_parts, unbound, env, w)
            return
        rest = [p for p in open_parts if p is not pick]
        mine = [v for v in unbound if v in C.free_vars(pick)]
        for _ in self.solve(pick, mine, env, w):
            yield from self._solve_and(rest, unbound, env, w)

    def _generative(self, f: C.Expr, ub: set[C.VarInfo], env: Env) -> bool:
        """Whether solving ``f`` binds some variable of ``ub`` without trying every value."""
        match f:
            case C.Atom(_, args):
                return any(isinstance(a, C.Var) and a.var in ub for a in args)
            case C.Cmp("=", a, b):
                for x, y in ((a, b), (b, a)):
                    if isinstance(x, C.Var) and x.var in ub and not (C.free_vars(y) & ub):
                        return True
                    if isinstance(x, C.ActionTerm) and not (C.free_vars(y) & ub):
                        return True
                return False
            case C.AndF(parts):
                return any(self._generative(p, ub, env) for p in parts)
            case C.OrF(parts):
                return all(self._generative(p, ub, env) or not (C.free_vars(p) & ub) for p in parts)
            case C.Exists(vs, body):
                return self._generative(body, ub | set(vs), env)
        return False


def _eq(x: C.Value, y: C.Value) -> bool:
    if isinstance(x, bool) or isinstance(y, bool):
        return x is y or (isinstance(x, bool) and isinstance(y, bool) and x == y)
    return bool(x == y)


def _admits(v: C.VarInfo, val: C.Value) -> bool:
    if not v.in_sort_only or v.sort is None:
        return True
    return val in v.sort


def _domain(v: C.VarInfo) -> tuple[C.Value, ...]:
    if v.sort is None or not v.sort.finite:
        what = v.sort.name if v.sort is not None else "unknown"
        raise _fail(
            f"cannot try every value of {v.name}: its sort ({what}) is not finite",
            v.span,
            hint=f"give {v.name} a finite sort, or bind it by an equation  {v.name} = ...",
        )
    return v.sort.values
