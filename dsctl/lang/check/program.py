"""Checking a .golog file: procedures and the main program against a theory."""

from __future__ import annotations

from ... import core as C
from ...diagnostics import Diagnostic
from ...sources import SourceMap
from .. import syntax as S
from .checker import Checker
from .declare import declared_twice
from .scope import Ctx, Scope
from .theory import theory_is_deterministic


def check_program(
    tree: S.ProgramFile, th: C.TheoryDef, mapping: C.MappingDef | None = None, sources: SourceMap | None = None
) -> tuple[C.ProgramDef | None, list[Diagnostic]]:
    """Check a .golog file against its theory (for a high-level program: the mapping's high theory)."""
    ck = Checker(tree.path, sources=sources)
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
            ck.sources.end(tree.path),
            hint="write the program after the procedures, e.g.  sonar(); approach(2)",
        )
        main: C.Prog = C.PNil()
    else:
        main = ck.program(tree.main, Scope(), th, procs, ctx)
    ck.settle_sorts(th)
    if ck.failed:
        return None, ck.diags
    return C.ProgramDef(tree.path, th, procs, main, mapping, tree, sources), ck.diags


def _declare_procs(ck: Checker, decls: tuple[S.ProcDecl, ...], th: C.TheoryDef) -> dict[str, C.ProcDef]:
    procs: dict[str, C.ProcDef] = {}
    for pd in decls:
        if pd.name in procs:
            declared_twice(ck, "the procedure", pd.name, pd.span, procs[pd.name].span)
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
