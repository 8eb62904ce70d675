"""Every construct of the syntax, one sample each: it parses, prints, reparses to the same tree, and
checks. The tables are keyed by the classes of the unions, so a construct added to ``S.Program`` or
``S.Expr`` without a sample (and so, usually, without a printer case or a checker case) fails here;
and every resolved program class must come out of one of the samples."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path
from typing import get_args

import pytest

from dsctl import core as C
from dsctl.lang import syntax as S
from dsctl.lang.loader import Loader
from dsctl.lang.parse import parse_text
from dsctl.lang.printer import format_file
from dsctl.lang.syntax.base import node_fields
from tests.conftest import ROBOT, ROOT

# Programs on the robot of the paper (noisy: conditions on the state stand inside Know).
HEADER = f'theory "{ROBOT / "robot.bat"}";\nproc twice() sonar(); sonar() end\n'
NEAR = "Know(∃x (Loc(x) ∧ x ≤ 2))"

PROGRAMS: dict[type, str] = {
    S.Nil: "nil",
    S.Test: f"?({NEAR})",
    S.Call: "twice(); move(1)",
    S.Seq: "sonar(); move(1)",
    S.Choice: "sonar() | move(1)",
    S.Star: "sonar()*",
    S.Pi: "pi s: Step. move(s)",
    S.If: f"if {NEAR} then sonar() elif ¬{NEAR} then nil else move(1) fi",
    S.While: f"while ¬{NEAR} do move(−1); sonar() done",
}

# Conditions, tested in  if <condition> then sonar() fi.
EXPRESSIONS: dict[type, str] = {
    S.Name: NEAR,
    S.Num: NEAR,
    S.Bool: "true",
    S.App: NEAR,
    S.Neg: "Know(∃x (Loc(x) ∧ −x < 0))",
    S.BinOp: "Know(∃x (Loc(x) ∧ x + 1 > 3))",
    S.Compare: NEAR,
    S.Not: f"¬{NEAR}",
    S.And: NEAR,
    S.Or: "Know(∃x (Loc(x) ∧ (x < 2 ∨ x > 5)))",
    S.Implies: "Know(∀x (Loc(x) → x > 0))",
    S.Iff: "Know(∀x (Loc(x) ≡ x = 3))",
    S.Quant: NEAR,
    S.Cond: "Know(∃x (Loc(x) ∧ (if x > 2 then 1 else 0) = 1))",
}


CORE_NODES = (*get_args(C.Expr), *get_args(C.Prog))


def nodes(value: object) -> Iterator[object]:
    """Every node below ``value`` (syntax or core), through dataclass fields and tuples."""
    if isinstance(value, (tuple, list)):
        for v in value:
            yield from nodes(v)
    elif isinstance(value, S.Node):
        yield value
        for nf in node_fields(value):
            if nf.name != "span":
                yield from nodes(getattr(value, nf.name))
    elif isinstance(value, CORE_NODES):  # (core nodes are not dataclasses: their fields are their match args)
        yield value
        for name in type(value).__match_args__:
            if name != "span":
                yield from nodes(getattr(value, name))
    elif dataclasses.is_dataclass(value) and not isinstance(value, (type, S.Span)):
        yield value
        for f in dataclasses.fields(value):
            if f.name != "span":
                yield from nodes(getattr(value, f.name))


def roundtrip(text: str, tmp_path: Path, cls: type) -> C.ProgramDef:
    """Parse ``text`` as a program, find ``cls`` in it, print it, reparse it to the same tree, check it."""
    res = parse_text(text, "golog", "sample.golog")
    assert res.ok and res.tree is not None, [d.message for d in res.diagnostics]
    assert any(isinstance(n, cls) for n in nodes(res.tree)), f"the sample has no {cls.__name__}"
    printed = format_file(res.tree)
    again = parse_text(printed, "golog", "sample.golog")
    assert again.ok and again.tree == res.tree, printed
    path = tmp_path / "sample.golog"
    path.write_text(printed, encoding="utf-8")
    return Loader().program(path)


@pytest.mark.parametrize("cls", get_args(S.Program), ids=lambda c: c.__name__)
def test_every_program_construct_parses_prints_and_checks(cls: type, tmp_path: Path) -> None:
    assert cls in PROGRAMS, f"no sample program for {cls.__name__}: add one to PROGRAMS"
    roundtrip(HEADER + PROGRAMS[cls] + "\n", tmp_path, cls)


@pytest.mark.parametrize("cls", get_args(S.Expr), ids=lambda c: c.__name__)
def test_every_expression_construct_parses_prints_and_checks(cls: type, tmp_path: Path) -> None:
    assert cls in EXPRESSIONS, f"no sample condition for {cls.__name__}: add one to EXPRESSIONS"
    roundtrip(HEADER + f"if {EXPRESSIONS[cls]} then sonar() fi\n", tmp_path, cls)


def test_every_resolved_program_construct_comes_from_a_sample(tmp_path: Path) -> None:
    seen: set[type] = set()
    for cls, text in PROGRAMS.items():
        prog = roundtrip(HEADER + text + "\n", tmp_path, cls)
        bodies = [prog.main] + [p.body for p in prog.procs.values() if p.body is not None]
        seen |= {type(n) for n in nodes(bodies)}
    missing = [c.__name__ for c in get_args(C.Prog) if c not in seen]
    assert not missing, f"no sample resolves to {missing}"


# Core formulas the samples above do not resolve to, each from a condition of its own (tested in
# ``if <condition> then sonar() fi`` over the robot) or, for what only a theory says, from a theory.
CORE_CONDITIONS: dict[type, str] = {
    C.IffF: "Know(∃x (Loc(x) ≡ x = 3))",  # under ∀, ≡ is negated into ∧ and ∨
    C.Builtin: "Know(∃x (Loc(x) ∧ abs(x − 3) ≤ 1))",
    C.DefCall: "Know(∃x (Loc(x) ∧ Θ(x, 3, 1, 0) = 1))",
    C.Bel: "B(Loc(3)) ≥ 0.5",
    C.Expect: "E(if Loc(3) then 1 else 0) ≥ 0.5",
}
CORE_THEORIES: dict[type, str] = {
    C.ActionTerm: "domains/robot/robot.bat",  # Poss(a) ≡ ∃x (a = move(x) ...)
    C.FluentValue: "domains/textbook/loc.bat",  # the functional fluent loc
}


def test_every_resolved_expression_construct_comes_from_a_sample(tmp_path: Path) -> None:
    """The twin of the program test for core formulas: a core class no sample resolves to (one the
    checker makes and nothing here exercises) fails. C.Mapped is made when a high-level condition is
    read through a mapping (semantics/translate), not by the checker: it comes from a high-level test read through goto.map."""
    from dsctl.semantics.translate import lift_condition

    seen: set[type] = set()
    for cls, text in PROGRAMS.items():
        prog = roundtrip(HEADER + text + "\n", tmp_path, cls)
        seen |= {type(n) for n in nodes([prog.main, *(p.body for p in prog.procs.values())])}
    for cls, text in {**EXPRESSIONS, **CORE_CONDITIONS}.items():
        wanted = cls if cls in EXPRESSIONS else S.Node
        prog = roundtrip(HEADER + f"if {text} then sonar() fi\n", tmp_path, wanted)
        made = {type(n) for n in nodes(prog.main)}
        assert cls in EXPRESSIONS or cls in made, f"the sample for {cls.__name__} does not resolve to it"
        seen |= made
    for cls, path in CORE_THEORIES.items():
        made = {type(n) for n in nodes(Loader().theory(ROOT / path))}
        assert cls in made, f"{path} does not resolve to {cls.__name__}"
        seen |= made
    high = tmp_path / "high.golog"
    high.write_text(f'mapping "{ROOT / "domains/robot/goto.map"}";\ngoto(near); ?(At(near))\n', encoding="utf-8")
    refined = Loader().program(high)
    assert refined.mapping is not None
    tests = [n.cond for n in nodes(refined.main) if isinstance(n, C.PTest) and C.mentions_fluents(n.cond)]
    lifted = [lift_condition(t, refined.mapping) for t in tests]
    assert lifted, "the high-level program has no condition to read through its mapping"
    seen |= {type(n) for n in nodes(lifted)}
    missing = [c.__name__ for c in get_args(C.Expr) if c not in seen]
    assert not missing, f"no sample resolves to {missing}: add one to CORE_CONDITIONS or CORE_THEORIES"
