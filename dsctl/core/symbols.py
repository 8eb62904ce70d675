"""The symbols a theory declares: fluents, actions, rigid definitions, and variable bindings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..span import Span
from .values import Sort

if TYPE_CHECKING:
    from .expr import Expr


# ---------------------------------------------------------------- signatures


@dataclass(eq=False)
class FluentSig:
    name: str
    params: tuple[Sort, ...]
    result: Sort | None  # functional fluents have a result sort
    span: Span | None = None

    @property
    def functional(self) -> bool:
        return self.result is not None

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(eq=False)
class ActionParam:
    name: str | None
    sort: Sort
    nature: bool


@dataclass(eq=False)
class ActionSig:
    name: str
    params: tuple[ActionParam, ...]
    span: Span | None = None

    @property
    def agent_params(self) -> tuple[ActionParam, ...]:
        return tuple(p for p in self.params if not p.nature)

    @property
    def nature_params(self) -> tuple[ActionParam, ...]:
        return tuple(p for p in self.params if p.nature)

    def signature(self) -> str:
        parts = [("nature " if p.nature else "") + (f"{p.name}: " if p.name else "") + p.sort.name for p in self.params]
        return f"{self.name}({', '.join(parts)})"


@dataclass(eq=False)
class Definition:
    """A rigid definition (the paper's Θ): a function or predicate of numbers and sort values."""

    name: str
    params: tuple[VarInfo, ...]
    body: Expr | None = None  # filled in after all definitions are known (they may call each other)
    span: Span | None = None


# ---------------------------------------------------------------- variables


@dataclass(eq=False)
class VarInfo:
    """One binding of a variable. References point at it, so shadowing needs no renaming."""

    name: str
    sort: Sort | None = None
    span: Span | None = None
    # Quantified variables range over their sort: a value found by an equation outside the sort is
    # no witness. The variables of an axiom's head are checked by the engine instead (a value that
    # leaves its sort during a run is an error, not a silent miss).
    in_sort_only: bool = True

    def __repr__(self) -> str:
        return f"?{self.name}"
