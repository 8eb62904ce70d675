"""Basic action theories (.bat): declarations, definitions, axioms and the initial belief."""

from __future__ import annotations

from typing import Union

from .base import Node, Span, node, span_field
from .expr import App, Expr


@node
class RangeSort(Node):
    lo: int
    hi: int
    span: Span | None = span_field()


@node
class EnumSort(Node):
    values: tuple[str | int, ...]
    span: Span | None = span_field()


@node
class AliasSort(Node):
    target: str
    span: Span | None = span_field()


SortBody = Union[RangeSort, EnumSort, AliasSort]


@node
class SortDecl(Node):
    name: str
    body: SortBody
    span: Span | None = span_field()


@node
class Param(Node):
    """A declared parameter: its sort, optionally a name, and whether nature chooses it."""

    sort: str
    name: str | None = None
    nature: bool = False
    span: Span | None = span_field()


@node
class FluentDecl(Node):
    """A relational fluent ``F(S1, ..., Sn)``, or a functional one ``f(S1, ...): S``."""

    name: str
    params: tuple[Param, ...]
    result: str | None = None
    span: Span | None = span_field()


@node
class ActionDecl(Node):
    name: str
    params: tuple[Param, ...]
    span: Span | None = span_field()


@node
class DefDecl(Node):
    """A rigid definition ``def f(x1, ..., xn) := t`` (the paper's Θ)."""

    name: str
    params: tuple[str, ...]
    body: Expr
    span: Span | None = span_field()


@node
class SuccessorStateAxiom(Node):
    """``[a] F(x) <-> gamma``, or ``[a] f(x) = y <-> gamma`` for a functional fluent."""

    action_var: str
    head: Expr
    body: Expr
    span: Span | None = span_field()


@node
class PreconditionAxiom(Node):
    """``Poss(a) <-> pi``."""

    action_var: str
    body: Expr
    span: Span | None = span_field()


@node
class LikelihoodAxiom(Node):
    """``l(a, u) <-> lambda``."""

    action_var: str
    value_var: str
    body: Expr
    span: Span | None = span_field()


@node
class LikelihoodEquation(Node):
    """The functional form ``l(A(x1, ..., xn)) = t`` for one action."""

    action: App
    value: Expr
    span: Span | None = span_field()


@node
class OIAxiom(Node):
    """``oi(a, a') <-> chi``."""

    action_var: str
    other_var: str
    body: Expr
    span: Span | None = span_field()


@node
class Generator(Node):
    """``for x in 2..4`` in an initial alternative."""

    var: str
    domain: SortBody
    span: Span | None = span_field()


@node
class Alternative(Node):
    """One alternative initial world (or a family of them, with generators) and its weight."""

    formula: Expr
    weight: Expr | None = None
    generators: tuple[Generator, ...] = ()
    span: Span | None = span_field()


@node
class Initially(Node):
    """The initial belief: ``known`` (one world), ``uniform`` or ``weighted`` alternatives."""

    kind: str  # "known" | "uniform" | "weighted"
    alternatives: tuple[Alternative, ...]
    span: Span | None = span_field()


@node
class BadAxiom(Node):
    """A top-level formula that is not of any axiom's form (reported by the checker)."""

    expr: Expr
    span: Span | None = span_field()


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
    span: Span | None = span_field()
