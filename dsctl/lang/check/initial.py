"""The initial state of a theory: its alternatives, weights and generators, read under the closed-world assumption."""

from __future__ import annotations

from collections.abc import Iterator

from ... import core as C
from .. import syntax as S
from .checker import Checker
from .declare import sort_body
from .scope import Ctx, Scope


def check_initial(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    inits = [i for i in tree.items if isinstance(i, S.Initially)]
    if not inits:
        ck.err(
            "E305",
            "the theory says nothing about the initial state",
            ck.sources.end(tree.path),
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
            dom = sort_body(ck, g.var, g.domain, th)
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
