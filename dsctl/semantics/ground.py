"""The grounding stage: nature's choices and oi classes found by solving the axioms, not by trying
every instance.

``GroundModel`` is a ``Model`` (the reference, which stays for ``check``, explanations and tests)
whose ``nature`` and ``oi_class`` are computed differently, with identical results:

- nature's choice of an agent action in a world: the likelihood axiom is specialised once per
  action (the action variable replaced by the action's term over fresh parameter variables, action
  equalities decided, conditional terms and definitions unfolded into cases, cases of likelihood 0
  dropped) and *solved* for nature's parameters. That yields the candidate instances, a superset of
  those with positive likelihood (a handful where the sort has dozens of values); each candidate's
  precondition and likelihood are then evaluated by the reference. If the possible candidates'
  likelihoods sum to 1, the instances not found have likelihood 0 (likelihoods are never negative),
  so the choice is the reference's; otherwise the reference computes it (and reports the error).
- oi classes: the oi axiom solved for the action variable, instead of evaluated for every ground
  action.

Every result is cached per world (worlds are numbered as they are reached), so each agent action
is grounded once per world.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

from .. import core as C
from ..diagnostics import ModelError
from ..numbers import ZERO, Rational
from .axioms import finite
from .evaluate import Env, Evaluator, _admits, _eq
from .model import Model, World

_TRUE = C.Const(True)
_FALSE = C.Const(False)
_MAX_CASES = 256


# ---------------------------------------------------------------- rewriting


def substitute(e: C.Expr, sub: dict[C.VarInfo, C.Expr]) -> C.Expr:
    """``e`` with the variables of ``sub`` replaced (variables are distinct objects: no capture)."""
    if isinstance(e, C.Var):
        return sub.get(e.var, e)
    if not sub or not (C.free_vars(e) & sub.keys()):
        return e
    return C.map_children(e, lambda c: substitute(c, sub))


def rigid(e: C.Expr, seen: set[int] | None = None) -> bool:
    """Whether ``e`` reads no fluent and no belief, in itself or in a definition it calls: its value
    is the same in every world."""
    if isinstance(e, (C.Atom, C.FluentValue, C.Mapped, C.Know, C.Bel, C.Expect)):
        return False
    if isinstance(e, C.DefCall):
        seen = set() if seen is None else seen
        if id(e.defn) not in seen:
            seen.add(id(e.defn))
            if e.defn.body is None or not rigid(e.defn.body, seen):
                return False
    return all(rigid(c, seen) for c in C.children(e))


def _is(e: C.Expr, v: bool) -> bool:
    return isinstance(e, C.Const) and e.value is v


def simplify(e: C.Expr) -> C.Expr:
    """Decide equalities between action terms, and fold true/false through the connectives."""
    match e:
        case C.Cmp(op, C.ActionTerm(a1, xs), C.ActionTerm(a2, ys)) if op in ("=", "!="):
            if a1 is not a2 or len(xs) != len(ys):
                same: C.Expr = _FALSE
            else:
                same = simplify(C.AndF(tuple(C.Cmp("=", x, y, e.span) for x, y in zip(xs, ys)), e.span))
            return same if op == "=" else simplify(C.NotF(same, e.span))
        case C.AndF(parts):
            out: list[C.Expr] = []
            for p in parts:
                q = simplify(p)
                if _is(q, False):
                    return _FALSE
                if _is(q, True):
                    continue
                out.extend(q.parts if isinstance(q, C.AndF) else (q,))
            if not out:
                return _TRUE
            return out[0] if len(out) == 1 else C.AndF(tuple(out), e.span)
        case C.OrF(parts):
            out = []
            for p in parts:
                q = simplify(p)
                if _is(q, True):
                    return _TRUE
                if _is(q, False):
                    continue
                out.extend(q.parts if isinstance(q, C.OrF) else (q,))
            if not out:
                return _FALSE
            return out[0] if len(out) == 1 else C.OrF(tuple(out), e.span)
        case C.NotF(a):
            q = simplify(a)
            if isinstance(q, C.Const) and isinstance(q.value, bool):
                return C.Const(not q.value)
            return C.NotF(q, e.span)
        case C.Exists(vs, body):
            q = simplify(body)
            if isinstance(q, C.Const) and isinstance(q.value, bool):
                return q  # (sorts are never empty)
            return _one_point(vs, q, e.span)
        case C.IffF(a, b):
            return C.IffF(simplify(a), simplify(b), e.span)
    return e


def _one_point(vs: tuple[C.VarInfo, ...], body: C.Expr, span: object) -> C.Expr:
    """``exists z (z = t & phi)`` is ``phi[z := t]`` when t is a variable: the solver then binds the
    outer variable directly. (Dropping z's sort can only admit more solutions: candidates, checked.)"""
    parts = body.parts if isinstance(body, C.AndF) else (body,)
    for i, p in enumerate(parts):
        if isinstance(p, C.Cmp) and p.op == "=":
            for x, y in ((p.left, p.right), (p.right, p.left)):
                if isinstance(x, C.Var) and x.var in vs and isinstance(y, C.Var) and y.var not in vs:
                    rest = parts[:i] + parts[i + 1 :]
                    inner = simplify(substitute(C.AndF(rest, body.span) if rest else _TRUE, {x.var: y}))
                    left = tuple(v for v in vs if v is not x.var)
                    return simplify(C.Exists(left, inner, span)) if left else inner  # type: ignore[arg-type]
    return C.Exists(vs, body, span)  # type: ignore[arg-type]


def cases(t: C.Expr) -> list[tuple[tuple[C.Expr, ...], C.Expr]] | None:
    """A term as its cases: (conditions, term without conditional terms or definitions). None when
    there would be too many."""
    match t:
        case C.IfTerm(branches, otherwise):
            out: list[tuple[tuple[C.Expr, ...], C.Expr]] = []
            before: tuple[C.Expr, ...] = ()
            for c, v in (*branches, (None, otherwise)):
                sub = cases(v)
                if sub is None:
                    return None
                here = before + ((c,) if c is not None else ())
                out.extend((here + cs, x) for cs, x in sub)
                if c is not None:
                    before = before + (C.NotF(c, c.span),)
            return out if len(out) <= _MAX_CASES else None
        case C.DefCall(defn, args) if defn.body is not None and not C.mentions_fluents(defn.body):
            return cases(substitute(defn.body, dict(zip(defn.params, args))))
        case C.Arith(op, a, b):
            ca, cb = cases(a), cases(b)
            if ca is None or cb is None or len(ca) * len(cb) > _MAX_CASES:
                return None
            return [(c1 + c2, _arith(op, x, y, t.span)) for c1, x in ca for c2, y in cb]
        case C.Negate(a):
            ca = cases(a)
            return None if ca is None else [(c, C.Negate(x, t.span)) for c, x in ca]
    return [((), t)]


def _arith(op: str, x: C.Expr, y: C.Expr, span: object) -> C.Expr:
    if op == "*" and (_zero(x) or _zero(y)):
        return C.Const(0)
    return C.Arith(op, x, y, span)  # type: ignore[arg-type]


def _zero(e: C.Expr) -> bool:
    return isinstance(e, C.Const) and not isinstance(e.value, bool) and e.value == 0


def positive_cases(f: C.Expr, u: C.VarInfo) -> C.Expr:
    """``f`` with every ``u = term`` unfolded into its cases, the cases that make u 0 dropped: true
    for at least every solution with u > 0."""
    match f:
        case C.Cmp("=", a, b):
            for x, y in ((a, b), (b, a)):
                if isinstance(x, C.Var) and x.var is u and u not in C.free_vars(y):
                    cs = cases(y)
                    if cs is None:
                        return f
                    alts = [
                        C.AndF((*conds, C.Cmp("=", x, term, f.span)), f.span) for conds, term in cs if not _zero(term)
                    ]
                    return simplify(C.OrF(tuple(alts), f.span))
            return f
        case C.AndF(parts):
            return C.AndF(tuple(positive_cases(p, u) for p in parts), f.span)
        case C.OrF(parts):
            return C.OrF(tuple(positive_cases(p, u) for p in parts), f.span)
        case C.Exists(vs, body):
            return C.Exists(vs, positive_cases(body, u), f.span)
    return f


# ---------------------------------------------------------------- solving equations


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


# ---------------------------------------------------------------- the grounded model


class _Pattern:
    """The likelihood axiom specialised to one action: a formula over the action's parameters (and
    u) whose solutions include every instance of positive likelihood."""

    __slots__ = ("params", "nature", "formula", "targets")

    def __init__(self, params: tuple[C.VarInfo, ...], nature: tuple[C.VarInfo, ...], formula: C.Expr, u: C.VarInfo):
        self.params = params
        self.nature = nature
        self.formula = formula
        self.targets = (*nature, u)


class GroundModel(Model):
    """The model with nature's choices and oi classes solved for (see the module's docstring)."""

    def __init__(self, theory: C.TheoryDef):
        super().__init__(theory)
        self.solver = SolvingEvaluator(self.ground)
        self._patterns: dict[str, _Pattern | None] = {}
        self._nature_map: dict[tuple[str, tuple[C.Value, ...], World], dict[C.GroundAction, Rational]] = {}
        self._pos: dict[tuple[str, bool], list[dict[C.Value, int]]] = {}
        self._action_rank = {name: i for i, name in enumerate(theory.actions)}
        self._oi_bodies: list[tuple[str, C.Expr, tuple[C.VarInfo, ...]]] | None = None
        # per axiom kind and action name: whether the axiom reads no fluent for that action (then its
        # answer for a ground action is the same in every world, and is computed once)
        self._rigid: dict[tuple[str, str], bool] = {}
        self._rigid_poss: dict[C.GroundAction, bool] = {}
        self._rigid_lik: dict[C.GroundAction, Rational] = {}
        self.solved = 0  # counters of work, for tests
        self.fallbacks = 0

    # ------------------------------------------------------------ successor states

    def _successor(self, a: C.GroundAction, w: World) -> World:
        if all(self._frame(ssa, a.name) for ssa in self.theory.ssas.values()):
            return w  # (an action that changes no fluent, such as a sensing action)
        return super()._successor(a, w)

    def _closed_ssa(self, ssa: C.SSA, a: C.GroundAction, w: World) -> set[tuple[C.Value, ...]]:
        if self._frame(ssa, a.name):
            return set(w.ext(ssa.fluent.name))
        return super()._closed_ssa(ssa, a, w)

    def _frame(self, ssa: C.SSA, name: str) -> bool:
        """Whether the successor state axiom of ``ssa.fluent``, for actions named ``name``, simplifies
        to the fluent itself (``F(x) <-> ... | ~(a = ...) & F(x)`` for an action it does not
        mention): then the action leaves the fluent as it is, in every world."""
        key = ("frame " + ssa.fluent.name, name)
        got = self._rigid.get(key)
        if got is None:
            got = False
            if not ssa.outer and not ssa.fluent.functional:
                act = self.theory.actions[name]
                params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
                term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
                body = simplify(substitute(ssa.body, {ssa.action_var: term}))
                got = (
                    isinstance(body, C.Atom)
                    and body.fluent is ssa.fluent
                    and len(body.args) == len(ssa.head)
                    and all(isinstance(x, C.Var) and x.var is h for x, h in zip(body.args, ssa.head))
                )
            self._rigid[key] = got
        return got

    # ------------------------------------------------------------ axioms that read no fluent

    def poss(self, a: C.GroundAction, w: World) -> bool:
        if not self._world_free("poss", a.name):
            return super().poss(a, w)
        got = self._rigid_poss.get(a)
        if got is None:
            got = self._rigid_poss[a] = super().poss(a, w)
        return got

    def likelihood(self, a: C.GroundAction, w: World) -> Rational:
        if not self._world_free("likelihood", a.name):
            return super().likelihood(a, w)
        got = self._rigid_lik.get(a)
        if got is None:
            got = self._rigid_lik[a] = super().likelihood(a, w)
        return got

    def _world_free(self, kind: str, name: str) -> bool:
        """Whether the precondition (``poss``) or likelihood axiom, for actions named ``name``, reads
        no fluent: then the reference computes it in the first world asked and that answer holds in
        every world (its errors too, which are raised before anything is kept)."""
        key = (kind, name)
        got = self._rigid.get(key)
        if got is None:
            got = self._rigid[key] = self._reads_no_fluent(kind, name)
        return got

    def _reads_no_fluent(self, kind: str, name: str) -> bool:
        th = self.theory
        if kind == "likelihood" and th.likelihood_eqs:
            eq = th.likelihood_eqs.get(name)
            return eq is None or rigid(eq.value)
        ax = th.poss if kind == "poss" else th.likelihood
        if ax is None:
            return True
        if ax.outer:
            return False  # (the reference checks that every value of the free variables agrees)
        act = th.actions[name]
        params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
        term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
        return rigid(simplify(substitute(ax.body, {ax.action_var: term})))

    # ------------------------------------------------------------ nature

    def nature(
        self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World
    ) -> tuple[tuple[C.GroundAction, Rational], ...]:
        key = (act.name, agent_args, w)
        got = self._nature.get(key)
        if got is None:
            got = self._solved_nature(act, agent_args, w)
            if got is None:
                self.fallbacks += 1
                got = super().nature(act, agent_args, w)
            else:
                self.solved += 1
                self._nature[key] = got
        return got

    def nature_map(self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World) -> dict[C.GroundAction, Rational]:
        """Nature's choice as a mapping from instance to likelihood (the possible ones only)."""
        key = (act.name, agent_args, w)
        got = self._nature_map.get(key)
        if got is None:
            got = dict(self.nature(act, agent_args, w))
            self._nature_map[key] = got
        return got

    def _solved_nature(
        self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World
    ) -> tuple[tuple[C.GroundAction, Rational], ...] | None:
        if not act.nature_params:
            return None  # one instance: nothing to search
        pat = self._pattern(act)
        if pat is None:
            return None
        env: Env = {}
        it = iter(agent_args)
        for v, p in zip(pat.params, act.params):
            if not p.nature:
                env[v] = next(it)
        try:
            sols = self.solver.solutions(pat.formula, pat.targets, env, w)
        except ModelError:
            return None
        found: dict[tuple[int, ...], C.GroundAction] = {}
        for sol in sols:
            nat = sol[:-1]
            i = self._instance_key(act, nat)
            if i is None or i in found:
                continue  # outside nature's sorts: not an instance
            it = iter(agent_args)
            nit = iter(nat)
            args = tuple(next(nit) if q.nature else next(it) for q in act.params)
            found[i] = self.ground(act, args)
        weighted: list[tuple[C.GroundAction, Rational]] = []
        total = ZERO
        for i in sorted(found):
            g = found[i]
            if self.poss(g, w):
                lik = self.likelihood(g, w)
                weighted.append((g, lik))
                total += lik
        if total != 1:
            return None  # let the reference decide (and explain)
        return tuple((g, lik) for g, lik in weighted if lik > 0)

    def _instance_key(self, act: C.ActionSig, nat: tuple[C.Value, ...]) -> tuple[int, ...] | None:
        """Where nature's arguments ``nat`` come among the instances of ``act`` in the reference's
        order (the positions of the values in nature's sorts, compared as tuples), or None when a
        value is outside its sort. Nothing is enumerated: a sort of readings may be large."""
        positions = self._positions(act, nature_only=True)
        key = []
        for v, pos in zip(nat, positions):
            j = pos.get(v)
            if j is None:
                return None
            key.append(j)
        return tuple(key)

    def _positions(self, act: C.ActionSig, *, nature_only: bool) -> list[dict[C.Value, int]]:
        """For each parameter of ``act`` (nature's only, if asked), each value's position in its
        sort; the sorts must be finite, as for enumerating the instances (E717)."""
        key = (act.name, nature_only)
        got = self._pos.get(key)
        if got is None:
            got = []
            for i, p in enumerate(act.params):
                if nature_only and not p.nature:
                    continue
                what = (
                    f"nature's parameter {p.name or i + 1} of {act.name}"
                    if nature_only
                    else (f"parameter {p.name or i + 1} of {act.name}")
                )
                got.append({v: j for j, v in enumerate(finite(p.sort, what))})
            self._pos[key] = got
        return got

    def _pattern(self, act: C.ActionSig) -> _Pattern | None:
        if act.name in self._patterns:
            return self._patterns[act.name]
        pat = None
        th = self.theory
        params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
        nature = tuple(v for v, p in zip(params, act.params) if p.nature)
        if th.likelihood_eqs:
            eq = th.likelihood_eqs.get(act.name)
            if eq is not None:
                u = C.VarInfo("u", C.REAL, in_sort_only=False)
                body = substitute(C.Cmp("=", C.Var(u), eq.value), {p: C.Var(v) for p, v in zip(eq.params, params)})
                pat = _Pattern(params, nature, positive_cases(body, u), u)
        elif th.likelihood is not None and not th.likelihood.outer and th.likelihood.value_var is not None:
            ax = th.likelihood
            uv = th.likelihood.value_var
            term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
            body = simplify(substitute(ax.body, {ax.action_var: term}))
            pat = _Pattern(params, nature, simplify(positive_cases(body, uv)), uv)
        self._patterns[act.name] = pat
        return pat

    # ------------------------------------------------------------ oi classes

    def oi_class(self, a: C.GroundAction) -> tuple[C.GroundAction, ...]:
        got = self._oi.get(a)
        if got is not None:
            return got
        ax = self.theory.oi
        if ax is None or ax.outer or ax.value_var is None:
            return super().oi_class(a)
        self._check_all_finite()
        found: dict[tuple[int, tuple[int, ...]], C.GroundAction] = {}
        try:
            for name, body, params in self._oi_patterns(ax):
                for args in self.solver.solutions(body, params, {ax.value_var: a}, self.empty_world):
                    i = self._action_key(name, args)
                    if i is not None:
                        found[i] = self.ground_named(name, args)
        except ModelError:
            return super().oi_class(a)
        if self._action_key(a.name, a.args) not in found:
            return super().oi_class(a)  # (it reports the error)
        got = tuple(found[i] for i in sorted(found))
        self._oi[a] = got
        return got

    def _oi_patterns(self, ax: C.ActionAxiom) -> list[tuple[str, C.Expr, tuple[C.VarInfo, ...]]]:
        """The oi axiom with its first action an open term of each action, simplified once (the
        same for every second action)."""
        if self._oi_bodies is None:
            self._oi_bodies = []
            for act in self.theory.actions.values():
                params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
                term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
                self._oi_bodies.append((act.name, simplify(substitute(ax.body, {ax.action_var: term})), params))
        return self._oi_bodies

    def _check_all_finite(self) -> None:
        """Every action's parameters range over finite sorts (E717 for the first that does not, as
        enumerating every ground action would say)."""
        for act in self.theory.actions.values():
            self._positions(act, nature_only=False)

    def _action_key(self, name: str, args: tuple[C.Value, ...]) -> tuple[int, tuple[int, ...]] | None:
        """Where the ground action ``name(args)`` comes among all ground actions in the reference's
        order (actions as declared, then the positions of the arguments in their sorts), or None
        when it is not one."""
        act = self.theory.actions.get(name)
        if act is None or len(args) != len(act.params):
            return None
        key = []
        for v, pos in zip(args, self._positions(act, nature_only=False)):
            j = pos.get(v)
            if j is None:
                return None
            key.append(j)
        return self._action_rank[name], tuple(key)

    # ------------------------------------------------------------ belief progression

    def observed(self, a: C.GroundAction, s: World) -> tuple[tuple[C.GroundAction, Rational], ...]:
        key = (a, s)
        got = self._observed.get(key)
        if got is None:
            act = self.theory.actions[a.name]
            if not act.nature_params:
                return super().observed(a, s)
            agent = self.agent_args(a)
            nm = self.nature_map(act, agent, s)
            out = []
            for b in self.oi_class(a):
                if b.name == a.name and self.agent_args(b) == agent:
                    p = nm.get(b)
                    if p is not None:
                        out.append((b, p))
                elif self.poss(b, s):
                    p = self.likelihood(b, s)
                    if p != 0:
                        out.append((b, p))
            got = tuple(out)
            self._observed[key] = got
        return got


__all__ = ["GroundModel", "SolvingEvaluator", "cases", "positive_cases", "simplify", "substitute"]
