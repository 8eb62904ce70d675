"""Checked definitions: theories, programs and mappings, as the engines use them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..span import Span
from .expr import Atom, Expr
from .prog import Prog
from .symbols import ActionSig, Definition, FluentSig, VarInfo
from .values import Sort, Value

if TYPE_CHECKING:
    from ..sources import SourceMap

# ---------------------------------------------------------------- theories


@dataclass(eq=False)
class SSA:
    """``[a] F(x) <-> gamma``: ``head`` are the fluent's argument variables (and, for a functional
    fluent, its value variable last); ``outer`` are variables free on the right only, which the
    semantics quantifies universally around the whole axiom."""

    fluent: FluentSig
    action_var: VarInfo
    head: tuple[VarInfo, ...]
    body: Expr
    outer: tuple[VarInfo, ...] = ()
    span: Span | None = None


@dataclass(eq=False)
class ActionAxiom:
    """``Poss(a) <-> pi`` (``value_var`` None), ``l(a, u) <-> lambda``, or ``oi(a, a') <-> chi``."""

    kind: str  # "poss" | "likelihood" | "oi"
    action_var: VarInfo
    body: Expr
    value_var: VarInfo | None = None
    outer: tuple[VarInfo, ...] = ()
    span: Span | None = None


@dataclass(eq=False)
class LikelihoodEq:
    """``l(A(x1..xn)) = t`` for one action."""

    action: ActionSig
    params: tuple[VarInfo, ...]
    value: Expr
    span: Span | None = None


@dataclass(eq=False)
class InitialAlternative:
    """An initial world, or a family of them (one per value of the generators).

    The world is read from the formula under the closed-world assumption: its ``facts`` (ground
    atoms) and ``defs`` (``forall x (F(x) <-> psi)``) give the true atoms, every other atom is false,
    and the whole ``formula`` must then hold.
    """

    formula: Expr
    weight: Expr | None
    generators: tuple[tuple[VarInfo, tuple[Value, ...]], ...]
    facts: tuple[Atom, ...] = ()
    defs: tuple[tuple[FluentSig, tuple[VarInfo, ...], Expr], ...] = ()
    span: Span | None = None


@dataclass(eq=False)
class TheoryDef:
    """A checked basic action theory, ready for the engines."""

    path: str
    sorts: dict[str, Sort] = field(default_factory=dict)
    constants: dict[str, Sort] = field(default_factory=dict)
    fluents: dict[str, FluentSig] = field(default_factory=dict)
    actions: dict[str, ActionSig] = field(default_factory=dict)
    defs: dict[str, Definition] = field(default_factory=dict)
    ssas: dict[str, SSA] = field(default_factory=dict)
    poss: ActionAxiom | None = None
    likelihood: ActionAxiom | None = None
    likelihood_eqs: dict[str, LikelihoodEq] = field(default_factory=dict)
    oi: ActionAxiom | None = None
    initial_kind: str = "known"
    initial: tuple[InitialAlternative, ...] = ()
    ssa_attempts: set[str] = field(default_factory=set)  # fluents with an axiom, even a faulty one

    @property
    def has_nature(self) -> bool:
        return any(p.nature for a in self.actions.values() for p in a.params)


@dataclass(eq=False)
class ProcDef:
    name: str
    params: tuple[VarInfo, ...]
    body: Prog | None = None
    span: Span | None = None


@dataclass(eq=False)
class ProgramDef:
    """A checked program: its theory, procedures, main program and, for a high-level program, the
    mapping that refines it."""

    path: str
    theory: TheoryDef
    procs: dict[str, ProcDef]
    main: Prog
    mapping: MappingDef | None = None
    source: object = None  # the syntax tree, for printing
    sources: SourceMap | None = None  # the texts it was read from, for quoting its conditions


# ---------------------------------------------------------------- mappings


@dataclass(eq=False)
class FluentMapEntry:
    fluent: FluentSig  # the high-level fluent
    params: tuple[VarInfo, ...]
    formula: Expr  # over the low-level theory
    span: Span | None = None


@dataclass(eq=False)
class ActionMapEntry:
    action: ActionSig  # the high-level action
    params: tuple[VarInfo, ...]
    program: Prog  # over the low-level theory
    span: Span | None = None


@dataclass(eq=False)
class MappingDef:
    path: str
    high: TheoryDef
    low: TheoryDef
    fluents: dict[str, FluentMapEntry]
    actions: dict[str, ActionMapEntry]
    sources: SourceMap | None = None  # the texts it was read from, for quoting its conditions
