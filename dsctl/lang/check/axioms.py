"""The axioms of a theory: preconditions, successor state axioms, likelihoods and observations."""

from __future__ import annotations

from ... import core as C
from .. import syntax as S
from .checker import Checker
from .scope import Ctx, Scope, did_you_mean, suggest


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


def check_axioms(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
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
        hint = did_you_mean(target.name, th.fluents)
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
        ck.err("E200", f"unknown action '{action.name}'", action.name_span, hint=did_you_mean(action.name, th.actions))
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
