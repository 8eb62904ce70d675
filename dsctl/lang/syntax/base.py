"""What every syntax node is: immutable, slotted, compared by structure, with a ``Span`` (its place in
the source) that equality ignores.

Nodes behave as ``@dataclass(frozen=True, slots=True)`` classes would: the same ``__init__``
(positional or by keyword, with the declared defaults), equality and hash over the fields that
compare, the same ``repr``, ``__match_args__``, no assignment, pickling. They are not made by
``dataclasses``, which compiles six methods for every class at import (about 300 for the syntax,
most of the time of importing it): :func:`node` compiles only ``__init__``, and :class:`Node` has the
other methods once for all, driven by the fields :func:`node` records. ``tests/lang/test_syntax.py``
compares every node class with a dataclass made from the same declaration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import MISSING, FrozenInstanceError, field
from dataclasses import Field as _Field
from operator import attrgetter
from typing import Any, ClassVar, NamedTuple, TypeVar, dataclass_transform

from ...span import Span


def span_field() -> Span | None:
    return field(default=None, compare=False, repr=False)


class NodeField(NamedTuple):
    """One declared field of a node class, as :func:`node` read it."""

    name: str
    default: Any  # dataclasses.MISSING when the field has none
    compare: bool
    repr: bool


_T = TypeVar("_T")


@dataclass_transform(frozen_default=True, field_specifiers=(field,))
def node(cls: type[_T]) -> type[_T]:
    """A syntax node class: its annotated fields (in order, defaults as declared, ``field(...)`` for
    ``compare``/``repr``) become slots, ``__init__`` and ``__match_args__``."""
    own = cls.__dict__
    fields: list[NodeField] = []
    for name in own.get("__annotations__", {}):
        value = own.get(name, MISSING)
        if isinstance(value, _Field):
            fields.append(NodeField(name, value.default, value.compare, value.repr))
        else:
            fields.append(NodeField(name, value, True, True))
    names = tuple(f.name for f in fields)
    namespace = {k: v for k, v in own.items() if k not in names and k not in ("__dict__", "__weakref__")}
    namespace["__slots__"] = names
    namespace["__match_args__"] = names
    meta: Any = type(cls)  # the class is made again, with slots, as dataclass(slots=True) does
    made = meta(cls.__name__, cls.__bases__, namespace)
    made.__qualname__ = cls.__qualname__
    made._fields = tuple(fields)
    made._key = staticmethod(_key(tuple(f.name for f in fields if f.compare)))
    made._shown = tuple(f.name for f in fields if f.repr)
    made.__init__ = _init(made, fields)
    return made


def _key(names: tuple[str, ...]) -> Callable[[Any], tuple[Any, ...]]:
    """The tuple of the fields that compare, as a dataclass compares and hashes them."""
    if len(names) > 1:
        return attrgetter(*names)
    if names:
        (name,) = names
        return lambda n: (getattr(n, name),)
    return lambda n: ()


def _init(cls: type, fields: list[NodeField]) -> Any:
    """``__init__`` for ``fields``, compiled once per class: what a frozen dataclass's is."""
    defaults = {f"_d_{f.name}": f.default for f in fields if f.default is not MISSING}
    params = ", ".join(f.name if f.default is MISSING else f"{f.name}=_d_{f.name}" for f in fields)
    body = "".join(f"\n    _set(self, {f.name!r}, {f.name})" for f in fields) or "\n    pass"
    source = f"def __init__(self{', ' if params else ''}{params}) -> None:{body}\n"
    scope: dict[str, Any] = {"_set": object.__setattr__, **defaults}
    exec(compile(source, f"<node {cls.__qualname__}>", "exec"), scope)
    init = scope["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    return init


class Node:
    """Base of every syntax node; each has a ``span`` that equality ignores."""

    __slots__ = ()
    span: Span | None
    _fields: ClassVar[tuple[NodeField, ...]] = ()
    _key: ClassVar[Callable[[Any], tuple[Any, ...]]] = staticmethod(lambda n: ())
    _shown: ClassVar[tuple[str, ...]] = ()

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        key = self.__class__._key
        return key(self) == key(other)

    def __hash__(self) -> int:
        return hash(self.__class__._key(self))

    def __repr__(self) -> str:
        shown = ", ".join(f"{n}={getattr(self, n)!r}" for n in self._shown)
        return f"{self.__class__.__qualname__}({shown})"

    def __setattr__(self, name: str, value: object) -> None:
        raise FrozenInstanceError(f"cannot assign to field {name!r}")

    def __delattr__(self, name: str) -> None:
        raise FrozenInstanceError(f"cannot delete field {name!r}")

    def __getstate__(self) -> list[object]:
        return [getattr(self, f.name) for f in self._fields]

    def __setstate__(self, state: list[object]) -> None:
        for f, value in zip(self._fields, state):
            object.__setattr__(self, f.name, value)


def node_fields(n: Node | type[Node]) -> tuple[NodeField, ...]:
    """The fields of a node or node class, in declaration order."""
    return n._fields
