"""Syntax trees to checked definitions: names resolved, sorts inferred, and every diagnostic collected.

The checker never stops at the first problem: it records a diagnostic, substitutes something
harmless, and goes on, so that one run of ``dsctl check`` shows everything that is wrong.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from fractions import Fraction

from .. import core as C
from ..diagnostics import SOURCES, Diagnostic, error, warning
from . import syntax as S

RESERVED = {"Know", "B", "E", "Poss", "l", "oi", "abs", "min", "max"}
BUILTINS = {"abs": (1, 1), "min": (2, 99), "max": (2, 99)}


def suggest(name: str, candidates: Iterable[str]) -> str | None:
    """The nearest known name, for 'did you mean ...?'."""
    cands = [c for c in set(candidates) if c != name]
    close = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in cands}
        if name.lower() in lowered:
            return lowered[name.lower()]
        return None
    return close[0]


def _did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    s = suggest(name, candidates)
    return f"did you mean '{s}'?" if s else None


# ---------------------------------------------------------------- types used while checking

BOOL = "bool"
NUM = "num"
ACT = "action"
ANY = "any"


@dataclass(frozen=True)
class EnumT:
    sort: C.Sort


@dataclass(frozen=True)
class VarT:
    var: C.VarInfo


Type = object  # BOOL | NUM | ACT | ANY | EnumT | VarT


def type_name(t: Type) -> str:
    if isinstance(t, EnumT):
        return t.sort.name
    if isinstance(t, VarT):
        return t.var.sort.name if t.var.sort else "a value"
    return {BOOL: "a truth value", NUM: "a number", ACT: "an action", ANY: "a value"}.get(str(t), str(t))


# ---------------------------------------------------------------- scopes


@dataclass
class Scope:
    """Variables in scope, innermost last; ``free`` collects an axiom's free variables when allowed."""

    vars: dict[str, C.VarInfo] = field(default_factory=dict)
    parent: Scope | None = None
    allow_free: bool = False
    free: dict[str, C.VarInfo] | None = None

    def lookup(self, name: str) -> C.VarInfo | None:
        s: Scope | None = self
        while s is not None:
            if name in s.vars:
                return s.vars[name]
            s = s.parent
        return None

    def child(self, vars: dict[str, C.VarInfo]) -> Scope:
        return Scope(vars, self, self.allow_free, self.free)

    def names(self) -> set[str]:
        out: set[str] = set()
        s: Scope | None = self
        while s is not None:
            out |= set(s.vars)
            s = s.parent
        return out


@dataclass
class Ctx:
    """What a formula may mention where it stands."""

    what: str  # for messages: "the successor state axiom of Loc", "a program condition", ...
    fluents: bool = True  # fluent atoms allowed
    subjective: bool = False  # Know / B / E allowed
    objective_ok: bool = True  # fluents allowed outside Know/B (else: an error, belief programs)
    rigid_only: bool = False  # definitions: no fluents at all
    actions: bool = True


class _Constraints:
    """Sort constraints on variables, and union-find over variables that are equated."""

    def __init__(self) -> None:
        self.uses: dict[C.VarInfo, list[tuple[object, S.Span | None]]] = {}
        self.parent: dict[C.VarInfo, C.VarInfo] = {}

    def find(self, v: C.VarInfo) -> C.VarInfo:
        while self.parent.get(v, v) is not v:
            v = self.parent[v]
        return v

    def union(self, a: C.VarInfo, b: C.VarInfo) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra is not rb:
            self.parent[ra] = rb

    def use(self, v: C.VarInfo, what: object, span: S.Span | None) -> None:
        self.uses.setdefault(v, []).append((what, span))


# ---------------------------------------------------------------- the checker


class Checker:
    """Collects diagnostics; one instance per file."""

    def __init__(self, path: str, free_vars: str = "forall"):
        self.path = path
        self.free_vars = free_vars  # how axioms read variables free on the right only: "forall" | "exists"
        self.diags: list[Diagnostic] = []
        self._cons = _Constraints()
        self._pending: list[tuple[C.VarInfo, str, bool]] = []

    def err(self, code: str, msg: str, span: S.Span | None, **kw: object) -> None:
        self.diags.append(error(code, msg, span, **kw))  # type: ignore[arg-type]

    def warn(self, code: str, msg: str, span: S.Span | None, **kw: object) -> None:
        self.diags.append(warning(code, msg, span, **kw))  # type: ignore[arg-type]

    @property
    def failed(self) -> bool:
        return any(d.is_error for d in self.diags)

    # ------------------------------------------------------------ variables and their sorts

    def new_var(
        self,
        decl: S.VarDecl | str,
        theory: C.TheoryDef,
        span: S.Span | None = None,
        need_finite: bool = True,
        what: str = "variable",
    ) -> C.VarInfo:
        """A bound variable; its sort comes from its declaration or is inferred from its uses."""
        if isinstance(decl, S.VarDecl):
            name, sort_name, span = decl.name, decl.sort, decl.span
        else:
            name, sort_name = decl, None
        v = C.VarInfo(name, None, span)
        if sort_name is not None:
            sort = theory.sorts.get(sort_name)
            if sort is None:
                self.err("E202", f"unknown sort '{sort_name}'", span, hint=_did_you_mean(sort_name, theory.sorts))
            else:
                v.sort = sort
                self._cons.use(v, ("declared", sort), span)
        if name in theory.constants:
            self.warn(
                "W214",
                f"the {what} '{name}' hides the constant '{name}' of {theory.constants[name].name}",
                span,
                hint="rename the variable",
            )
        self._pending.append((v, what, need_finite))
        return v

    def settle_sorts(self, theory: C.TheoryDef) -> None:
        """Give every variable checked so far its sort, reporting conflicts and sorts that cannot be inferred."""
        groups: dict[C.VarInfo, list[C.VarInfo]] = {}
        for v, _, _ in self._pending:
            groups.setdefault(self._cons.find(v), []).append(v)
        for members in groups.values():
            self._settle_group(members, theory)
        for v, what, need_finite in self._pending:
            if v.sort is None and need_finite:
                self.err(
                    "E207",
                    f"cannot infer the sort of the {what} '{v.name}'",
                    v.span,
                    hint=f"declare it, as in  exists {v.name}: SortName (...)",
                )
        self._pending.clear()
        self._cons = _Constraints()

    def _settle_group(self, members: list[C.VarInfo], theory: C.TheoryDef) -> None:
        uses: list[tuple[object, S.Span | None]] = []
        for m in members:
            uses.extend(self._cons.uses.get(m, []))
            if m.sort is not None and not any(m is p for p, _, _ in self._pending):
                uses.append((("declared", m.sort), m.span))
        declared = [(w[1], sp) for w, sp in uses if isinstance(w, tuple) and w[0] == "declared"]
        enums: dict[str, tuple[C.Sort, S.Span | None]] = {}
        ranges: list[C.Sort] = []
        kinds: set[str] = set()
        if any(
            isinstance(x, C.Sort) and x.kind == "unknown"
            for x in (w[1] if isinstance(w, tuple) else w for w, _ in uses)
        ):
            return  # an unknown sort was reported where it was named
        for w, sp in uses:
            s = w[1] if isinstance(w, tuple) else w
            if isinstance(s, C.Sort):
                if s.kind == "enum":
                    enums.setdefault(s.name, (s, sp))
                elif s.kind == "int":
                    ranges.append(s)
                    kinds.add(NUM)
                elif s.kind == "real":
                    kinds.add(NUM)
                elif s.kind == "action":
                    kinds.add(ACT)
            elif w in (NUM, ACT, BOOL):
                kinds.add(str(w))
        names = ", ".join(sorted({m.name for m in members}))
        problem = None
        if len(enums) > 1:
            (s1, sp1), (s2, sp2) = list(enums.values())[:2]
            problem = (f"'{names}' is used both as {s1.name} and as {s2.name}", sp2)
        elif enums and kinds:
            s1, sp1 = next(iter(enums.values()))
            problem = (f"'{names}' is used both as {s1.name} and as {type_name(next(iter(kinds)))}", sp1)
        elif NUM in kinds and ACT in kinds:
            problem = (f"'{names}' is used both as a number and as an action", members[0].span)
        if problem:
            self.err("E206", problem[0], problem[1])
            return
        sort: C.Sort | None
        if declared:
            sort = declared[0][0]
        elif enums:
            sort = next(iter(enums.values()))[0]
        elif ACT in kinds:
            sort = C.ACTION
        elif ranges:
            lo = min(r.lo for r in ranges)
            hi = max(r.hi for r in ranges)
            names_ = sorted({r.name for r in ranges})
            sort = ranges[0] if len(names_) == 1 else C.Sort.int_range("∪".join(names_), lo, hi)
        else:
            sort = None
        for m in members:
            if m.sort is None:
                m.sort = sort

    def _constrain(self, t: Type, want: object, span: S.Span | None) -> None:
        if isinstance(t, VarT):
            self._cons.use(t.var, want, span)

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
                if isinstance(a, C.Const) and isinstance(a.value, (int, Fraction)) and not isinstance(a.value, bool):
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
                return C.IfTerm(tuple(bs), oc, e.span), _common(types)
        raise AssertionError(f"unknown expression {e!r}")  # pragma: no cover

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
        hint = _did_you_mean(name, cands)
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
                return C.FluentValue(f, fargs, e.span), _sort_type(f.result)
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
            self._cons.use(ta.var, _want_of(tb), right.span)
            return
        if isinstance(tb, VarT):
            self._cons.use(tb.var, _want_of(ta), left.span)
            return
        if ANY in (ta, tb):
            return
        if isinstance(ta, EnumT) and isinstance(tb, EnumT):
            if ta.sort.name != tb.sort.name:
                self.err("E206", f"comparing {ta.sort.name} with {tb.sort.name}: they are never equal", e.span)
            return
        if ta != tb:
            self.err("E206", f"comparing {type_name(ta)} with {type_name(tb)}", e.span)

    # ------------------------------------------------------------ programs

    def program(self, p: S.Program, scope: Scope, th: C.TheoryDef, procs: dict[str, C.ProcDef], ctx: Ctx) -> C.Prog:
        match p:
            case S.Nil():
                return C.PNil(p.span)
            case S.Test(cond):
                return C.PTest(self.condition(cond, scope, th, ctx), p.span)
            case S.Call(name, args):
                return self._call(p, name, args, scope, th, procs, ctx)
            case S.Seq(parts):
                return C.PSeq(tuple(self.program(q, scope, th, procs, ctx) for q in parts), p.span)
            case S.Choice(parts):
                return C.PChoice(tuple(self.program(q, scope, th, procs, ctx) for q in parts), p.span)
            case S.Star(body):
                return C.PStar(self.program(body, scope, th, procs, ctx), p.span)
            case S.Pi(decls, body):
                vs = {d.name: self.new_var(d, th, what="pi variable") for d in decls}
                return C.PPi(tuple(vs.values()), self.program(body, scope.child(vs), th, procs, ctx), p.span)
            case S.If(branches, otherwise):
                bs = tuple(
                    (self.condition(c, scope, th, ctx), self.program(q, scope, th, procs, ctx)) for c, q in branches
                )
                oth = self.program(otherwise, scope, th, procs, ctx) if otherwise is not None else None
                return C.PIf(bs, oth, p.span)
            case S.While(cond, body):
                return C.PWhile(self.condition(cond, scope, th, ctx), self.program(body, scope, th, procs, ctx), p.span)
        raise AssertionError(f"unknown program {p!r}")  # pragma: no cover

    def condition(self, cond: S.Expr, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> C.Expr:
        c, t = self.expr(cond, scope, th, ctx)
        self._want_bool(t, cond)
        if not ctx.objective_ok:
            for part in C.objective_parts(c):
                name = part.fluent.name if isinstance(part, (C.Atom, C.FluentValue)) else part.entry.fluent.name  # type: ignore[union-attr]
                self.err(
                    "E400",
                    f"the agent cannot evaluate the fluent '{name}' directly: this theory is noisy or its "
                    "initial state uncertain",
                    part.span,
                    hint="wrap the condition in Know(...), or compare B(...) with a threshold",
                    context=(f"in {ctx.what}",),
                )
        return c

    def _call(
        self,
        p: S.Call,
        name: str,
        args: tuple[S.Expr, ...],
        scope: Scope,
        th: C.TheoryDef,
        procs: dict[str, C.ProcDef],
        ctx: Ctx,
    ) -> C.Prog:
        span = p.name_span or p.span
        expr_ctx = Ctx(ctx.what, fluents=True, subjective=ctx.subjective, objective_ok=ctx.objective_ok)
        if name in procs:
            proc = procs[name]
            if len(args) != len(proc.params):
                self.err("E205", f"the procedure {name} takes {len(proc.params)} argument(s), got {len(args)}", p.span)
            cs = []
            for i, a in enumerate(args):
                c = self.condition_term(a, scope, th, expr_ctx)
                if i < len(proc.params):
                    self._link_param(c, proc.params[i], a)
                cs.append(c)
            return C.PCall(proc, tuple(cs), p.span)
        if name in th.actions:
            act = th.actions[name]
            agent = act.agent_params
            if len(args) != len(agent):
                hint = None
                if len(args) == len(act.params) and act.nature_params:
                    nat = ", ".join(q.name or q.sort.name for q in act.nature_params)
                    hint = f"nature chooses {nat}: write {name}({', '.join(q.name or q.sort.name for q in agent)})"
                self.err(
                    "E402",
                    f"the action {name} takes {len(agent)} argument(s) from the agent, got {len(args)}",
                    p.span,
                    hint=hint,
                    notes=(f"declared as  {act.signature()}",),
                )
            cs = []
            for i, a in enumerate(args):
                c, t = self.expr(a, scope, th, expr_ctx)
                if i < len(agent):
                    self._check_arg(c, t, agent[i].sort, a, f"the action {name}", i)
                cs.append(c)
            return C.PAction(act, tuple(cs), p.span)
        cands = set(procs) | set(th.actions)
        what = "action or procedure"
        if name in th.fluents:
            self.err("E204", f"'{name}' is a fluent, not an action: a test is written ?({name}(...))", span)
        else:
            self.err(
                "E401", f"unknown {what} '{name}'", span, hint=_did_you_mean(name, cands), context=(f"in {ctx.what}",)
            )
        return C.PNil(p.span)

    def condition_term(self, a: S.Expr, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> C.Expr:
        return self.expr(a, scope, th, ctx)[0]

    def _link_param(self, c: C.Expr, param: C.VarInfo, a: S.Expr) -> None:
        if isinstance(c, C.Var):
            self._cons.union(c.var, param)


def _want_of(t: Type) -> object:
    if isinstance(t, EnumT):
        return t.sort
    return t


def _sort_type(s: C.Sort) -> Type:
    if s.kind == "enum":
        return EnumT(s)
    if s.kind == "bool":
        return BOOL
    return NUM


def _common(types: list[Type]) -> Type:
    concrete = [t for t in types if t not in (ANY,) and not isinstance(t, VarT)]
    return concrete[0] if concrete else ANY


# ---------------------------------------------------------------- theories


def check_theory(tree: S.TheoryFile, free_vars: str = "forall") -> tuple[C.TheoryDef, list[Diagnostic]]:
    """Check a .bat file; the definition is usable only if no diagnostic is an error.

    ``free_vars`` says how to read a variable free on the right of an axiom but not on its left:
    ``forall`` (the paper's footnote: quantified universally around the whole axiom) or ``exists``
    (quantified existentially on the right, as such axioms are usually meant)."""
    ck = Checker(tree.path, free_vars)
    th = C.TheoryDef(tree.path)
    _declare_sorts(ck, tree, th)
    _declare_symbols(ck, tree, th)
    _define_bodies(ck, tree, th)
    _axioms(ck, tree, th)
    _initial(ck, tree, th)
    ck.settle_sorts(th)
    _lint_theory(ck, th)
    return th, ck.diags


def _declared_twice(ck: Checker, kind: str, name: str, span: S.Span | None, first: S.Span | None) -> None:
    ck.err("E201", f"{kind} '{name}' is declared twice", span, notes=(f"first declared at {first}",) if first else ())


def _declare_sorts(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    spans: dict[str, S.Span | None] = {}
    decls = [i for i in tree.items if isinstance(i, S.SortDecl)]
    for d in decls:
        if d.name in th.sorts:
            _declared_twice(ck, "the sort", d.name, d.span, spans.get(d.name))
            continue
        sort = _sort_body(ck, d.name, d.body, th)
        if sort is not None:
            th.sorts[d.name] = sort
            spans[d.name] = d.span
            if sort.kind == "enum":
                for v in sort.values:
                    if isinstance(v, str):
                        if v in th.constants:
                            ck.err(
                                "E201",
                                f"the constant '{v}' belongs to two sorts ({th.constants[v].name} and {d.name})",
                                d.body.span,
                            )
                        th.constants[v] = sort


def _sort_body(ck: Checker, name: str, body: S.SortBody, th: C.TheoryDef) -> C.Sort | None:
    match body:
        case S.RangeSort(lo, hi):
            if hi < lo:
                ck.err("E203", f"the range {lo}..{hi} is empty", body.span, hint=f"write {hi}..{lo}")
                return None
            if hi - lo > 1_000_000:
                ck.err("E203", f"the range {lo}..{hi} is too large for a finite sort", body.span)
                return None
            return C.Sort.int_range(name, lo, hi)
        case S.EnumSort(values):
            if not values:
                ck.err("E203", f"the sort {name} has no values", body.span)
                return None
            if len(set(values)) != len(values):
                ck.err("E201", f"the sort {name} lists a value twice", body.span)
            if all(isinstance(v, int) for v in values):
                ints = tuple(sorted(set(values)))  # type: ignore[type-var]
                return C.Sort(name, "int", ints, min(ints), max(ints))  # type: ignore[type-var,arg-type]
            if any(not isinstance(v, str) for v in values):
                ck.err("E203", f"the sort {name} mixes names and numbers", body.span)
                return None
            for v in values:
                if v in RESERVED:
                    ck.err("E201", f"'{v}' is a reserved name", body.span)
            return C.Sort(name, "enum", tuple(dict.fromkeys(values)))
        case S.AliasSort(target):
            if target in th.sorts:
                return th.sorts[target]
            ck.err("E202", f"unknown sort '{target}'", body.span, hint=_did_you_mean(target, th.sorts))
            return None
    return None  # pragma: no cover


def _sort_ref(ck: Checker, name: str, span: S.Span | None, th: C.TheoryDef) -> C.Sort:
    s = th.sorts.get(name)
    if s is None:
        ck.err("E202", f"unknown sort '{name}'", span, hint=_did_you_mean(name, th.sorts))
        return C.Sort(name, "unknown")  # reported once; uses of it are not checked further
    return s


def _declare_symbols(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    first: dict[str, S.Span | None] = {}

    def claim(name: str, span: S.Span | None) -> bool:
        if name in RESERVED:
            ck.err("E201", f"'{name}' is a reserved name", span)
            return False
        if name in first or name in th.constants:
            _declared_twice(ck, "the name", name, span, first.get(name))
            return False
        first[name] = span
        return True

    for item in tree.items:
        match item:
            case S.FluentDecl(name, params, result):
                if not claim(name, item.span):
                    continue
                sorts = tuple(_sort_ref(ck, p.sort, p.span, th) for p in params)
                for p in params:
                    if p.nature:  # pragma: no cover - the grammar has no nature fluents
                        ck.err("E203", "fluent parameters cannot be nature's", p.span)
                res = _sort_ref(ck, result, item.span, th) if result is not None else None
                th.fluents[name] = C.FluentSig(name, sorts, res, item.span)
            case S.ActionDecl(name, params):
                if not claim(name, item.span):
                    continue
                seen: set[str] = set()
                ps = []
                for p in params:
                    if p.name is not None:
                        if p.name in seen:
                            ck.err("E201", f"the parameter '{p.name}' is declared twice", p.span)
                        seen.add(p.name)
                    ps.append(C.ActionParam(p.name, _sort_ref(ck, p.sort, p.span, th), p.nature))
                th.actions[name] = C.ActionSig(name, tuple(ps), item.span)
            case S.DefDecl(name, params):
                if not claim(name, item.span):
                    continue
                if len(set(params)) != len(params):
                    ck.err("E201", f"a parameter of {name} is named twice", item.span)
                vs = tuple(C.VarInfo(p, None, item.span, in_sort_only=False) for p in params)
                th.defs[name] = C.Definition(name, vs, None, item.span)


def _define_bodies(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    for item in tree.items:
        if isinstance(item, S.DefDecl) and item.name in th.defs:
            d = th.defs[item.name]
            if d.body is not None:
                continue
            scope = Scope({v.name: v for v in d.params})
            ctx = Ctx(f"the definition of {d.name}", rigid_only=True, actions=True)
            d.body, _ = ck.expr(item.body, scope, th, ctx)
    # A definition that calls itself (directly or not) would never finish evaluating.
    for name, d in th.defs.items():
        if d.body is not None and _calls(d.body, d, set()):
            ck.err(
                "E211", f"the definition of {name} calls itself", d.span, hint="rigid definitions cannot be recursive"
            )


def _calls(e: C.Expr, target: C.Definition, seen: set[int]) -> bool:
    if isinstance(e, C.DefCall):
        if e.defn is target:
            return True
        if id(e.defn) not in seen and e.defn.body is not None:
            seen.add(id(e.defn))
            if _calls(e.defn.body, target, seen):
                return True
    return any(_calls(c, target, seen) for c in C.children(e))


def _axiom_scope(ck: Checker, th: C.TheoryDef, bound: dict[str, C.VarInfo]) -> Scope:
    return Scope(dict(bound), None, allow_free=True, free={})


def _report_free(ck: Checker, scope: Scope, th: C.TheoryDef, what: str, left: str) -> tuple[C.VarInfo, ...]:
    """Warn about variables free on the right of an axiom but not on its left (the paper's Loc axiom)."""
    assert scope.free is not None
    out = []
    for name, v in scope.free.items():
        hint = f"bind it where it is used:  exists {name} (...)"
        near = suggest(name, set(th.constants) | {"true", "false"})
        notes = (
            "free variables are quantified universally around the whole axiom, so its right-hand side "
            f"must hold for every value of {name}",
        )
        ck.warn(
            "W210",
            f"'{name}' is free on the right of {what} but not on its left ({left})",
            v.span,
            hint=hint if near is None else f"did you mean '{near}'? otherwise {hint}",
            notes=notes,
        )
        out.append(v)
    return tuple(out)


def _axioms(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    first: dict[str, S.Span | None] = {}
    for item in tree.items:
        match item:
            case S.SuccessorStateAxiom():
                _ssa(ck, item, th, first)
            case S.PreconditionAxiom(avar, body):
                if "Poss" in first:
                    ck.err(
                        "E300",
                        "a second precondition axiom",
                        item.span,
                        notes=(f"the first is at {first['Poss']}",),
                        hint="one axiom  Poss(a) <-> ...  covers all actions",
                    )
                    continue
                first["Poss"] = item.span
                av = C.VarInfo(avar, C.ACTION, item.span)
                scope = _axiom_scope(ck, th, {avar: av})
                b, t = ck.expr(body, scope, th, Ctx("the precondition axiom"))
                ck._want_bool(t, body)
                outer = _report_free(ck, scope, th, "the precondition axiom", f"Poss({avar})")
                b, outer = _close(ck, b, outer)
                th.poss = C.ActionAxiom("poss", av, b, None, outer, item.span)
            case S.LikelihoodAxiom(avar, uvar, body):
                if "l" in first:
                    ck.err("E300", "a second likelihood axiom", item.span, notes=(f"the first is at {first['l']}",))
                    continue
                first["l"] = item.span
                av = C.VarInfo(avar, C.ACTION, item.span)
                uv = C.VarInfo(uvar, C.REAL, item.span, in_sort_only=False)
                scope = _axiom_scope(ck, th, {avar: av, uvar: uv})
                b, t = ck.expr(body, scope, th, Ctx("the likelihood axiom"))
                ck._want_bool(t, body)
                outer = _report_free(ck, scope, th, "the likelihood axiom", f"l({avar}, {uvar})")
                if not _mentions(b, uv):
                    ck.err(
                        "E302",
                        f"the likelihood axiom never says what {uvar} is",
                        item.span,
                        hint=f"give each case an equation  {uvar} = ...",
                    )
                b, outer = _close(ck, b, outer)
                th.likelihood = C.ActionAxiom("likelihood", av, b, uv, outer, item.span)
            case S.LikelihoodEquation(action, value):
                _likelihood_eq(ck, item, action, value, th, first)
            case S.OIAxiom(avar, ovar, body):
                if "oi" in first:
                    ck.err("E300", "a second oi axiom", item.span, notes=(f"the first is at {first['oi']}",))
                    continue
                first["oi"] = item.span
                av = C.VarInfo(avar, C.ACTION, item.span)
                ov = C.VarInfo(ovar, C.ACTION, item.span)
                scope = _axiom_scope(ck, th, {avar: av, ovar: ov})
                b, t = ck.expr(body, scope, th, Ctx("the oi axiom", fluents=False))
                ck._want_bool(t, body)
                outer = _report_free(ck, scope, th, "the oi axiom", f"oi({avar}, {ovar})")
                b, outer = _close(ck, b, outer)
                th.oi = C.ActionAxiom("oi", av, b, ov, outer, item.span)
            case S.BadAxiom():
                pass
    if th.likelihood is not None and th.likelihood_eqs:
        eq = next(iter(th.likelihood_eqs.values()))
        ck.err(
            "E300",
            "both a likelihood axiom l(a, u) <-> ... and equations l(A(x)) = ... are given",
            eq.span,
            notes=(f"the axiom is at {th.likelihood.span}",),
            hint="keep one form",
        )


def _close(ck: Checker, body: C.Expr, outer: tuple[C.VarInfo, ...]) -> tuple[C.Expr, tuple[C.VarInfo, ...]]:
    """With ``--free-vars exists``, a variable free on the right only is bound by exists there."""
    if outer and ck.free_vars == "exists":
        return C.Exists(outer, body, body.span), ()
    return body, outer


def _mentions(e: C.Expr, v: C.VarInfo) -> bool:
    return v in C.free_vars(e)


def _ssa(ck: Checker, item: S.SuccessorStateAxiom, th: C.TheoryDef, first: dict[str, S.Span | None]) -> None:
    head = item.head
    value_name: str | None = None
    target = head
    if isinstance(head, S.Compare) and head.op == "=" and isinstance(head.right, S.Name):
        target, value_name = head.left, head.right.id
    if isinstance(target, S.Name):
        target = S.App(target.id, (), span=target.span, name_span=target.span)
    if not isinstance(target, S.App):
        ck.err("E301", "the left of a successor state axiom must be a fluent atom  F(x, ...)", head.span)
        return
    f = th.fluents.get(target.name)
    if f is None:
        hint = _did_you_mean(target.name, th.fluents)
        if target.name in th.actions:
            ck.err("E204", f"'{target.name}' is an action; a successor state axiom is about a fluent", target.name_span)
        else:
            ck.err("E200", f"unknown fluent '{target.name}'", target.name_span, hint=hint)
        return
    if f.functional and value_name is None:
        ck.err("E301", f"{f.name} is functional: write  [{item.action_var}] {f.name}(...) = y <-> ...", head.span)
        return
    if not f.functional and value_name is not None:
        ck.err("E301", f"{f.name} is relational: write  [{item.action_var}] {f.name}(...) <-> ...", head.span)
        return
    if f.name in first:
        ck.err(
            "E300",
            f"a second successor state axiom for {f.name}",
            item.span,
            notes=(f"the first is at {first[f.name]}",),
        )
        return
    first[f.name] = item.span
    th.ssa_attempts.add(f.name)
    if len(target.args) != f.arity:
        ck.err("E205", f"the fluent {f.name} takes {f.arity} argument(s), got {len(target.args)}", head.span)
        return
    names: list[str] = []
    for a in target.args:
        if not isinstance(a, S.Name) or a.id in th.constants:
            ck.err("E301", "the arguments on the left of a successor state axiom must be distinct variables", a.span)
            return
        names.append(a.id)
    if value_name is not None:
        names.append(value_name)
    if len(set(names)) != len(names) or item.action_var in names:
        ck.err("E301", "the variables on the left of a successor state axiom must be distinct", head.span)
        return
    av = C.VarInfo(item.action_var, C.ACTION, item.span)
    sorts = list(f.params) + ([f.result] if f.result is not None else [])
    hv = tuple(C.VarInfo(n, s, item.span, in_sort_only=False) for n, s in zip(names, sorts))
    bound = {item.action_var: av, **{v.name: v for v in hv}}
    scope = _axiom_scope(ck, th, bound)
    body, t = ck.expr(item.body, scope, th, Ctx(f"the successor state axiom of {f.name}"))
    ck._want_bool(t, item.body)
    left = f"[{item.action_var}] {f.name}({', '.join(names[: f.arity])})"
    outer = _report_free(ck, scope, th, f"the successor state axiom of {f.name}", left)
    body, outer = _close(ck, body, outer)
    th.ssas[f.name] = C.SSA(f, av, hv, body, outer, item.span)


def _likelihood_eq(
    ck: Checker,
    item: S.LikelihoodEquation,
    action: S.App,
    value: S.Expr,
    th: C.TheoryDef,
    first: dict[str, S.Span | None],
) -> None:
    act = th.actions.get(action.name)
    if act is None:
        ck.err("E200", f"unknown action '{action.name}'", action.name_span, hint=_did_you_mean(action.name, th.actions))
        return
    if act.name in th.likelihood_eqs:
        ck.err(
            "E300",
            f"a second likelihood equation for {act.name}",
            item.span,
            notes=(f"the first is at {th.likelihood_eqs[act.name].span}",),
        )
        return
    if len(action.args) != len(act.params):
        ck.err(
            "E205",
            f"the action {act.name} takes {len(act.params)} argument(s), got {len(action.args)}",
            action.span,
            notes=(f"declared as  {act.signature()}",),
        )
        return
    names = []
    for a in action.args:
        if not isinstance(a, S.Name) or a.id in th.constants:
            ck.err("E301", "the arguments of l(...) must be distinct variables", a.span)
            return
        names.append(a.id)
    if len(set(names)) != len(names):
        ck.err("E301", "the arguments of l(...) must be distinct variables", action.span)
        return
    vs = tuple(C.VarInfo(n, p.sort, item.span, in_sort_only=False) for n, p in zip(names, act.params))
    scope = Scope({v.name: v for v in vs})
    val, t = ck.expr(value, scope, th, Ctx(f"the likelihood of {act.name}"))
    ck._want_num(t, value, "a likelihood")
    th.likelihood_eqs[act.name] = C.LikelihoodEq(act, vs, val, item.span)


def _initial(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    inits = [i for i in tree.items if isinstance(i, S.Initially)]
    if not inits:
        ck.err(
            "E305",
            "the theory says nothing about the initial state",
            SOURCES.end(tree.path),
            hint="add  initially <formula>;  (for a known state) or  initially uniform { ... };",
        )
        return
    for extra in inits[1:]:
        ck.err(
            "E300",
            "a second 'initially'",
            extra.span,
            notes=(f"the first is at {inits[0].span}",),
            hint="list alternatives in one  initially uniform { ... }  or  initially { w: ..., ... }",
        )
    init = inits[0]
    alts = []
    for alt in init.alternatives:
        gens: list[tuple[C.VarInfo, tuple[C.Value, ...]]] = []
        vars_: dict[str, C.VarInfo] = {}
        for g in alt.generators:
            dom = _sort_body(ck, g.var, g.domain, th)
            if dom is None:
                continue
            v = C.VarInfo(g.var, dom, g.span)
            vars_[g.var] = v
            gens.append((v, dom.values))
        scope = Scope(vars_)
        f, t = ck.expr(alt.formula, scope, th, Ctx("the initial state"))
        ck._want_bool(t, alt.formula)
        w = None
        if alt.weight is not None:
            w, tw = ck.expr(alt.weight, scope, th, Ctx("an initial weight", fluents=False))
            ck._want_num(tw, alt.weight, "a weight")
        facts, defs = _closed_world_parts(ck.path, alt.formula, scope, th)
        alts.append(C.InitialAlternative(f, w, tuple(gens), facts, defs, alt.span))
    th.initial_kind = init.kind
    th.initial = tuple(alts)


def _conjuncts(e: S.Expr) -> Iterator[S.Expr]:
    if isinstance(e, S.And):
        for p in e.parts:
            yield from _conjuncts(p)
    else:
        yield e


def _closed_world_parts(
    path: str, formula: S.Expr, scope: Scope, th: C.TheoryDef
) -> tuple[tuple[C.Atom, ...], tuple[tuple[C.FluentSig, tuple[C.VarInfo, ...], C.Expr], ...]]:
    """The conjuncts of an initial formula that say which atoms are true: ground atoms, and
    definitions  forall x (F(x) <-> psi).  (Errors in them were reported on the whole formula.)"""
    quiet = Checker(path)
    facts: list[C.Atom] = []
    defs: list[tuple[C.FluentSig, tuple[C.VarInfo, ...], C.Expr]] = []
    ctx = Ctx("the initial state")
    for c in _conjuncts(formula):
        if isinstance(c, S.Quant) and c.kind == "forall" and isinstance(c.body, S.Iff):
            for head, psi in ((c.body.left, c.body.right), (c.body.right, c.body.left)):
                if not (isinstance(head, S.App) and head.name in th.fluents):
                    continue
                f = th.fluents[head.name]
                names = [a.id if isinstance(a, S.Name) else None for a in head.args]
                if (
                    f.functional
                    or len(names) != f.arity
                    or sorted(filter(None, names)) != sorted(v.name for v in c.vars)
                    or None in names
                ):
                    continue
                vs = tuple(C.VarInfo(n, s) for n, s in zip(names, f.params))  # type: ignore[arg-type]
                body, _ = quiet.expr(psi, scope.child({v.name: v for v in vs}), th, ctx)
                defs.append((f, vs, body))
                break
            continue
        target: S.Expr = c
        value: S.Expr | None = None
        if isinstance(c, S.Compare) and c.op == "=":
            target, value = c.left, c.right
        if isinstance(target, S.Name):
            target = S.App(target.id, (), span=target.span)
        if isinstance(target, S.App) and target.name in th.fluents:
            f = th.fluents[target.name]
            if f.functional != (value is not None) or len(target.args) != f.arity:
                continue
            args = tuple(quiet.expr(a, scope, th, ctx)[0] for a in target.args)
            if value is not None:
                args += (quiet.expr(value, scope, th, ctx)[0],)
            facts.append(C.Atom(f, args, c.span))
    return tuple(facts), tuple(defs)


def _lint_theory(ck: Checker, th: C.TheoryDef) -> None:
    for f in th.fluents.values():
        if f.name not in th.ssas and f.name not in th.ssa_attempts:
            ck.warn("W213", f"the fluent {f.name} has no successor state axiom: no action changes it", f.span)
    if th.has_nature and th.likelihood is None and not th.likelihood_eqs:
        act = next(a for a in th.actions.values() if a.nature_params)
        ck.err(
            "E302",
            f"the action {act.name} has nature's parameters but the theory gives no likelihoods",
            act.span,
            hint="add  l(a, u) <-> ...  or  l(A(x, y)) = ...",
        )


def oi_is_identity(th: C.TheoryDef) -> bool:
    """No oi axiom, or the axiom  oi(a, a') <-> a = a'."""
    ax = th.oi
    if ax is None:
        return True
    body = ax.body
    return (
        isinstance(body, C.Cmp)
        and body.op == "="
        and not ax.outer
        and {getattr(body.left, "var", None), getattr(body.right, "var", None)} == {ax.action_var, ax.value_var}
    )


def theory_is_deterministic(th: C.TheoryDef) -> bool:
    """No nature's parameters, oi the identity, one initial world: there, knowledge is truth."""
    if th.has_nature or not oi_is_identity(th):
        return False
    if th.initial_kind == "known":
        return True
    return len(th.initial) == 1 and not th.initial[0].generators


# ---------------------------------------------------------------- programs


def check_program(
    tree: S.ProgramFile, th: C.TheoryDef, mapping: C.MappingDef | None = None
) -> tuple[C.ProgramDef | None, list[Diagnostic]]:
    """Check a .golog file against its theory (for a high-level program: the mapping's high theory)."""
    ck = Checker(tree.path)
    deterministic = theory_is_deterministic(th)
    procs = _declare_procs(ck, tree.procs, th)
    ctx = Ctx("the main program", subjective=True, objective_ok=deterministic)
    for pd in tree.procs:
        proc = procs.get(pd.name)
        if proc is None or proc.body is not None:
            continue
        scope = Scope({v.name: v for v in proc.params})
        proc.body = ck.program(
            pd.body, scope, th, procs, Ctx(f"the procedure {pd.name}", subjective=True, objective_ok=deterministic)
        )
    if tree.main is None:
        ck.err(
            "E403",
            "the file has no main program",
            SOURCES.end(tree.path),
            hint="write the program after the procedures, e.g.  sonar(); approach(2)",
        )
        main: C.Prog = C.PNil()
    else:
        main = ck.program(tree.main, Scope(), th, procs, ctx)
    ck.settle_sorts(th)
    if ck.failed:
        return None, ck.diags
    return C.ProgramDef(tree.path, th, procs, main, mapping, tree), ck.diags


def _declare_procs(ck: Checker, decls: tuple[S.ProcDecl, ...], th: C.TheoryDef) -> dict[str, C.ProcDef]:
    procs: dict[str, C.ProcDef] = {}
    for pd in decls:
        if pd.name in procs:
            _declared_twice(ck, "the procedure", pd.name, pd.span, procs[pd.name].span)
            continue
        if pd.name in th.actions or pd.name in th.fluents:
            what = "an action" if pd.name in th.actions else "a fluent"
            ck.err("E201", f"the procedure {pd.name} has the name of {what} of the theory", pd.span)
            continue
        params = tuple(ck.new_var(v, th, need_finite=False, what="parameter") for v in pd.params)
        if len({p.name for p in params}) != len(params):
            ck.err("E201", f"a parameter of {pd.name} is named twice", pd.span)
        procs[pd.name] = C.ProcDef(pd.name, params, None, pd.span)
    return procs


# ---------------------------------------------------------------- mappings


def check_mapping(
    tree: S.MappingFile, high: C.TheoryDef, low: C.TheoryDef
) -> tuple[C.MappingDef | None, list[Diagnostic]]:
    """Check a .map file: every high-level fluent and action mapped, with matching parameters."""
    ck = Checker(tree.path)
    if not theory_is_deterministic(high):
        where = next((d.span for d in tree.directives if d.kind == "high"), _end_span(tree))
        ck.err(
            "E504",
            f"the high-level theory {high.path} must be deterministic: no nature's parameters, oi the "
            "identity, one initial world",
            where,
        )
    fluents: dict[str, C.FluentMapEntry] = {}
    actions: dict[str, C.ActionMapEntry] = {}
    attempted: set[str] = set()  # mapped, but wrongly (reported already)
    low_det = theory_is_deterministic(low)
    for fm in tree.fluents:
        hf = high.fluents.get(fm.name)
        if hf is None:
            what = "an action" if fm.name in high.actions else "not a fluent of the high-level theory"
            ck.err("E503", f"'{fm.name}' is {what}", fm.span, hint=_did_you_mean(fm.name, high.fluents))
            continue
        if fm.name in fluents:
            ck.err(
                "E201",
                f"the fluent {fm.name} is mapped twice",
                fm.span,
                notes=(f"first mapped at {fluents[fm.name].span}",),
            )
            continue
        want = hf.arity + (1 if hf.functional else 0)
        if len(fm.params) != want:
            ck.err(
                "E502",
                f"the high-level fluent {fm.name} has {want} parameter(s), the mapping gives {len(fm.params)}",
                fm.span,
            )
            attempted.add(fm.name)
            continue
        sorts = list(hf.params) + ([hf.result] if hf.result is not None else [])
        params = tuple(C.VarInfo(p.name, s, p.span) for p, s in zip(fm.params, sorts))
        for p, s in zip(fm.params, sorts):
            if p.sort is not None and p.sort != s.name:
                ck.err("E502", f"the parameter {p.name} of {fm.name} is of sort {s.name}, not {p.sort}", p.span)
        scope = Scope({p.name: p for p in params})
        f, t = ck.expr(fm.formula, scope, _merged(high, low), Ctx(f"the mapping of {fm.name}"))
        ck._want_bool(t, fm.formula)
        fluents[fm.name] = C.FluentMapEntry(hf, params, f, fm.span)
    for am in tree.actions:
        ha = high.actions.get(am.name)
        if ha is None:
            what = "a fluent" if am.name in high.fluents else "not an action of the high-level theory"
            ck.err("E503", f"'{am.name}' is {what}", am.span, hint=_did_you_mean(am.name, high.actions))
            continue
        if am.name in actions:
            ck.err(
                "E201",
                f"the action {am.name} is mapped twice",
                am.span,
                notes=(f"first mapped at {actions[am.name].span}",),
            )
            continue
        if len(am.params) != len(ha.params):
            ck.err(
                "E502",
                f"the high-level action {am.name} has {len(ha.params)} parameter(s), the mapping gives "
                f"{len(am.params)}",
                am.span,
                notes=(f"declared as  {ha.signature()}",),
            )
            attempted.add(am.name)
            continue
        params = tuple(C.VarInfo(p.name, hp.sort, p.span) for p, hp in zip(am.params, ha.params))
        scope = Scope({p.name: p for p in params})
        prog = ck.program(
            am.program,
            scope,
            _merged(high, low),
            {},
            Ctx(f"the mapping of {am.name}", subjective=True, objective_ok=low_det),
        )
        actions[am.name] = C.ActionMapEntry(ha, params, prog, am.span)
    for name, hf in high.fluents.items():
        if name not in fluents and name not in attempted:
            ck.err(
                "E500",
                f"the high-level fluent {name} is not mapped",
                SOURCES.end(tree.path),
                hint=f"add  fluent {name}({', '.join('x' + str(i + 1) for i in range(hf.arity))}) |-> <formula>;",
            )
    for name in high.actions:
        if name not in actions and name not in attempted:
            ck.err(
                "E501",
                f"the high-level action {name} is not mapped",
                SOURCES.end(tree.path),
                hint=f"add  action {name}(...) |-> <program>",
            )
    ck.settle_sorts(low)
    if ck.failed:
        return None, ck.diags
    return C.MappingDef(tree.path, high, low, fluents, actions), ck.diags


def _end_span(tree: S.MappingFile) -> S.Span:
    return S.Span(tree.path, 1, 1, 1, 2)


def _merged(high: C.TheoryDef, low: C.TheoryDef) -> C.TheoryDef:
    """The low-level theory, with the high-level constants also known (a mapping's parameters take
    high-level values such as 'near')."""
    m = C.TheoryDef(low.path, dict(low.sorts), dict(low.constants), low.fluents, low.actions, low.defs)
    for k, v in high.constants.items():
        m.constants.setdefault(k, v)
    for k, v in high.sorts.items():
        m.sorts.setdefault(k, v)
    return m


# ---------------------------------------------------------------- traces


def check_trace(
    tree: S.TraceFile, th: C.TheoryDef
) -> tuple[list[tuple[C.ActionSig, tuple[C.Value, ...]]], list[Diagnostic]]:
    """Resolve a trace's actions against a theory: names, arities (nature's arguments included) and sorts."""
    ck = Checker(tree.path)
    out: list[tuple[C.ActionSig, tuple[C.Value, ...]]] = []
    for i, a in enumerate(tree.actions):
        act = th.actions.get(a.name)
        if act is None:
            ck.err("E600", f"step {i}: unknown action '{a.name}'", a.span, hint=_did_you_mean(a.name, th.actions))
            continue
        if len(a.args) != len(act.params):
            hint = None
            if len(a.args) == len(act.agent_params) and act.nature_params:
                hint = "a trace gives nature's arguments too: " + act.signature()
            ck.err(
                "E601",
                f"step {i}: {a.name} takes {len(act.params)} argument(s), got {len(a.args)}",
                a.span,
                hint=hint,
                notes=(f"declared as  {act.signature()}",),
            )
            continue
        ok = True
        for j, (v, p) in enumerate(zip(a.args, act.params)):
            if v not in p.sort:
                ck.err(
                    "E602",
                    f"step {i}: {C.format_value(v)} is not a value of {p.sort.describe()} "
                    f"(argument {j + 1} of {a.name})",
                    a.span,
                )
                ok = False
        if ok:
            out.append((act, tuple(a.args)))
    return out, ck.diags


def walk_programs(p: C.Prog) -> Iterator[C.Prog]:
    yield p
    match p:
        case C.PSeq(parts) | C.PChoice(parts):
            for q in parts:
                yield from walk_programs(q)
        case C.PStar(body) | C.PPi(_, body) | C.PWhile(_, body):
            yield from walk_programs(body)
        case C.PIf(branches, otherwise):
            for _, q in branches:
                yield from walk_programs(q)
            if otherwise is not None:
                yield from walk_programs(otherwise)
