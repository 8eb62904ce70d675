"""Expressions: terms and formulas share one syntax (the checker tells a number from a truth value)."""

from __future__ import annotations

from dataclasses import field
from typing import Union

from ...numbers import Rational
from .base import Node, Span, node, span_field


@node
class Name(Node):
    """An identifier: a variable, an enumeration constant, or a 0-ary fluent, action or definition."""

    id: str
    span: Span | None = span_field()


@node
class Num(Node):
    """A number literal; ``text`` keeps how it was written (``.8``) for printing."""

    value: int | Rational
    text: str = field(default="", compare=False)
    span: Span | None = span_field()


@node
class Bool(Node):
    value: bool
    span: Span | None = span_field()


@node
class App(Node):
    """An application ``f(t1, ..., tn)``: a fluent atom, an action term, or a definition call.

    ``Know``, ``B`` and ``E`` are applications too; the checker gives them their meaning.
    """

    name: str
    args: tuple[Expr, ...]
    span: Span | None = span_field()
    name_span: Span | None = span_field()


@node
class Neg(Node):
    """Arithmetic negation ``-t``."""

    arg: Expr
    span: Span | None = span_field()


@node
class BinOp(Node):
    """Arithmetic ``t1 op t2`` with op one of ``+ - * /``."""

    op: str
    left: Expr
    right: Expr
    span: Span | None = span_field()


@node
class Compare(Node):
    """A comparison ``t1 op t2`` with op one of ``= != < <= > >=``."""

    op: str
    left: Expr
    right: Expr
    span: Span | None = span_field()


@node
class Not(Node):
    arg: Expr
    span: Span | None = span_field()


@node
class And(Node):
    parts: tuple[Expr, ...]
    span: Span | None = span_field()


@node
class Or(Node):
    parts: tuple[Expr, ...]
    span: Span | None = span_field()


@node
class Implies(Node):
    left: Expr
    right: Expr
    span: Span | None = span_field()


@node
class Iff(Node):
    left: Expr
    right: Expr
    span: Span | None = span_field()


@node
class VarDecl(Node):
    """A bound variable, optionally with its sort: ``x`` or ``x: Dist``."""

    name: str
    sort: str | None = None
    span: Span | None = span_field()


@node
class Quant(Node):
    """``exists``/``forall`` over one or more variables."""

    kind: str  # "exists" | "forall"
    vars: tuple[VarDecl, ...]
    body: Expr
    span: Span | None = span_field()


@node
class Cond(Node):
    """A conditional term ``if c1 then t1 elif c2 then t2 else t3``."""

    branches: tuple[tuple[Expr, Expr], ...]
    otherwise: Expr
    span: Span | None = span_field()


Expr = Union[Name, Num, Bool, App, Neg, BinOp, Compare, Not, And, Or, Implies, Iff, Quant, Cond]
