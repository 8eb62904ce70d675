"""Sorts while checking: the types of terms, constraints on variables, and inference of the sorts left open."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final, Literal, Union

from ... import core as C
from ...diagnostics import Diagnostic, error, warning
from ...sources import SourceMap
from .. import syntax as S
from .scope import did_you_mean

# ---------------------------------------------------------------- types used while checking

BOOL: Final = "bool"
NUM: Final = "num"
ACT: Final = "action"
ANY: Final = "any"


@dataclass(frozen=True)
class EnumT:
    sort: C.Sort


@dataclass(frozen=True)
class VarT:
    var: C.VarInfo


Type = Union[Literal["bool", "num", "action", "any"], EnumT, VarT]
"""The type of a term while checking: a truth value, a number, an action, anything (not known yet),
a value of an enumerated sort, or whatever sort a variable turns out to have."""


def type_name(t: Type | str) -> str:
    if isinstance(t, EnumT):
        return t.sort.name
    if isinstance(t, VarT):
        return t.var.sort.name if t.var.sort else "a value"
    return {BOOL: "a truth value", NUM: "a number", ACT: "an action", ANY: "a value"}.get(str(t), str(t))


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


class SortChecker:
    """Collects diagnostics; one instance per file."""

    def __init__(self, path: str, free_vars: str = "forall", sources: SourceMap | None = None):
        self.path = path
        self.sources = sources if sources is not None else SourceMap()  # where spans at the end of a file are found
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
                self.err("E202", f"unknown sort '{sort_name}'", span, hint=did_you_mean(sort_name, theory.sorts))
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


def want_of(t: Type) -> object:
    if isinstance(t, EnumT):
        return t.sort
    return t


def sort_type(s: C.Sort) -> Type:
    if s.kind == "enum":
        return EnumT(s)
    if s.kind == "bool":
        return BOOL
    return NUM


def common_type(types: list[Type]) -> Type:
    concrete = [t for t in types if t not in (ANY,) and not isinstance(t, VarT)]
    return concrete[0] if concrete else ANY
