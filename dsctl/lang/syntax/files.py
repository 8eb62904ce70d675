"""Whole files: theories, programs (with their directives and procedures), mappings and traces."""

from __future__ import annotations

from typing import Union

from ...numbers import Rational
from .base import Node, Span, node, span_field
from .expr import Expr, VarDecl
from .program import Program
from .theory import TheoryFile


@node
class Directive(Node):
    """``theory "x.bat";``, ``mapping "x.map";``, ``high "x.bat";`` or ``low "x.bat";``."""

    kind: str
    target: str
    span: Span | None = span_field()


@node
class ProcDecl(Node):
    name: str
    params: tuple[VarDecl, ...]
    body: Program
    span: Span | None = span_field()


@node
class ProgramFile(Node):
    path: str
    directives: tuple[Directive, ...]
    procs: tuple[ProcDecl, ...]
    main: Program | None
    span: Span | None = span_field()


@node
class FluentMapping(Node):
    name: str
    params: tuple[VarDecl, ...]
    formula: Expr
    span: Span | None = span_field()


@node
class ActionMapping(Node):
    name: str
    params: tuple[VarDecl, ...]
    program: Program
    span: Span | None = span_field()


@node
class MappingFile(Node):
    path: str
    directives: tuple[Directive, ...]
    fluents: tuple[FluentMapping, ...]
    actions: tuple[ActionMapping, ...]
    span: Span | None = span_field()


# ---------------------------------------------------------------- traces


@node
class TraceAction(Node):
    """A ground action with all its arguments, nature's included: ``move(-1, 0)``."""

    name: str
    args: tuple[int | Rational | str, ...]
    span: Span | None = span_field()


@node
class TraceFile(Node):
    path: str
    actions: tuple[TraceAction, ...]
    span: Span | None = span_field()


SourceFile = Union[TheoryFile, ProgramFile, MappingFile, TraceFile]
