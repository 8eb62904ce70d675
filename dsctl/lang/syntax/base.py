"""What every syntax node is: immutable, slotted, compared by structure, with a ``Span`` (its place in
the source) that equality ignores."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypeVar, dataclass_transform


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


def span_field() -> Span | None:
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
