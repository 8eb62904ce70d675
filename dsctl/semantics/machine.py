"""Golog programs as small control-flow graphs, and their steps (DESIGN.md 1.3).

A program configuration is a tuple of frames ``(unit, pc, values)``, innermost last: hashable, so
that configurations can be states of a Markov chain. ``Machine.options`` follows the silent steps
(tests, branches, calls, returns, the agent's choices) from a configuration to the next primitive
actions the agent may do, or to termination. A high-level program with a mapping is compiled with
each high-level action replaced by a call of its refinement, and each condition phi by Know(m(phi)).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal, Protocol, assert_never, cast

from .. import core as C
from ..diagnostics import ModelError, error
from ..lang.syntax import Span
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


# ---------------------------------------------------------------- compilation


class Machine:
    """A compiled program; ``options`` gives a configuration's next steps under a belief."""

    def __init__(self, program: C.ProgramDef, refine: bool = True, max_depth: int = 64):
        self.program = program
        self.refined = refine and program.mapping is not None
        self.mapping = program.mapping if self.refined else None
        self.theory = self.mapping.low if self.mapping is not None else program.theory
        self.max_depth = max_depth
        self.units: list[Unit] = []
        self._proc_units: dict[str, int] = {}
        self._refine_units: dict[str, int] = {}
        self._mapped: dict[int, C.Expr] = {}
        self.conditions: list[C.Expr] = []
        self._support_decidable: tuple[int, bool] | None = None  # (for how many conditions, whether)
        self._may: list[list[bool]] | None = None
        main = self._new_unit("main", "main", ())
        for name, proc in program.procs.items():
            self._proc_units[name] = self._new_unit(name, "proc", proc.params)
        if self.mapping is not None:
            for name, entry in self.mapping.actions.items():
                u = self._new_unit(name, "refine", entry.params)
                self.units[u].hl_action = entry.action
                self._refine_units[name] = u
        self._compile_unit(main, program.main, lifted=self.refined)
        for name, proc in program.procs.items():
            assert proc.body is not None
            self._compile_unit(self._proc_units[name], proc.body, lifted=self.refined)
        if self.mapping is not None:
            for name, entry in self.mapping.actions.items():
                self._compile_unit(self._refine_units[name], entry.program, lifted=False)
        self.main = main

    @property
    def has_choices(self) -> bool:
        """Whether the program makes choices of its own (|, *, pi): then it is a decision process."""
        return any(isinstance(i, (Choose, Pick)) for u in self.units for i in u.code)

    def may_choose(self, config: Config) -> bool:
        """Whether the agent may still make a choice of its own from ``config`` on (in the frame that
        runs, or after a return in one that waits)."""
        if self._may is None:
            self._may = self._compute_may_choose()
        return any(self._may[f[0]][f[1]] for f in config)

    def _compute_may_choose(self) -> list[list[bool]]:
        may = [[isinstance(i, (Choose, Pick)) for i in u.code] for u in self.units]
        changed = True
        while changed:  # a fixpoint over the control flow, calls included
            changed = False
            for ui, u in enumerate(self.units):
                for pc, ins in enumerate(u.code):
                    if may[ui][pc]:
                        continue
                    nxt: list[bool] = []
                    match ins:
                        case Act(_, _, n, _) | Test(_, n, _) | Jump(n) | Pick(_, _, n, _):
                            nxt = [may[ui][n]]
                        case Branch(_, a, b, _, _):
                            nxt = [may[ui][a], may[ui][b]]
                        case Call(callee, _, n, _):
                            nxt = [may[callee][0], may[ui][n]]
                        case Choose():
                            nxt = [True]
                        case Ret():
                            nxt = []
                        case _:
                            assert_never(ins)
                    if any(nxt):
                        may[ui][pc] = True
                        changed = True
        return may

    def _returns(self, unit: Unit, pc: int) -> bool:
        """Whether the code at pc does nothing more than return."""
        seen = set()
        while pc not in seen:
            seen.add(pc)
            ins = unit.code[pc]
            if isinstance(ins, Ret):
                return True
            if not isinstance(ins, Jump):
                return False
            pc = ins.next
        return False

    @property
    def support_decidable(self) -> bool:
        """Whether every condition depends only on the support of the belief (then the support
        abstraction is exact)."""
        got = self._support_decidable
        if got is None or got[0] != len(self.conditions):
            got = self._support_decidable = (len(self.conditions), all(C.support_decidable(c) for c in self.conditions))
        return got[1]

    def _new_unit(self, name: str, kind: UnitKind, params: tuple[C.VarInfo, ...]) -> int:
        u = Unit(name, kind, params)
        for p in params:
            u.slot(p)
        self.units.append(u)
        return len(self.units) - 1

    def _compile_unit(self, ui: int, body: C.Prog, lifted: bool) -> None:
        unit = self.units[ui]
        start = Jump(-1)  # pc 0 enters the unit
        unit.code.append(start)
        ret = self._emit(unit, Ret())
        start.next = self._prog(unit, body, ret, lifted)

    def _emit(self, unit: Unit, ins: Instr) -> int:
        unit.code.append(ins)
        return len(unit.code) - 1

    def _cond(self, c: C.Expr, lifted: bool) -> C.Expr:
        out = lift_condition(c, self.mapping) if lifted and self.mapping is not None else c
        self.conditions.append(out)
        return out

    def _prog(self, unit: Unit, p: C.Prog, k: int, lifted: bool) -> int:
        """Compile ``p`` with continuation pc ``k``; returns the entry pc."""
        match p:
            case C.PNil():
                return k
            case C.PTest(cond):
                return self._emit(unit, Test(self._cond(cond, lifted), k, p.span))
            case C.PAction(act, args):
                self.conditions.extend(args)  # arguments are read against the belief too (E(loc), ...)
                if lifted and self.mapping is not None:
                    return self._emit(unit, Call(self._refine_units[act.name], args, k, p.span))
                return self._emit(unit, Act(act, args, k, p.span))
            case C.PCall(proc, args):
                self.conditions.extend(args)
                return self._emit(unit, Call(self._proc_units[proc.name], args, k, p.span))
            case C.PSeq(parts):
                for q in reversed(parts):
                    k = self._prog(unit, q, k, lifted)
                return k
            case C.PChoice(parts):
                entries = tuple(self._prog(unit, q, k, lifted) for q in parts)
                return self._emit(unit, Choose(entries, "choice", p.span))
            case C.PStar(body):
                loop = self._emit(unit, Choose((), "star", p.span))
                start = self._prog(unit, body, loop, lifted)
                unit.code[loop] = Choose((k, start), "star", p.span)
                return loop
            case C.PPi(vs, body):
                start = self._prog(unit, body, k, lifted)
                return self._emit(unit, Pick(vs, tuple(unit.slot(v) for v in vs), start, p.span))
            case C.PIf(branches, otherwise):
                other = self._prog(unit, otherwise, k, lifted) if otherwise is not None else k
                for cond, q in reversed(branches):
                    then = self._prog(unit, q, k, lifted)
                    other = self._emit(unit, Branch(self._cond(cond, lifted), then, other, "if", p.span))
                return other
            case C.PWhile(cond, body):
                head = self._emit(unit, Branch(C.TRUE, -1, k, "while", p.span))
                start = self._prog(unit, body, head, lifted)
                unit.code[head] = Branch(self._cond(cond, lifted), start, k, "while", p.span)
                return head
        assert_never(p)

    # ------------------------------------------------------------ configurations

    def initial(self) -> Config:
        u = self.units[self.main]
        return ((self.main, 0, tuple(UNSET for _ in u.slots)),)

    def env(self, frame: Frame) -> Env:
        unit = self.units[frame[0]]
        return {v: x for v, x in zip(unit.slots, frame[2]) if x is not UNSET}  # type: ignore[misc]

    def tag(self, config: Config) -> C.GroundAction | None:
        """The high-level action that the innermost refinement frame is running."""
        for f in reversed(config):
            unit = self.units[f[0]]
            if unit.kind == "refine":
                return self._hl(unit, f)
        return None

    def _hl(self, unit: Unit, frame: Frame) -> C.GroundAction:
        assert unit.hl_action is not None
        return C.GroundAction(unit.hl_action.name, tuple(frame[2][: len(unit.params)]))  # type: ignore[arg-type]

    def where(self, config: Config) -> Span | None:
        """The source position of the instruction a configuration stands at."""
        if not config:
            return None
        ui, pc, _ = config[-1]
        ins = self.units[ui].code[pc]
        return getattr(ins, "span", None)

    def options(
        self, config: Config, view: Judge, log: list[Decision] | None = None
    ) -> tuple[list[Option], list[Blocked]]:
        """The agent's next steps from ``config``, with ``view`` deciding conditions (and evaluating
        arguments) against the belief. Paths of silent steps that fail a test, or loop without
        acting, are ``Blocked``. With ``log``, every condition decided on the way is recorded."""
        out: list[Option] = []
        blocked: list[Blocked] = []
        seen: set[object] = set()
        holds: Callable[[C.Expr, Env], bool] = view.holds
        if log is not None:

            def logged(c: C.Expr, env: Env) -> bool:
                v = view.holds(c, env)
                log.append(Decision(c, env, v))
                return v

            holds = logged
        self._walk(config, (), view, holds, out, blocked, seen, set())
        return out, blocked

    def _walk(
        self,
        config: Config,
        events: tuple[Event, ...],
        view: Judge,
        holds: Callable[[C.Expr, Env], bool],
        out: list[Option],
        blocked: list[Blocked],
        seen: set[object],
        path: set[Config],
    ) -> None:
        while True:
            if not config:
                key: object = ((), events)
                if key not in seen:
                    seen.add(key)
                    out.append(Option(True, None, (), (), events, None, None))
                return
            if config in path:
                blocked.append(
                    Blocked("the program loops for ever without doing any action", self.where(config), loops=True)
                )
                return
            path = path | {config}
            ui, pc, vals = config[-1]
            unit = self.units[ui]
            ins = unit.code[pc]
            match ins:
                case Jump(nxt):
                    config = config[:-1] + ((ui, nxt, vals),)
                case Act(act, args, nxt, span):
                    env = self.env(config[-1])
                    values = cast(tuple[C.Value, ...], tuple(view.value(a, env) for a in args))
                    _check_sorts(values, [p.sort for p in act.agent_params], f"the action {act.name}", span)
                    nxt_cfg = config[:-1] + ((ui, nxt, vals),)
                    key = (nxt_cfg, events, act.name, values)
                    if key not in seen:
                        seen.add(key)
                        out.append(Option(False, act, values, nxt_cfg, events, self.tag(config), span))
                    return
                case Test(cond, nxt, span):
                    if holds(cond, self.env(config[-1])):
                        config = config[:-1] + ((ui, nxt, vals),)
                    else:
                        blocked.append(Blocked("a test fails", span))
                        return
                case Branch(cond, then, other, _, _):
                    nxt = then if holds(cond, self.env(config[-1])) else other
                    config = config[:-1] + ((ui, nxt, vals),)
                case Choose(targets, _, _):
                    for t in targets:
                        self._walk(config[:-1] + ((ui, t, vals),), events, view, holds, out, blocked, seen, path)
                    return
                case Pick(vs, slots, nxt, span):
                    doms = []
                    for v in vs:
                        if v.sort is None or not v.sort.finite:
                            raise ModelError(error("E730", f"pi {v.name}: its sort is not finite", span))
                        doms.append(v.sort.values)
                    for combo in itertools.product(*doms):
                        nv = list(vals)
                        for s, x in zip(slots, combo):
                            nv[s] = x
                        self._walk(config[:-1] + ((ui, nxt, tuple(nv)),), events, view, holds, out, blocked, seen, path)
                    return
                case Call(callee, args, nxt, span):
                    if len(config) >= self.max_depth:
                        raise ModelError(
                            error(
                                "E731",
                                f"calls nested deeper than {self.max_depth}",
                                span,
                                hint="a recursive procedure that never stops?",
                            )
                        )
                    env = self.env(config[-1])
                    cu = self.units[callee]
                    argv = [view.value(a, env) for a in args]
                    _check_sorts(
                        argv,
                        [p.sort for p in cu.params],
                        f"the {'procedure' if cu.kind == 'proc' else 'action'} {cu.name}",
                        span,
                    )
                    cvals = tuple(argv) + tuple(UNSET for _ in cu.slots[len(argv) :])
                    frame: Frame = (callee, 0, cvals)
                    if cu.kind == "refine":
                        events = events + (Event("begin", self._hl(cu, frame)),)
                    if unit.kind == "proc" and self._returns(unit, nxt):
                        config = config[:-1] + (frame,)  # a tail call: the caller has nothing left to do
                    else:
                        config = config[:-1] + ((ui, nxt, vals), frame)
                case Ret():
                    if unit.kind == "refine":
                        events = events + (Event("end", self._hl(unit, config[-1])),)
                    config = config[:-1]
                case _:
                    assert_never(ins)


def _check_sorts(values: Sequence[object], sorts: list[C.Sort | None], what: str, span: Span | None) -> None:
    """Arguments computed during a run must stay in their declared sorts."""
    for i, (v, s) in enumerate(zip(values, sorts)):
        if s is not None and s.finite and v not in s:
            raise ModelError(
                error(
                    "E734",
                    f"argument {i + 1} of {what} is {C.format_value(v)}, which is not in {s.describe()}",
                    span,
                    hint="values that leave their sort are errors",
                )
            )


class Judge(Protocol):
    """Decides conditions and evaluates arguments against the agent's belief (``belief.View``)."""

    def holds(self, e: C.Expr, env: Env) -> bool: ...

    def value(self, e: C.Expr, env: Env) -> object: ...


# ---------------------------------------------------------------- refinement of conditions


def lift_condition(c: C.Expr, mapping: C.MappingDef) -> C.Expr:
    """A high-level condition phi as the refined program tests it: Know(m(phi)); inside Know, B and E
    the mapping is applied as it is."""
    if not C.is_subjective(c):
        if not C.mentions_fluents(c):
            return c
        return C.Know(map_formula(c, mapping), c.span)
    if isinstance(c, (C.Know, C.Bel, C.Expect)):
        return C.map_children(c, lambda a: map_formula(a, mapping))
    return C.map_children(c, lambda a: lift_condition(a, mapping))


def map_formula(f: C.Expr, mapping: C.MappingDef) -> C.Expr:
    """m(f): every high-level fluent atom read through its mapping (no renaming is needed: mapped
    atoms evaluate their formula in a fresh scope)."""
    match f:
        case C.Atom(fl, args):
            return C.Mapped(mapping.fluents[fl.name], tuple(map_formula(a, mapping) for a in args), f.span)
        case C.FluentValue(fl, _):
            raise ModelError(
                error(
                    "E733",
                    f"the high-level functional fluent {fl.name} cannot be read through a mapping in a condition",
                    f.span,
                    hint=f"compare with an atom: {fl.name}(...) = v",
                )
            )
    return C.map_children(f, lambda a: map_formula(a, mapping))
