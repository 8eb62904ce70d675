"""The resolved form of theories, formulas and programs that the engines evaluate.

The checker turns syntax trees into these nodes: every name is resolved (a variable, a constant, a
fluent atom, an action term, a definition call), every variable knows its sort, and programs know
which calls are primitive actions and which are procedures. Nodes compare by identity, so that they
serve as cheap cache keys.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TypeVar, Union, dataclass_transform

from ..lang.syntax import Span

_T = TypeVar("_T")

Value = Union[int, Fraction, float, str, bool, "GroundAction"]


# ---------------------------------------------------------------- sorts


class Sort:
    """A finite sort (an enumeration or an integer range), or one of the infinite ones: real, action."""

    __slots__ = ("name", "kind", "values", "_members", "lo", "hi")

    def __init__(self, name: str, kind: str, values: tuple[Value, ...] = (), lo: int = 0, hi: int = -1):
        self.name = name
        self.kind = kind  # "enum" | "int" | "real" | "action" | "bool"
        self.values = values
        self._members = frozenset(values)
        self.lo = lo
        self.hi = hi

    @staticmethod
    def int_range(name: str, lo: int, hi: int) -> Sort:
        return Sort(name, "int", tuple(range(lo, hi + 1)), lo, hi)

    @property
    def finite(self) -> bool:
        return self.kind in ("enum", "int", "bool")

    @property
    def numeric(self) -> bool:
        return self.kind in ("int", "real")

    def __contains__(self, v: object) -> bool:
        if self.kind == "real":
            return isinstance(v, (int, Fraction, float)) and not isinstance(v, bool)
        if self.kind == "action":
            return isinstance(v, GroundAction)
        return v in self._members

    def describe(self) -> str:
        if self.kind == "int" and self.values and self.values == tuple(range(self.lo, self.hi + 1)):
            return f"{self.name} ({self.lo}..{self.hi})"
        if self.kind == "enum":
            shown = ", ".join(str(v) for v in self.values[:6])
            more = ", …" if len(self.values) > 6 else ""
            return f"{self.name} {{{shown}{more}}}"
        return self.name

    def __repr__(self) -> str:
        return f"Sort({self.name})"


REAL = Sort("real", "real")
ACTION = Sort("action", "action")
BOOL = Sort("bool", "bool", (False, True))


class GroundAction:
    """A ground action with all its arguments, nature's included; interned by the model."""

    __slots__ = ("name", "args", "_hash", "_str")

    def __init__(self, name: str, args: tuple[Value, ...]):
        self.name = name
        self.args = args
        self._hash = hash((name, args))
        self._str = f"{name}({','.join(format_value(a) for a in args)})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GroundAction) and self.name == other.name and self.args == other.args

    def __hash__(self) -> int:
        return self._hash

    def __str__(self) -> str:
        return self._str

    def pretty(self) -> str:
        return f"{self.name}({', '.join(format_value(a) for a in self.args)})"

    def __repr__(self) -> str:
        return f"GroundAction({self._str})"


def format_value(v: object) -> str:
    """Values as the languages write them: ``-1``, ``0.8``, ``2/3``, ``near``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, Fraction):
        if v.denominator == 1:
            return str(v.numerator)
        d = v.denominator
        while d % 2 == 0:
            d //= 2
        while d % 5 == 0:
            d //= 5
        if d == 1:
            return _decimal(v)
        return f"{v.numerator}/{v.denominator}"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _decimal(v: Fraction) -> str:
    sign = "-" if v < 0 else ""
    v = abs(v)
    whole = v.numerator // v.denominator
    rest = v - whole
    digits = ""
    while rest:
        rest *= 10
        d = rest.numerator // rest.denominator
        digits += str(d)
        rest -= d
    return f"{sign}{whole}.{digits}"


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


# ---------------------------------------------------------------- expressions


@dataclass_transform(frozen_default=True, field_specifiers=(field,))
def core(cls: type[_T]) -> type[_T]:
    """Core nodes: immutable, slotted, compared by identity."""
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


def children(e: Expr) -> Iterator[Expr]:
    match e:
        case Arith(_, a, b) | Cmp(_, a, b) | IffF(a, b):
            yield a
            yield b
        case Negate(a) | NotF(a) | Know(a) | Bel(a) | Expect(a):
            yield a
        case (
            Builtin(_, args)
            | DefCall(_, args)
            | ActionTerm(_, args)
            | FluentValue(_, args)
            | Atom(_, args)
            | Mapped(_, args)
        ):
            yield from args
        case AndF(parts) | OrF(parts):
            yield from parts
        case IfTerm(branches, otherwise):
            for c, t in branches:
                yield c
                yield t
            yield otherwise
        case Exists(_, body):
            yield body


def map_children(e: Expr, fn: Callable[[Expr], Expr]) -> Expr:
    """The same node with ``fn`` applied to each child (for passes that rewrite formulas)."""
    match e:
        case Arith(op, a, b):
            return Arith(op, fn(a), fn(b), e.span)
        case Cmp(op, a, b):
            return Cmp(op, fn(a), fn(b), e.span)
        case IffF(a, b):
            return IffF(fn(a), fn(b), e.span)
        case Negate(a):
            return Negate(fn(a), e.span)
        case NotF(a):
            return NotF(fn(a), e.span)
        case Know(a):
            return Know(fn(a), e.span)
        case Bel(a):
            return Bel(fn(a), e.span)
        case Expect(a):
            return Expect(fn(a), e.span)
        case AndF(parts):
            return AndF(tuple(fn(p) for p in parts), e.span)
        case OrF(parts):
            return OrF(tuple(fn(p) for p in parts), e.span)
        case Exists(vs, body):
            return Exists(vs, fn(body), e.span)
        case Builtin(name, args):
            return Builtin(name, tuple(fn(a) for a in args), e.span)
        case DefCall(d, args):
            return DefCall(d, tuple(fn(a) for a in args), e.span)
        case ActionTerm(act, args):
            return ActionTerm(act, tuple(fn(a) for a in args), e.span)
        case FluentValue(f, args):
            return FluentValue(f, tuple(fn(a) for a in args), e.span)
        case Atom(f, args):
            return Atom(f, tuple(fn(a) for a in args), e.span)
        case Mapped(entry, args):
            return Mapped(entry, tuple(fn(a) for a in args), e.span)
        case IfTerm(branches, otherwise):
            return IfTerm(tuple((fn(c), fn(t)) for c, t in branches), fn(otherwise), e.span)
    return e


def free_vars(e: Expr) -> frozenset[VarInfo]:
    """The variables of ``e`` bound outside it (memoised per node)."""
    got = _FREE.get(id(e))
    if got is not None and got[0] is e:
        return got[1]
    match e:
        case Var(v):
            out = frozenset((v,))
        case Exists(vs, body):
            out = free_vars(body) - frozenset(vs)
        case _:
            acc: set[VarInfo] = set()
            for c in children(e):
                acc |= free_vars(c)
            out = frozenset(acc)
    _FREE[id(e)] = (e, out)
    return out


_FREE: dict[int, tuple[Expr, frozenset[VarInfo]]] = {}


def is_subjective(e: Expr) -> bool:
    """Whether ``e`` speaks of the agent's belief (Know, B, E) somewhere."""
    got = _SUBJ.get(id(e))
    if got is not None and got[0] is e:
        return got[1]
    out = isinstance(e, (Know, Bel, Expect)) or any(is_subjective(c) for c in children(e))
    _SUBJ[id(e)] = (e, out)
    return out


def mentions_fluents(e: Expr) -> bool:
    """Whether ``e`` depends on the state (a fluent atom or value, or a mapped high-level atom)."""
    got = _FLU.get(id(e))
    if got is not None and got[0] is e:
        return got[1]
    out = isinstance(e, (Atom, FluentValue, Mapped)) or any(mentions_fluents(c) for c in children(e))
    _FLU[id(e)] = (e, out)
    return out


_SUBJ: dict[int, tuple[Expr, bool]] = {}
_FLU: dict[int, tuple[Expr, bool]] = {}


def support_decidable(e: Expr) -> bool:
    """Whether the value of a condition depends only on which worlds are possible, not on their
    weights: Know(...), and B(...) compared with 0 or 1."""
    match e:
        case Know():
            return True
        case Bel() | Expect():
            return False
        case Cmp(_, Bel(), Const(v)) | Cmp(_, Const(v), Bel()) if v in (0, 1) and not isinstance(v, bool):
            return True
    return all(support_decidable(c) for c in children(e))


def objective_parts(e: Expr) -> Iterator[Expr]:
    """Fluent atoms and values of ``e`` that stand outside every Know, B and E."""
    if isinstance(e, (Know, Bel, Expect)):
        return
    if isinstance(e, (Atom, FluentValue, Mapped)):
        yield e
        return
    for c in children(e):
        yield from objective_parts(c)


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


# ---------------------------------------------------------------- programs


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
class PRefine:
    """A high-level action in a refined program: run its mapping's low-level program."""

    entry: ActionMapEntry
    hl_action: ActionSig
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


Prog = Union[PNil, PTest, PAction, PCall, PRefine, PSeq, PChoice, PStar, PPi, PIf, PWhile]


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
