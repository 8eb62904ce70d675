"""Resolved terms and formulas; nodes compare by identity, so that they serve as cheap cache keys."""

from __future__ import annotations

from dataclasses import MISSING, Field, FrozenInstanceError, field
from reprlib import recursive_repr
from typing import TYPE_CHECKING, Any, TypeVar, Union, cast, dataclass_transform

from ..span import Span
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
    cache, so it lives exactly as long as the node.

    A node class is what ``dataclass(frozen=True, slots=True, eq=False)`` would make of it (the same
    ``__init__``, ``repr``, ``__match_args__``, no assignment, pickling), without compiling five
    methods per class at import: only ``__init__`` is compiled, the others are shared.
    ``tests/semantics/test_core_nodes.py`` compares every node class with such a dataclass."""
    own = cls.__dict__
    names: list[str] = []
    defaults: dict[str, object] = {}
    shown: list[str] = []
    for name in own.get("__annotations__", {}):
        value = own.get(name, MISSING)
        if isinstance(value, Field):
            if value.default is not MISSING:
                defaults[name] = value.default
            if value.repr:
                shown.append(name)
        else:
            if value is not MISSING:
                defaults[name] = value
            shown.append(name)
        names.append(name)
    slots = (*names, "memo")
    namespace = {k: v for k, v in own.items() if k not in slots and k not in ("__dict__", "__weakref__")}
    namespace.update(
        __slots__=slots,
        __match_args__=tuple(names),
        __setattr__=_frozen_setattr,
        __delattr__=_frozen_delattr,
        __repr__=_node_repr,
        __getstate__=_node_getstate,
        __setstate__=_node_setstate,
        _shown=tuple(shown),
        _slots=slots,
    )
    meta: Any = type(cls)  # the class is made again, with slots, as dataclass(slots=True) does
    made = meta(cls.__name__, cls.__bases__, namespace)
    made.__qualname__ = cls.__qualname__
    made.__init__ = _node_init(made, names, defaults)
    return cast(type[_T], made)


def _node_init(cls: type, names: list[str], defaults: dict[str, object]) -> Any:
    """``__init__`` for the fields ``names``: what a frozen dataclass's is (``memo`` starts as None)."""
    params = "".join(f", {n}" if n not in defaults else f", {n}=_d_{n}" for n in names)
    body = "".join(f"\n    _set(self, {n!r}, {n})" for n in names)
    source = f"def __init__(self{params}) -> None:{body}\n    _set(self, 'memo', None)\n"
    scope: dict[str, Any] = {"_set": object.__setattr__, **{f"_d_{n}": v for n, v in defaults.items()}}
    exec(compile(source, f"<core {cls.__qualname__}>", "exec"), scope)
    init = scope["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    return init


def _frozen_setattr(self: object, name: str, value: object) -> None:
    raise FrozenInstanceError(f"cannot assign to field {name!r}")


def _frozen_delattr(self: object, name: str) -> None:
    raise FrozenInstanceError(f"cannot delete field {name!r}")


@recursive_repr()
def _node_repr(self: Any) -> str:
    shown = ", ".join(f"{n}={getattr(self, n)!r}" for n in self._shown)
    return f"{self.__class__.__qualname__}({shown})"


def _node_getstate(self: Any) -> list[object]:
    return [getattr(self, n) for n in self._slots]


def _node_setstate(self: Any, state: list[object]) -> None:
    for n, value in zip(self._slots, state):
        object.__setattr__(self, n, value)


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
