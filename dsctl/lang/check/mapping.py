"""Checking a .map file: every high-level fluent and action mapped to the low level."""

from __future__ import annotations

from ... import core as C
from ...diagnostics import Diagnostic
from ...sources import SourceMap
from .. import syntax as S
from .checker import Checker
from .scope import Ctx, Scope, did_you_mean
from .theory import (
    theory_is_deterministic,
)


def check_mapping(
    tree: S.MappingFile, high: C.TheoryDef, low: C.TheoryDef, sources: SourceMap | None = None
) -> tuple[C.MappingDef | None, list[Diagnostic]]:
    """Check a .map file: every high-level fluent and action mapped, with matching parameters."""
    ck = Checker(tree.path, sources=sources)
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
            ck.err("E503", f"'{fm.name}' is {what}", fm.span, hint=did_you_mean(fm.name, high.fluents))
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
            ck.err("E503", f"'{am.name}' is {what}", am.span, hint=did_you_mean(am.name, high.actions))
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
                ck.sources.end(tree.path),
                hint=f"add  fluent {name}({', '.join('x' + str(i + 1) for i in range(hf.arity))}) |-> <formula>;",
            )
    for name in high.actions:
        if name not in actions and name not in attempted:
            ck.err(
                "E501",
                f"the high-level action {name} is not mapped",
                ck.sources.end(tree.path),
                hint=f"add  action {name}(...) |-> <program>",
            )
    ck.settle_sorts(low)
    if ck.failed:
        return None, ck.diags
    return C.MappingDef(tree.path, high, low, fluents, actions, sources), ck.diags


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
