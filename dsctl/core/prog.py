"""Resolved programs: primitive actions and procedure calls told apart, variables bound."""

from __future__ import annotations

from dataclasses import field
from typing import TYPE_CHECKING, Union

from ..span import Span
from .expr import Expr, core
from .symbols import ActionSig, VarInfo

if TYPE_CHECKING:
    from .defs import ProcDef


@core
class PNil:
    span: Span | None = field(default=None, repr=False)


@core
class PTest:
    cond: Expr
    span: Span | None = field(default=None, repr=False)


@core
class PAction:
    """A primitive action as the agent does it: the agent's arguments; nature fills in the rest."""

    action: ActionSig
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class PCall:
    proc: ProcDef
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class PSeq:
    parts: tuple[Prog, ...]
    span: Span | None = field(default=None, repr=False)


@core
class PChoice:
    parts: tuple[Prog, ...]
    span: Span | None = field(default=None, repr=False)


@core
class PStar:
    body: Prog
    span: Span | None = field(default=None, repr=False)


@core
class PPi:
    vars: tuple[VarInfo, ...]
    body: Prog
    span: Span | None = field(default=None, repr=False)


@core
class PIf:
    branches: tuple[tuple[Expr, Prog], ...]
    otherwise: Prog | None
    span: Span | None = field(default=None, repr=False)


@core
class PWhile:
    cond: Expr
    body: Prog
    span: Span | None = field(default=None, repr=False)


Prog = Union[PNil, PTest, PAction, PCall, PSeq, PChoice, PStar, PPi, PIf, PWhile]
