"""Translating a Golog program into instructions (``instructions.Unit``): the main program, each
procedure and, for a high-level program with a mapping, each refinement, with each high-level
action replaced by a call of its refinement and each condition phi by Know(m(phi)).
"""

from __future__ import annotations

from typing import assert_never

from .. import core as C
from ..diagnostics import ModelError, error
from .instructions import Act, Branch, Call, Choose, Instr, Jump, Pick, Ret, Test, Unit, UnitKind


class Code:
    """A program's units of instructions, which of them is the main program, and every condition
    (and action or call argument) that is decided against the belief."""

    def __init__(self, program: C.ProgramDef, mapping: C.MappingDef | None):
        self.mapping = mapping
        self.units: list[Unit] = []
        self.conditions: list[C.Expr] = []
        self._proc_units: dict[str, int] = {}
        self._refine_units: dict[str, int] = {}
        lifted = mapping is not None
        self.main = self._new_unit("main", "main", ())
        for name, proc in program.procs.items():
            self._proc_units[name] = self._new_unit(name, "proc", proc.params)
        if mapping is not None:
            for name, entry in mapping.actions.items():
                u = self._new_unit(name, "refine", entry.params)
                self.units[u].hl_action = entry.action
                self._refine_units[name] = u
        self._compile_unit(self.main, program.main, lifted=lifted)
        for name, proc in program.procs.items():
            assert proc.body is not None
            self._compile_unit(self._proc_units[name], proc.body, lifted=lifted)
        if mapping is not None:
            for name, entry in mapping.actions.items():
                self._compile_unit(self._refine_units[name], entry.program, lifted=False)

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
