"""The checker of one file: programs resolved on top of the terms and formulas."""

from __future__ import annotations

from typing import assert_never

from ... import core as C
from .. import syntax as S
from .resolve import Resolver
from .scope import Ctx, Scope, did_you_mean


class Checker(Resolver):
    """Collects diagnostics; one instance per file."""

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
        assert_never(p)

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
                "E401", f"unknown {what} '{name}'", span, hint=did_you_mean(name, cands), context=(f"in {ctx.what}",)
            )
        return C.PNil(p.span)

    def condition_term(self, a: S.Expr, scope: Scope, th: C.TheoryDef, ctx: Ctx) -> C.Expr:
        return self.expr(a, scope, th, ctx)[0]

    def _link_param(self, c: C.Expr, param: C.VarInfo, a: S.Expr) -> None:
        if isinstance(c, C.Var):
            self._cons.union(c.var, param)
