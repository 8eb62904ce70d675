"""Stepping a translated Golog program (DESIGN.md 1.3).

``Machine`` translates a program (``translate.Code``) and, from a configuration, follows the silent
steps (tests, branches, calls, returns, the agent's choices) to the next primitive actions the
agent may do, or to termination (``Machine.options``). The instructions, configurations and
options are in ``instructions``; the names are also importable from here.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import assert_never, cast

from .. import core as C
from ..diagnostics import ModelError, error
from ..span import Span
from .evaluate import Env
from .instructions import (
    UNSET,
    Act,
    Blocked,
    Branch,
    Call,
    Choose,
    Config,
    Decision,
    Event,
    EventKind,
    Frame,
    Instr,
    Judge,
    Jump,
    Option,
    Pick,
    Ret,
    Test,
    Unit,
    UnitKind,
)
from .translate import Code, lift_condition, map_formula

__all__ = [
    "UNSET",
    "Act",
    "Blocked",
    "Branch",
    "Call",
    "Choose",
    "Config",
    "Decision",
    "Event",
    "EventKind",
    "Frame",
    "Instr",
    "Jump",
    "Judge",
    "Machine",
    "Option",
    "Pick",
    "Ret",
    "Test",
    "Unit",
    "UnitKind",
    "lift_condition",
    "map_formula",
]


class Machine:
    """A compiled program; ``options`` gives a configuration's next steps under a belief."""

    def __init__(self, program: C.ProgramDef, refine: bool = True, max_depth: int = 64):
        self.program = program
        self.refined = refine and program.mapping is not None
        self.mapping = program.mapping if self.refined else None
        self.theory = self.mapping.low if self.mapping is not None else program.theory
        self.max_depth = max_depth
        code = Code(program, self.mapping)
        self.units: list[Unit] = code.units
        self.conditions: list[C.Expr] = code.conditions
        self.main = code.main
        self._support_decidable: tuple[int, bool] | None = None  # (for how many conditions, whether)
        self._may: list[list[bool]] | None = None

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
