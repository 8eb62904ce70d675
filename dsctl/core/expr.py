"""Resolved terms and formulas; nodes compare by identity, so that they serve as cheap cache keys."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypeVar, Union, dataclass_transform

from ..lang.syntax import Span
from .symbols import ActionSig, Definition, FluentSig, VarInfo
from .values import Value

if TYPE_CHECKING:
    from .defs import FluentMapEntry

_T = TypeVar("_T")


# ---------------------------------------------------------------- expressions


@dataclass_transform(frozen_default=True, field_specifiers=(field,))
def core(cls: type[_T]) -> type[_T]:
    """Core nodes: immutable, slotted, compared by identity. Each has a ``memo`` slot for what the
    passes of ``walk`` compute about it once (free variables, subjectivity): the node owns that
    cache, so it lives exactly as long as the node."""
    cls.__annotations__["memo"] = "dict[str, object] | None"
    setattr(cls, "memo", field(default=None, init=False, repr=False, compare=False))  # noqa: B010
    return dataclass(frozen=True, slots=True, eq=False)(cls)


@core
class Const:
    value: Value
    span: Span | None = field(default=None, repr=False)


@core
class Var:
    var: VarInfo
    span: Span | None = field(default=None, repr=False)


@core
class Arith:
    op: str  # + - * /
    left: Expr
    right: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Negate:
    arg: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Builtin:
    name: str  # abs min max
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class DefCall:
    defn: Definition
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class IfTerm:
    branches: tuple[tuple[Expr, Expr], ...]
    otherwise: Expr
    span: Span | None = field(default=None, repr=False)


@core
class ActionTerm:
    action: ActionSig
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class FluentValue:
    """The value of a functional fluent ``loc`` or ``pos(r)`` in a world."""

    fluent: FluentSig
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class Atom:
    fluent: FluentSig
    args: tuple[Expr, ...]  # for a functional fluent: its arguments and then its value
    span: Span | None = field(default=None, repr=False)


@core
class Cmp:
    op: str  # = != < <= > >=
    left: Expr
    right: Expr
    span: Span | None = field(default=None, repr=False)


@core
class NotF:
    arg: Expr
    span: Span | None = field(default=None, repr=False)


@core
class AndF:
    parts: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class OrF:
    parts: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


@core
class IffF:
    left: Expr
    right: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Exists:
    vars: tuple[VarInfo, ...]
    body: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Know:
    arg: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Bel:
    """The degree of belief ``B(phi)``: a number."""

    arg: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Expect:
    """The expected value ``E(t)`` of a numeric term under the belief."""

    arg: Expr
    span: Span | None = field(default=None, repr=False)


@core
class Mapped:
    """A high-level fluent atom read through a refinement mapping: a low-level formula."""

    entry: FluentMapEntry
    args: tuple[Expr, ...]
    span: Span | None = field(default=None, repr=False)


Expr = Union[
    Const,
    Var,
    Arith,
    Negate,
    Builtin,
    DefCall,
    IfTerm,
    ActionTerm,
    FluentValue,
    Atom,
    Cmp,
    NotF,
    AndF,
    OrF,
    IffF,
    Exists,
    Know,
    Bel,
    Expect,
    Mapped,
]

TRUE = Const(True)
FALSE = Const(False)


def forall(vars: tuple[VarInfo, ...], body: Expr, span: Span | None = None) -> Expr:
    """``forall x phi`` as ``~exists x ~phi``, with the negation pushed inwards so that the solver
    can find the counterexamples from atoms and equations instead of trying every value."""
    return NotF(Exists(vars, negate(body), span), span)


def negate(f: Expr) -> Expr:
    match f:
        case NotF(arg):
            return arg
        case AndF(parts):
            return OrF(tuple(negate(p) for p in parts), f.span)
        case OrF(parts):
            return AndF(tuple(negate(p) for p in parts), f.span)
        case IffF(a, b):
            return OrF((AndF((a, negate(b))), AndF((negate(a), b))), f.span)
        case Const(True):
            return FALSE
        case Const(False):
            return TRUE
        case Cmp(op, a, b) if op in _NEG_CMP:
            return Cmp(_NEG_CMP[op], a, b, f.span)
    return NotF(f, f.span)


_NEG_CMP = {"=": "!=", "!=": "=", "<": ">=", ">=": "<", ">": "<=", "<=": ">"}
