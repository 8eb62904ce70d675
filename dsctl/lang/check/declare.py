"""Declarations of a theory: its sorts and its symbols (constants, fluents, actions, definitions)."""

from __future__ import annotations

from typing import assert_never

from ... import core as C
from .. import syntax as S
from .checker import Checker
from .scope import RESERVED, did_you_mean


def declared_twice(ck: Checker, kind: str, name: str, span: S.Span | None, first: S.Span | None) -> None:
    ck.err("E201", f"{kind} '{name}' is declared twice", span, notes=(f"first declared at {first}",) if first else ())


def declare_sorts(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    spans: dict[str, S.Span | None] = {}
    decls = [i for i in tree.items if isinstance(i, S.SortDecl)]
    for d in decls:
        if d.name in th.sorts:
            declared_twice(ck, "the sort", d.name, d.span, spans.get(d.name))
            continue
        sort = sort_body(ck, d.name, d.body, th)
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


def sort_body(ck: Checker, name: str, body: S.SortBody, th: C.TheoryDef) -> C.Sort | None:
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
                ints = tuple(sorted(set(values)))
                return C.Sort(name, "int", ints, min(ints), max(ints))  # type: ignore[arg-type]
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
            ck.err("E202", f"unknown sort '{target}'", body.span, hint=did_you_mean(target, th.sorts))
            return None
    assert_never(body)


def _sort_ref(ck: Checker, name: str, span: S.Span | None, th: C.TheoryDef) -> C.Sort:
    s = th.sorts.get(name)
    if s is None:
        ck.err("E202", f"unknown sort '{name}'", span, hint=did_you_mean(name, th.sorts))
        return C.Sort(name, "unknown")  # reported once; uses of it are not checked further
    return s


def declare_symbols(ck: Checker, tree: S.TheoryFile, th: C.TheoryDef) -> None:
    first: dict[str, S.Span | None] = {}

    def claim(name: str, span: S.Span | None) -> bool:
        if name in RESERVED:
            ck.err("E201", f"'{name}' is a reserved name", span)
            return False
        if name in first or name in th.constants:
            declared_twice(ck, "the name", name, span, first.get(name))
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
