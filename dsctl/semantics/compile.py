"""Program conditions decided from tables instead of by interpreting them again for every belief.

A condition of a program reads the belief only through objective formulas inside Know, B and E
(and objective parts the agent is sure of). Their truth values and term values depend on the world
and the values of the program's variables only, so ``Tables`` computes each one once per world
with the reference evaluator and keeps it: deciding Know(phi) for a new belief is then a lookup per
world of its support, B(phi) a sum of the weights where phi holds. ``CompiledView`` is the
reference ``View`` with these lookups; everything else (the connectives, comparisons, errors) is
the reference's, so both decide every condition alike.
"""

from __future__ import annotations

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational
from .belief import Belief, Number, View, degree
from .evaluate import Env
from .model import Model, World


class Tables:
    """Truth values (and term values) of objective formulas, per formula, variable values and world."""

    def __init__(self, model: Model):
        self.model = model
        self._rows: dict[tuple[object, tuple[object, ...]], dict[World, C.Value]] = {}
        self.evaluations = 0  # work done, for tests

    def row(self, e: C.Expr, env: Env) -> dict[World, C.Value]:
        fv = C.free_vars(e)
        key = (e, tuple((v, env[v]) for v in env if v in fv))
        got = self._rows.get(key)
        if got is None:
            got = self._rows[key] = {}
        return got

    def value(self, e: C.Expr, env: Env, w: World, row: dict[World, C.Value] | None = None) -> C.Value:
        r = self.row(e, env) if row is None else row
        got = r.get(w, _MISSING)
        if got is _MISSING:
            self.evaluations += 1
            got = r[w] = self.model.ev.ev(e, env, w)
        return got  # type: ignore[return-value]


_MISSING = object()


class CompiledView(View):
    """``View`` deciding Know, B and E from ``Tables``."""

    def __init__(self, model: Model, belief: Belief, tables: Tables):
        super().__init__(model, belief)
        self.tables = tables

    def value(self, e: C.Expr, env: Env) -> object:
        if not C.is_subjective(e) and C.mentions_fluents(e) and len(self.belief.support) == 1:
            (w,) = self.belief.support
            return self.tables.value(e, env, w)
        return super().value(e, env)

    def know(self, f: C.Expr, env: Env) -> bool:
        t = self.tables
        row = t.row(f, env)
        return all(t.value(f, env, w, row) for w in self.belief.support)

    def degree(self, f: C.Expr, env: Env) -> object:
        t = self.tables
        row = t.row(f, env)
        b = self.belief
        return degree(b, [w for w in b.ordered() if t.value(f, env, w, row)])

    def expect(self, t: C.Expr, env: Env) -> object:
        b = self.belief
        if b.weights is None:
            raise ModelError(error("E724", "E(...) needs the weights of the belief", t.span))
        tables = self.tables
        row = tables.row(t, env)
        total: Number = 0
        for w in b.ordered():
            v = tables.value(t, env, w, row)
            if isinstance(v, bool) or not isinstance(v, (int, Rational, float)):
                raise ModelError(error("E725", f"E(...) needs a number, got {C.format_value(v)}", t.span))
            total += b.weights[w] * (v if isinstance(b.weights[w], Rational) else float(v))
        return total


__all__ = ["CompiledView", "Tables"]
