"""Syntax trees of dsctl's languages: immutable nodes with source positions kept out of equality."""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import TypeVar, Union, dataclass_transform


@dataclass(frozen=True, slots=True)
class Span:
    """A region of a source file: 1-based line and column of its start and end (end exclusive)."""

    path: str
    line: int
    column: int
    end_line: int
    end_column: int
    start: int = 0
    end: int = 0

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"


def _span() -> Span | None:
    return field(default=None, compare=False, repr=False)


_T = TypeVar("_T")


@dataclass_transform(frozen_default=True, field_specifiers=(field,))
def node(cls: type[_T]) -> type[_T]:
    """Syntax nodes: immutable, slotted, compared by structure (spans excluded)."""
    return dataclass(frozen=True, slots=True)(cls)


class Node:
    """Base of every syntax node; each has a ``span`` that equality ignores."""

    __slots__ = ()
    span: Span | None


# ---------------------------------------------------------------- expressions (terms and formulas)


@node
class Name(Node):
    """An identifier: a variable, an enumeration constant, or a 0-ary fluent, action or definition."""

    id: str
    span: Span | None = _span()


@node
class Num(Node):
    """A number literal; ``text`` keeps how it was written (``.8``) for printing."""

    value: int | Fraction
    text: str = field(default="", compare=False)
    span: Span | None = _span()


@node
class Bool(Node):
    value: bool
    span: Span | None = _span()


@node
class App(Node):
    """An application ``f(t1, ..., tn)``: a fluent atom, an action term, or a definition call.

    ``Know``, ``B`` and ``E`` are applications too; the checker gives them their meaning.
    """

    name: str
    args: tuple[Expr, ...]
    span: Span | None = _span()
    name_span: Span | None = _span()


@node
class Neg(Node):
    """Arithmetic negation ``-t``."""

    arg: Expr
    span: Span | None = _span()


@node
class BinOp(Node):
    """Arithmetic ``t1 op t2`` with op one of ``+ - * /``."""

    op: str
    left: Expr
    right: Expr
    span: Span | None = _span()


@node
class Compare(Node):
    """A comparison ``t1 op t2`` with op one of ``= != < <= > >=``."""

    op: str
    left: Expr
    right: Expr
    span: Span | None = _span()


@node
class Not(Node):
    arg: Expr
    span: Span | None = _span()


@node
class And(Node):
    parts: tuple[Expr, ...]
    span: Span | None = _span()


@node
class Or(Node):
    parts: tuple[Expr, ...]
    span: Span | None = _span()


@node
class Implies(Node):
    left: Expr
    right: Expr
    span: Span | None = _span()


@node
class Iff(Node):
    left: Expr
    right: Expr
    span: Span | None = _span()


@node
class VarDecl(Node):
    """A bound variable, optionally with its sort: ``x`` or ``x: Dist``."""

    name: str
    sort: str | None = None
    span: Span | None = _span()


@node
class Quant(Node):
    """``exists``/``forall`` over one or more variables."""

    kind: str  # "exists" | "forall"
    vars: tuple[VarDecl, ...]
    body: Expr
    span: Span | None = _span()


@node
class Cond(Node):
    """A conditional term ``if c1 then t1 elif c2 then t2 else t3``."""

    branches: tuple[tuple[Expr, Expr], ...]
    otherwise: Expr
    span: Span | None = _span()


Expr = Union[Name, Num, Bool, App, Neg, BinOp, Compare, Not, And, Or, Implies, Iff, Quant, Cond]


# ---------------------------------------------------------------- programs


@node
class Nil(Node):
    span: Span | None = _span()


@node
class Test(Node):
    cond: Expr
    span: Span | None = _span()


@node
class Call(Node):
    """A primitive action (nature's arguments left out) or a procedure call."""

    name: str
    args: tuple[Expr, ...]
    span: Span | None = _span()
    name_span: Span | None = _span()


@node
class Seq(Node):
    parts: tuple[Program, ...]
    span: Span | None = _span()


@node
class Choice(Node):
    parts: tuple[Program, ...]
    span: Span | None = _span()


@node
class Star(Node):
    body: Program
    span: Span | None = _span()


@node
class Pi(Node):
    """Nondeterministic choice of argument ``pi x: Sort. body``."""

    vars: tuple[VarDecl, ...]
    body: Program
    span: Span | None = _span()


@node
class If(Node):
    branches: tuple[tuple[Expr, Program], ...]
    otherwise: Program | None
    span: Span | None = _span()


@node
class While(Node):
    cond: Expr
    body: Program
    span: Span | None = _span()


Program = Union[Nil, Test, Call, Seq, Choice, Star, Pi, If, While]


# ---------------------------------------------------------------- theories (.bat)


@node
class RangeSort(Node):
    lo: int
    hi: int
    span: Span | None = _span()


@node
class EnumSort(Node):
    values: tuple[str | int, ...]
    span: Span | None = _span()


@node
class AliasSort(Node):
    target: str
    span: Span | None = _span()


SortBody = Union[RangeSort, EnumSort, AliasSort]


@node
class SortDecl(Node):
    name: str
    body: SortBody
    span: Span | None = _span()


@node
class Param(Node):
    """A declared parameter: its sort, optionally a name, and whether nature chooses it."""

    sort: str
    name: str | None = None
    nature: bool = False
    span: Span | None = _span()


@node
class FluentDecl(Node):
    """A relational fluent ``F(S1, ..., Sn)``, or a functional one ``f(S1, ...): S``."""

    name: str
    params: tuple[Param, ...]
    result: str | None = None
    span: Span | None = _span()


@node
class ActionDecl(Node):
    name: str
    params: tuple[Param, ...]
    span: Span | None = _span()


@node
class DefDecl(Node):
    """A rigid definition ``def f(x1, ..., xn) := t`` (the paper's Θ)."""

    name: str
    params: tuple[str, ...]
    body: Expr
    span: Span | None = _span()


@node
class SuccessorStateAxiom(Node):
    """``[a] F(x) <-> gamma``, or ``[a] f(x) = y <-> gamma`` for a functional fluent."""

    action_var: str
    head: Expr
    body: Expr
    span: Span | None = _span()


@node
class PreconditionAxiom(Node):
    """``Poss(a) <-> pi``."""

    action_var: str
    body: Expr
    span: Span | None = _span()


@node
class LikelihoodAxiom(Node):
    """``l(a, u) <-> lambda``."""

    action_var: str
    value_var: str
    body: Expr
    span: Span | None = _span()


@node
class LikelihoodEquation(Node):
    """The functional form ``l(A(x1, ..., xn)) = t`` for one action."""

    action: App
    value: Expr
    span: Span | None = _span()


@node
class OIAxiom(Node):
    """``oi(a, a') <-> chi``."""

    action_var: str
    other_var: str
    body: Expr
    span: Span | None = _span()


@node
class Generator(Node):
    """``for x in 2..4`` in an initial alternative."""

    var: str
    domain: SortBody
    span: Span | None = _span()


@node
class Alternative(Node):
    """One alternative initial world (or a family of them, with generators) and its weight."""

    formula: Expr
    weight: Expr | None = None
    generators: tuple[Generator, ...] = ()
    span: Span | None = _span()


@node
class Initially(Node):
    """The initial belief: ``known`` (one world), ``uniform`` or ``weighted`` alternatives."""

    kind: str  # "known" | "uniform" | "weighted"
    alternatives: tuple[Alternative, ...]
    span: Span | None = _span()


@node
class BadAxiom(Node):
    """A top-level formula that is not of any axiom's form (reported by the checker)."""

    expr: Expr
    span: Span | None = _span()


TheoryItem = Union[
    SortDecl,
    FluentDecl,
    ActionDecl,
    DefDecl,
    SuccessorStateAxiom,
    PreconditionAxiom,
    LikelihoodAxiom,
    LikelihoodEquation,
    OIAxiom,
    Initially,
    BadAxiom,
]


@node
class TheoryFile(Node):
    path: str
    items: tuple[TheoryItem, ...]
    span: Span | None = _span()


# ---------------------------------------------------------------- programs (.golog) and mappings (.map)


@node
class Directive(Node):
    """``theory "x.bat";``, ``mapping "x.map";``, ``high "x.bat";`` or ``low "x.bat";``."""

    kind: str
    target: str
    span: Span | None = _span()


@node
class ProcDecl(Node):
    name: str
    params: tuple[VarDecl, ...]
    body: Program
    span: Span | None = _span()


@node
class ProgramFile(Node):
    path: str
    directives: tuple[Directive, ...]
    procs: tuple[ProcDecl, ...]
    main: Program | None
    span: Span | None = _span()


@node
class FluentMapping(Node):
    name: str
    params: tuple[VarDecl, ...]
    formula: Expr
    span: Span | None = _span()


@node
class ActionMapping(Node):
    name: str
    params: tuple[VarDecl, ...]
    program: Program
    span: Span | None = _span()


@node
class MappingFile(Node):
    path: str
    directives: tuple[Directive, ...]
    fluents: tuple[FluentMapping, ...]
    actions: tuple[ActionMapping, ...]
    span: Span | None = _span()


# ---------------------------------------------------------------- traces


@node
class TraceAction(Node):
    """A ground action with all its arguments, nature's included: ``move(-1, 0)``."""

    name: str
    args: tuple[int | Fraction | str, ...]
    span: Span | None = _span()


@node
class TraceFile(Node):
    path: str
    actions: tuple[TraceAction, ...]
    span: Span | None = _span()


SourceFile = Union[TheoryFile, ProgramFile, MappingFile, TraceFile]
