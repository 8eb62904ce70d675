"""Checking a .bat file: sorts and symbols declared, definitions, axioms, the initial state, and lints."""

from __future__ import annotations

from ... import core as C
from ...diagnostics import Diagnostic
from ...sources import SourceMap
from .. import syntax as S
from .axioms import check_axioms
from .checker import Checker
from .declare import declare_sorts, declare_symbols
from .initial import check_initial
from .scope import Ctx, Scope


def check_theory(
    tree: S.TheoryFile, free_vars: str = "forall", sources: SourceMap | None = None
) -> tuple[C.TheoryDef, list[Diagnostic]]:
    """Check a .bat file; the definition is usable only if no diagnostic is an error.

    ``free_vars`` says how to read a variable free on the right of an axiom but not on its left:
    ``forall`` (the paper's footnote: quantified universally around the whole axiom) or ``exists``
    (quantified existentially on the right, as such axioms are usually meant)."""
    ck = Checker(tree.path, free_vars, sources)
    th = C.TheoryDef(tree.path)
    declare_sorts(ck, tree, th)
    declare_symbols(ck, tree, th)
    _define_bodies(ck, tree, th)
    check_axioms(ck, tree, th)
    check_initial(ck, tree, th)
    ck.settle_sorts(th)
    _lint_theory(ck, th)
    return th, ck.diags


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
