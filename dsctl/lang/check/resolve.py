"""Terms and formulas resolved: names to variables, constants, fluents, actions and definitions, with sorts checked."""

from __future__ import annotations

from typing import assert_never

from ... import core as C
from ...numbers import Rational
from .. import syntax as S
from .scope import BUILTINS, Ctx, Scope, did_you_mean
from .sorts import (
    ACT,
    ANY,
    BOOL,
    NUM,
    EnumT,
    SortChecker,
    Type,
    VarT,
    common_type,
    sort_type,
    type_name,
    want_of,
)


class Resolver(SortChecker):
    """Resolves terms and formulas."""

    # ------------------------------------------------------------ expressions

    def expr(self, e: S.Expr, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> tuple[C.Expr, Type]:
        """Resolve ``e``; returns the core node and its type."""
        match e:
            case S.Num(value):
                return C.Const(value, e.span), NUM
            case S.Bool(value):
                return C.Const(value, e.span), BOOL
            case S.Name(name):
                return self._name(e, name, scope, th, ctx)
            case S.App():
                return self._app(e, scope, th, ctx)
            case S.Neg(arg):
                a, t = self.expr(arg, scope, th, ctx)
                self._want_num(t, arg, "'-'")
                if isinstance(a, C.Const) and isinstance(a.value, (int, Rational)) and not isinstance(a.value, bool):
                    return C.Const(-a.value, e.span), NUM
                return C.Negate(a, e.span), NUM
            case S.BinOp(op, left, right):
                a, ta = self.expr(left, scope, th, ctx)
                b, tb = self.expr(right, scope, th, ctx)
                self._want_num(ta, left, f"'{op}'")
                self._want_num(tb, right, f"'{op}'")
                return C.Arith(op, a, b, e.span), NUM
            case S.Compare(op, left, right):
                return self._compare(e, op, left, right, scope, th, ctx)
            case S.Not(arg):
                a, t = self.expr(arg, scope, th, ctx)
                self._want_bool(t, arg)
                return C.NotF(a, e.span), BOOL
            case S.And(parts) | S.Or(parts):
                cs = []
                for p in parts:
                    c, t = self.expr(p, scope, th, ctx)
                    self._want_bool(t, p)
                    cs.append(c)
                node = C.AndF(tuple(cs), e.span) if isinstance(e, S.And) else C.OrF(tuple(cs), e.span)
                return node, BOOL
            case S.Implies(left, right):
                a, ta = self.expr(left, scope, th, ctx)
                b, tb = self.expr(right, scope, th, ctx)
                self._want_bool(ta, left)
                self._want_bool(tb, right)
                return C.OrF((C.negate(a), b), e.span), BOOL
            case S.Iff(left, right):
                a, ta = self.expr(left, scope, th, ctx)
                b, tb = self.expr(right, scope, th, ctx)
                self._want_bool(ta, left)
                self._want_bool(tb, right)
                return C.IffF(a, b, e.span), BOOL
            case S.Quant(kind, decls, body):
                seen: set[str] = set()
                vs: dict[str, C.VarInfo] = {}
                for d in decls:
                    if d.name in seen:
                        self.err("E201", f"'{d.name}' is quantified twice here", d.span)
                    seen.add(d.name)
                    vs[d.name] = self.new_var(d, th, what="quantified variable")
                b, t = self.expr(body, scope.child(vs), th, ctx)
                self._want_bool(t, body)
                vt = tuple(vs.values())
                if kind == "exists":
                    return C.Exists(vt, b, e.span), BOOL
                return C.forall(vt, b, e.span), BOOL
            case S.Cond(branches, otherwise):
                bs = []
                types = []
                for cond, term in branches:
                    cc, ct = self.expr(cond, scope, th, ctx)
                    self._want_bool(ct, cond)
                    tc, tt = self.expr(term, scope, th, ctx)
                    bs.append((cc, tc))
                    types.append(tt)
                oc, ot = self.expr(otherwise, scope, th, ctx)
                types.append(ot)
                return C.IfTerm(tuple(bs), oc, e.span), common_type(types)
        assert_never(e)

    def _want_bool(self, t: Type, e: S.Expr) -> None:
        if t in (BOOL, ANY):
            return
        if isinstance(t, VarT):
            self._cons.use(t.var, BOOL, e.span)
            return
        self.err("E206", f"expected a formula here, found {type_name(t)}", e.span)

    def _want_num(self, t: Type, e: S.Expr, what: str) -> None:
        if t in (NUM, ANY):
            return
        if isinstance(t, VarT):
            self._cons.use(t.var, NUM, e.span)
            return
        self.err("E206", f"{what} needs numbers, found {type_name(t)}", e.span)

    def _name(self, e: S.Name, name: str, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> tuple[C.Expr, Type]:
        v = scope.lookup(name)
        if v is not None:
            return C.Var(v, e.span), VarT(v) if v.sort is None or v.sort.kind != "enum" else EnumT(v.sort)
        if name in th.constants:
            return C.Const(name, e.span), EnumT(th.constants[name])
        if name in th.fluents or name in th.actions or name in th.defs:
            return self._app(S.App(name, (), span=e.span, name_span=e.span), scope, th, ctx)
        if scope.allow_free and scope.free is not None:
            if name not in scope.free:
                fv = C.VarInfo(name, None, e.span)
                scope.free[name] = fv
                self._pending.append((fv, "free variable", False))
            fv = scope.free[name]
            return C.Var(fv, e.span), VarT(fv)
        self._unknown(name, e.span, scope, th, ctx)
        return C.Const(0, e.span), ANY

    def _unknown(self, name: str, span: S.Span | None, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> None:
        cands = set(scope.names()) | set(th.constants) | set(th.fluents) | set(th.actions) | set(th.defs)
        hint = did_you_mean(name, cands)
        self.err("E200", f"unknown name '{name}'", span, hint=hint, context=(f"in {ctx.what}",) if ctx.what else ())

    def _app(self, e: S.App, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> tuple[C.Expr, Type]:
        name, args = e.name, e.args
        span = e.name_span or e.span
        if name in ("Know", "B", "E"):
            return self._modal(e, scope, th, ctx)
        if name in BUILTINS:
            lo, hi = BUILTINS[name]
            if not lo <= len(args) <= hi:
                self.err(
                    "E205", f"{name} takes {lo if lo == hi else f'at least {lo}'} argument(s), got {len(args)}", e.span
                )
            cs = []
            for a in args:
                c, t = self.expr(a, scope, th, ctx)
                self._want_num(t, a, name)
                cs.append(c)
            return C.Builtin(name, tuple(cs), e.span), NUM
        if name in th.fluents:
            f = th.fluents[name]
            if ctx.rigid_only:
                self.err(
                    "E208",
                    f"'{name}' is a fluent, and a rigid definition cannot depend on the state",
                    span,
                    context=(f"in {ctx.what}",),
                )
            elif not ctx.fluents:
                self.err("E208", f"the fluent '{name}' cannot appear in {ctx.what}", span)
            fargs = self._args(e, f.params, scope, th, ctx, f"the fluent {name}")
            if f.functional:
                assert f.result is not None
                return C.FluentValue(f, fargs, e.span), sort_type(f.result)
            return C.Atom(f, fargs, e.span), BOOL
        if name in th.actions:
            act = th.actions[name]
            if not ctx.actions:
                self.err("E208", f"the action '{name}' cannot appear in {ctx.what}", span)
            aargs = self._args(e, tuple(p.sort for p in act.params), scope, th, ctx, f"the action {name}", action=act)
            return C.ActionTerm(act, aargs, e.span), ACT
        if name in th.defs:
            d = th.defs[name]
            if len(args) != len(d.params):
                self.err(
                    "E205",
                    f"{name} takes {len(d.params)} argument(s), got {len(args)}",
                    e.span,
                    notes=(f"{name} is defined at {d.span}",) if d.span else (),
                )
            dargs = tuple(self.expr(a, scope, th, ctx)[0] for a in args)
            return C.DefCall(d, dargs, e.span), ANY
        v = scope.lookup(name)
        if v is not None:
            self.err("E204", f"'{name}' is a variable and cannot be applied to arguments", span)
            return C.Const(0, e.span), ANY
        if name in ("Poss", "l", "oi"):
            self.err("E209", f"'{name}' can only stand on the left of its axiom", span)
            return C.Const(False, e.span), BOOL
        self._unknown(name, span, scope, th, ctx)
        for a in args:
            self.expr(a, scope, th, ctx)
        return C.Const(False, e.span), ANY

    def _args(
        self,
        e: S.App,
        sorts: tuple[C.Sort, ...],
        scope: Scope,
        th: C.TheoryDef,
        ctx: Ctx,
        what: str,
        action: C.ActionSig | None = None,
    ) -> tuple[C.Expr, ...]:
        args = e.args
        if len(args) != len(sorts):
            notes: tuple[str, ...] = ()
            hint = None
            if action is not None:
                notes = (f"declared as  {action.signature()}",)
                if len(args) == len(action.agent_params) and action.nature_params:
                    hint = (
                        "in a formula an action term names all its arguments, nature's too: "
                        f"{action.name}({', '.join(p.name or p.sort.name for p in action.params)})"
                    )
            self.err("E205", f"{what} takes {len(sorts)} argument(s), got {len(args)}", e.span, notes=notes, hint=hint)
        out = []
        for i, a in enumerate(args):
            c, t = self.expr(a, scope, th, ctx)
            if i < len(sorts):
                self._check_arg(c, t, sorts[i], a, what, i)
            out.append(c)
        return tuple(out)

    def _check_arg(self, c: C.Expr, t: Type, sort: C.Sort, a: S.Expr, what: str, i: int) -> None:
        pos = f"argument {i + 1} of {what}"
        if sort.kind == "unknown":
            return
        if isinstance(t, VarT):
            self._cons.use(t.var, sort, a.span)
            return
        if t == ANY:
            return
        if sort.kind == "enum":
            if isinstance(t, EnumT) and t.sort is not sort and t.sort.name != sort.name:
                self.err("E206", f"{pos} must be {sort.describe()}, found {type_name(t)}", a.span)
            elif t in (NUM, BOOL, ACT):
                self.err("E206", f"{pos} must be {sort.describe()}, found {type_name(t)}", a.span)
            elif isinstance(t, EnumT) and isinstance(c, C.Const) and c.value not in sort:
                self.err("E206", f"{c.value} is not a value of {sort.describe()}", a.span)
        elif sort.kind in ("int", "real"):
            if t != NUM:
                self.err("E206", f"{pos} must be a number ({sort.describe()}), found {type_name(t)}", a.span)
            elif sort.kind == "int" and isinstance(c, C.Const) and c.value not in sort:
                self.warn(
                    "W206",
                    f"{C.format_value(c.value)} is not in {sort.describe()}",
                    a.span,
                    hint="an atom with a value outside its sort is always false",
                )

    def _modal(self, e: S.App, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> tuple[C.Expr, Type]:
        name = e.name
        label = {"Know": "Know", "B": "B", "E": "E"}[name]
        if len(e.args) != 1:
            self.err("E205", f"{label} takes one argument, got {len(e.args)}", e.span)
            return C.Const(False, e.span), BOOL
        if not ctx.subjective:
            self.err(
                "E210",
                f"{label}(...) speaks of the agent's belief and cannot appear in {ctx.what}",
                e.name_span or e.span,
            )
        inner = Ctx(
            f"{label}(...)",
            fluents=ctx.fluents,
            subjective=False,
            objective_ok=True,
            rigid_only=ctx.rigid_only,
            actions=ctx.actions,
        )
        a, t = self.expr(e.args[0], scope, th, inner)
        if name == "E":
            self._want_num(t, e.args[0], "E")
            return C.Expect(a, e.span), NUM
        self._want_bool(t, e.args[0])
        if name == "Know":
            return C.Know(a, e.span), BOOL
        return C.Bel(a, e.span), NUM

    def _compare(
        self, e: S.Compare, op: str, left: S.Expr, right: S.Expr, scope: Scope, th: C.TheoryDef, ctx: Ctx
    ) -> tuple[C.Expr, Type]:
        a, ta = self.expr(left, scope, th, ctx)
        b, tb = self.expr(right, scope, th, ctx)
        if op in ("=", "!="):
            self._unify(ta, tb, e, left, right)
        else:
            self._want_num(ta, left, f"'{op}'")
            self._want_num(tb, right, f"'{op}'")
        return C.Cmp(op, a, b, e.span), BOOL

    def _unify(self, ta: Type, tb: Type, e: S.Expr, left: S.Expr, right: S.Expr) -> None:
        if isinstance(ta, VarT) and isinstance(tb, VarT):
            self._cons.union(ta.var, tb.var)
            return
        if isinstance(ta, VarT):
            self._cons.use(ta.var, want_of(tb), right.span)
            return
        if isinstance(tb, VarT):
            self._cons.use(tb.var, want_of(ta), left.span)
            return
        if ANY in (ta, tb):
            return
        if isinstance(ta, EnumT) and isinstance(tb, EnumT):
            if ta.sort.name != tb.sort.name:
                self.err("E206", f"comparing {ta.sort.name} with {tb.sort.name}: they are never equal", e.span)
            return
        if ta != tb:
            self.err("E206", f"comparing {type_name(ta)} with {type_name(tb)}", e.span)
