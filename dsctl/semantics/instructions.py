"""The code a Golog program is translated into, and what stepping it yields (DESIGN.md 1.3).

A program is a list of ``Unit`` (the main program, each procedure, each refinement of a mapping),
each a list of instructions. A program configuration is a tuple of frames ``(unit, pc, values)``,
innermost last: hashable, so that configurations can be states of a Markov chain. Stepping a
configuration (``machine.Machine.options``) yields ``Option`` (what the agent may do next) and
``Blocked`` (paths that cannot go on), with the high-level ``Event`` on the way and, when asked,
every ``Decision`` it took; a ``Judge`` decides the conditions against the belief.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

from .. import core as C
from ..span import Span
from .evaluate import Env

UNSET = object()

Frame = tuple[int, int, tuple[object, ...]]
Config = tuple[Frame, ...]
UnitKind = Literal["main", "proc", "refine"]
EventKind = Literal["begin", "end"]


# ---------------------------------------------------------------- instructions


@dataclass(eq=False, slots=True)
class Act:
    action: C.ActionSig
    args: tuple[C.Expr, ...]
    next: int
    span: Span | None


@dataclass(eq=False, slots=True)
class Test:
    cond: C.Expr
    next: int
    span: Span | None


@dataclass(eq=False, slots=True)
class Branch:
    """``if``/``elif``/``while``: go to ``then`` when the condition holds, else to ``other``."""

    cond: C.Expr
    then: int
    other: int
    what: str  # "if" | "while"
    span: Span | None


@dataclass(eq=False, slots=True)
class Choose:
    """The agent's choice among several continuations (``|`` and ``*``)."""

    targets: tuple[int, ...]
    what: str  # "choice" | "star"
    span: Span | None


@dataclass(eq=False, slots=True)
class Pick:
    """``pi x. ...``: the agent picks values for ``slots``."""

    vars: tuple[C.VarInfo, ...]
    slots: tuple[int, ...]
    next: int
    span: Span | None


@dataclass(eq=False, slots=True)
class Call:
    unit: int
    args: tuple[C.Expr, ...]
    next: int
    span: Span | None


@dataclass(eq=False, slots=True)
class Ret:
    span: Span | None = None


@dataclass(eq=False, slots=True)
class Jump:
    next: int


Instr = Act | Test | Branch | Choose | Pick | Call | Ret | Jump


@dataclass(eq=False)
class Unit:
    """The code of the main program, a procedure, or a refinement (a mapping's program for one
    high-level action)."""

    name: str
    kind: UnitKind
    params: tuple[C.VarInfo, ...]
    slots: list[C.VarInfo] = field(default_factory=list)
    code: list[Instr] = field(default_factory=list)
    hl_action: C.ActionSig | None = None

    def slot(self, v: C.VarInfo) -> int:
        for i, s in enumerate(self.slots):
            if s is v:
                return i
        self.slots.append(v)
        return len(self.slots) - 1


# ---------------------------------------------------------------- options


@dataclass(frozen=True, eq=False)
class Event:
    """A high-level action began or ended during the silent steps before an option."""

    kind: EventKind
    hl: C.GroundAction


@dataclass(eq=False)
class Option:
    """What the agent may do next: a primitive action (nature will fill in its instance), or stop."""

    final: bool
    action: C.ActionSig | None
    args: tuple[C.Value, ...]
    next: Config
    events: tuple[Event, ...]
    tag: C.GroundAction | None  # the high-level action this step refines
    span: Span | None

    def describe(self) -> str:
        if self.final:
            return "terminate"
        if self.action is None:
            return "nothing (the program cannot go on)"
        return f"{self.action.name}({', '.join(C.format_value(v) for v in self.args)})"


@dataclass(eq=False)
class Decision:
    """A condition decided on the way to the options, with the variables it saw and its value."""

    cond: C.Expr
    env: Env
    value: bool


@dataclass(eq=False)
class Blocked:
    """A path through the silent steps that ends without an option, and why: a test that fails, or
    a loop that goes on for ever without any action."""

    reason: str
    span: Span | None
    loops: bool = False


class Judge(Protocol):
    """Decides conditions and evaluates arguments against the agent's belief (``belief.View``)."""

    def holds(self, e: C.Expr, env: Env) -> bool: ...

    def value(self, e: C.Expr, env: Env) -> object: ...
