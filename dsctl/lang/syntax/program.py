"""Golog programs, as written in .golog files and in the action entries of .map files."""

from __future__ import annotations

from typing import Union

from .base import Node, Span, node, span_field
from .expr import Expr, VarDecl


@node
class Nil(Node):
    span: Span | None = span_field()


@node
class Test(Node):
    cond: Expr
    span: Span | None = span_field()


@node
class Call(Node):
    """A primitive action (nature's arguments left out) or a procedure call."""

    name: str
    args: tuple[Expr, ...]
    span: Span | None = span_field()
    name_span: Span | None = span_field()


@node
class Seq(Node):
    parts: tuple[Program, ...]
    span: Span | None = span_field()


@node
class Choice(Node):
    parts: tuple[Program, ...]
    span: Span | None = span_field()


@node
class Star(Node):
    body: Program
    span: Span | None = span_field()


@node
class Pi(Node):
    """Nondeterministic choice of argument ``pi x: Sort. body``."""

    vars: tuple[VarDecl, ...]
    body: Program
    span: Span | None = span_field()


@node
class If(Node):
    branches: tuple[tuple[Expr, Program], ...]
    otherwise: Program | None
    span: Span | None = span_field()


@node
class While(Node):
    cond: Expr
    body: Program
    span: Span | None = span_field()


Program = Union[Nil, Test, Call, Seq, Choice, Star, Pi, If, While]
