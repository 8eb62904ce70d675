"""Diagnostics pinned down: for small bad inputs, the code, the 1-based line and column of the first
diagnostic with that code in the named file, and a piece of its message or hint.

Each case is a small complete file set written to tmp_path and checked with ``check_paths`` (which also
runs the model checks, E7xx), or a trace loaded with ``load_trace`` against a theory of the set.
Cases marked xfail(strict=True) are known defects of dsctl; their reason says what is wrong.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from dsctl.diagnostics import Diagnostic, DsctlError, error, format_diagnostic, visible
from dsctl.lang.check import check_theory
from dsctl.lang.checks import check_paths
from dsctl.lang.loader import Loader, load_trace
from dsctl.lang.parse import parse_text
from dsctl.lang.syntax import Span
from dsctl.sources import SourceMap
from tests.conftest import DOMAINS

ROBOT = (DOMAINS / "robot" / "robot.bat").read_text(encoding="utf-8")
GOTO = (DOMAINS / "robot" / "goto.bat").read_text(encoding="utf-8")


def span_of(d: Diagnostic) -> Span:
    """The span of a diagnostic that has one."""
    assert d.span is not None, d
    return d.span


def sub(text: str, old: str, new: str) -> str:
    """``text`` with the one occurrence of ``old`` replaced (so that the table cannot drift silently)."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


# A deterministic theory: fluents may be read directly in programs.
PLACE = """\
sort Place = {near, far};
sort Color = {red, blue};
fluent At(Place);
action goto(l: Place);
[a] At(l) <-> a = goto(l) | ~exists x (a = goto(x)) & At(l);
Poss(a) <-> true;
initially forall l (At(l) <-> l = near);
"""

# A small noisy theory: move(s) intends s and really moves y, chosen by nature.
NOISY = """\
sort Dist = 0..5;
sort Step = -1..1;
fluent Loc(Dist);
action move(x: Step, nature y: Step);
[a] Loc(x) <-> exists s, y (a = move(s, y) & exists l (Loc(l) & x = l + y)) | ~exists s, y (a = move(s, y)) & Loc(x);
Poss(a) <-> true;
l(a, u) <-> exists s, y (a = move(s, y) & (y = s & u = 1 | y != s & u = 0));
initially Loc(3);
"""

# NOISY with the successor state axiom as printed in the paper: l is free on the right.
PAPER_SSA = "[a] Loc(x) <-> exists y, z (a = move(y, z) & Loc(l) & x = l + z) | ~exists y, z (a = move(y, z)) & Loc(x);"
_NOISY_LINES = NOISY.splitlines(keepends=True)
PAPER = "".join(_NOISY_LINES[:4] + [PAPER_SSA + "\n"] + _NOISY_LINES[5:])

# A program on the real robot theory (noisy, so conditions must be inside Know).
PROG = """\
theory "t.bat";
sonar();
while ~Know(exists x (Loc(x) & x <= 2)) do move(-1); sonar() done
"""

# The paper's mapping, with ASCII connectives.
MAP = """\
high "h.bat";
low "l.bat";
fluent At(l) |-> l = near & exists x (Loc(x) & x <= 2) | l = far & exists x (Loc(x) & x > 5);
action goto(x) |->
  sonar();
  if x = near then
    while ~Know(exists x (Loc(x) & x <= 2)) do move(-1); sonar() done
  elif x = far then
    while ~Know(exists x (Loc(x) & x > 5)) do move(1); sonar() done
  fi
"""


def bat(text: str) -> dict[str, str]:
    return {"t.bat": text}


def prog(text: str, theory: str = ROBOT) -> dict[str, str]:
    return {"p.golog": text, "t.bat": theory}


def mapping(text: str) -> dict[str, str]:
    return {"m.map": text, "h.bat": GOTO, "l.bat": ROBOT}


@dataclass
class Case:
    id: str
    files: dict[str, str]
    code: str
    line: int
    column: int
    text: str | None = None  # in the message, hint, notes or context
    absent: str | None = None  # must not be in the message, hint, notes or context
    forbid: str | None = None  # no diagnostic with this code at all
    in_file: str | None = None  # the file the diagnostic is in; default: the top file (or <trace>)
    trace: str | None = None  # load this trace against the theory t.bat instead of checking the files
    xfail: str | None = None
    top: str = field(default="")

    def __post_init__(self) -> None:
        self.top = self.top or next(iter(self.files))
        if self.in_file is None:
            self.in_file = "<trace>" if self.trace is not None else self.top


CASES = [
    # ------------------------------------------------------------ syntax (E100)
    Case(
        "missing-semicolon-declaration",
        bat(sub(PLACE, "fluent At(Place);", "fluent At(Place)")),
        "E100",
        3,
        17,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-between-statements",
        prog('theory "t.bat";\nsonar()\nmove(1)\n'),
        "E100",
        2,
        8,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-at-end-of-file",
        bat("sort P = {a, b};\nfluent F(P);\ninitially F(a)"),
        "E100",
        3,
        15,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-before-line-comment",
        prog('theory "t.bat";\nsonar() // sense\nsonar()\n'),
        "E100",
        2,
        8,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-before-block-comment",
        prog('theory "t.bat";\nsonar() /* sense */\nsonar()\n'),
        "E100",
        2,
        8,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-after-constant",
        bat("sort Part = {pin, cap};\ndef D(x) := x = cap\nsort Q = {q};\n"),
        "E100",
        2,
        20,
        "add ';' here",
    ),
    Case(
        "missing-semicolon-after-constant-like-keyword",
        bat("sort Part = {pin, cap};\ndef D(x) := x = pin\nsort Q = {q};\n"),
        "E100",
        2,
        20,
        "add ';' here",
    ),
    Case("misspelt-while", prog(sub(PROG, "while", "whlie")), "E100", 3, 1, "did you mean 'while'?"),
    Case("misspelt-done", prog(sub(PROG, "done", "dne")), "E100", 3, 62, "did you mean 'done'?"),
    Case(
        "misspelt-else",
        prog('theory "t.bat";\nif Know(Loc(3)) then sonar() esle sonar() fi\n'),
        "E100",
        2,
        30,
        "did you mean 'else'?",
    ),
    Case(
        "misspelt-then",
        prog('theory "t.bat";\nif Know(Loc(3)) thn sonar() fi\n'),
        "E100",
        2,
        17,
        "did you mean 'then'?",
    ),
    Case("misspelt-initially", bat(sub(PLACE, "initially", "initialy")), "E100", 7, 1, "did you mean 'initially'?"),
    Case(
        "misspelt-initially-names-the-token",
        bat(sub(PLACE, "initially", "initialy")),
        "E100",
        7,
        1,
        "unexpected 'forall'",
    ),
    Case("misspelt-fluent", bat(sub(PLACE, "fluent At", "fluen At")), "E100", 3, 1, "did you mean 'fluent'?"),
    Case("unbalanced-missing-paren", bat(sub(PLACE, "l = near);", "l = near;")), "E100", 7, 39, "expected ')'"),
    Case("unbalanced-extra-paren", bat(sub(PLACE, "l = near);", "l = near));")), "E100", 7, 40, "unexpected ')'"),
    Case("unbalanced-paren-in-program", prog(sub(PROG, "x <= 2))", "x <= 2)")), "E100", 3, 40, "unexpected 'do'"),
    Case("stray-token", bat(sub(PLACE, "true;", "true ) ;")), "E100", 6, 18, "unexpected ')'; expected ';'"),
    Case("stray-semicolon", bat(sub(PLACE, "true;", "true;;")), "E100", 6, 18, "unexpected ';'"),
    Case(
        "stray-character",
        bat(sub(PLACE, "true;", "true $;")),
        "E100",
        6,
        18,
        "unexpected character '$' (U+0024), which dsctl's languages do not use",
    ),
    Case(
        "stray-character-expected-list",
        bat(sub(PLACE, "true;", "true $;")),
        "E100",
        6,
        18,
        "unexpected character '$'",
        absent="')'",
    ),
    Case(
        "unexpected-end-of-file",
        bat(PLACE[: PLACE.index("forall") + len("forall")]),
        "E100",
        7,
        17,
        "unexpected end of file",
    ),
    Case(
        "unexpected-end-of-file-after-newline",
        prog(sub(PROG, " done\n", "\n")),
        "E100",
        3,
        61,
        "unexpected end of file",
    ),
    Case(
        "mapping-arrow",
        {"m.map": 'high "h.bat";\nlow "l.bat";\nfluent At(l) -> true;\n'},
        "E100",
        3,
        14,
        "expected '|->'",
    ),
    Case("unquoted-file-name", prog("theory t.bat;\nsonar()\n"), "E100", 1, 8, "quoted file name"),
    Case("implication-arrow-hint", bat(sub(PLACE, "true;", "true ⇒ true;")), "E100", 6, 18, "implication as '->'"),
    Case("range-bounds-not-whole", bat(sub(NOISY, "-1..1", "-1.5..1")), "E104", 2, 13, "whole numbers"),
    # ------------------------------------------------------------ unknown names (E200, E202, E401)
    Case("unknown-constant", bat(sub(PLACE, "l = near", "l = nera")), "E200", 7, 35, "did you mean 'near'?"),
    Case(
        "unknown-action-in-formula",
        bat(sub(PLACE, "(a = goto(x))", "(a = goot(x))")),
        "E200",
        5,
        44,
        "did you mean 'goto'?",
    ),
    Case("unknown-fluent-in-ssa-head", bat(sub(PLACE, "[a] At(l)", "[a] Att(l)")), "E200", 5, 5, "did you mean 'At'?"),
    Case("unknown-fluent-in-know", prog(sub(PROG, "(Loc(x)", "(Lco(x)")), "E200", 3, 23, "did you mean 'Loc'?"),
    Case(
        "unknown-constant-in-test",
        prog('theory "t.bat";\ngoto(far); ?(At(nera))\n', PLACE),
        "E200",
        2,
        17,
        "did you mean 'near'?",
    ),
    Case("unknown-sort", bat(sub(PLACE, "At(Place)", "At(Plase)")), "E202", 3, 11, "did you mean 'Place'?"),
    Case("unknown-sort-no-cascade", bat(sub(PLACE, "At(Place)", "At(Plase)")), "E202", 3, 11, forbid="E206"),
    Case(
        "unknown-sort-of-variable",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> exists x: Plce (a = goto(x));")),
        "E202",
        6,
        20,
        "did you mean 'Place'?",
    ),
    Case("unknown-action-in-program", prog(sub(PROG, "move(-1)", "mvoe(-1)")), "E401", 3, 44, "did you mean 'move'?"),
    Case("unknown-action-context", prog(sub(PROG, "move(-1)", "mvoe(-1)")), "E401", 3, 44, absent="program condition"),
    Case(
        "unknown-procedure",
        prog(
            'theory "t.bat";\nproc approach(d) while ~Know(exists x (Loc(x) & x <= d)) '
            "do move(-1); sonar() done end\nsonar(); approch(2)\n"
        ),
        "E401",
        3,
        10,
        "did you mean 'approach'?",
    ),
    Case("fluent-called-as-action", prog('theory "t.bat";\nAt(near)\n', PLACE), "E204", 2, 1, "?(At(...))"),
    # ------------------------------------------------------------ duplicates (E201, E300)
    Case(
        "duplicate-fluent",
        bat(sub(PLACE, "fluent At(Place);", "fluent At(Place);\nfluent At(Place);")),
        "E201",
        4,
        1,
        "declared twice",
    ),
    Case("duplicate-sort", bat(sub(PLACE, "sort Color", "sort Place")), "E201", 2, 1, "declared twice"),
    Case("constant-in-two-sorts", bat(sub(PLACE, "{red, blue}", "{red, near}")), "E201", 2, 14, "belongs to two sorts"),
    Case(
        "duplicate-action-parameter",
        bat(sub(PLACE, "goto(l: Place)", "goto(l: Place, l: Place)")),
        "E201",
        4,
        23,
        "declared twice",
    ),
    Case(
        "duplicate-quantified-variable",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> exists x, x (a = goto(x));")),
        "E201",
        6,
        23,
        "quantified twice",
    ),
    Case(
        "duplicate-procedure",
        prog('theory "t.bat";\nproc p(d) sonar() end\nproc p(d) sonar() end\np(1)\n'),
        "E201",
        3,
        1,
        "declared twice",
    ),
    Case(
        "duplicate-precondition-axiom",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> true;\nPoss(a) <-> false;")),
        "E300",
        7,
        1,
        "a second precondition axiom",
    ),
    Case(
        "duplicate-ssa",
        bat(sub(PLACE, "Poss(a)", "[a] At(l) <-> At(l);\nPoss(a)")),
        "E300",
        6,
        1,
        "a second successor state axiom for At",
    ),
    Case("two-initially", bat(PLACE + "initially At(far);\n"), "E300", 8, 1, "a second 'initially'"),
    Case(
        "procedure-named-like-an-action",
        prog('theory "t.bat";\nproc move(d) nil end\nmove(1)\n'),
        "E201",
        2,
        1,
        "has the name of an action of the theory",
    ),
    Case(
        "procedure-named-like-a-fluent",
        prog('theory "t.bat";\nproc Loc(d) nil end\nsonar()\n'),
        "E201",
        2,
        1,
        "has the name of a fluent of the theory",
    ),
    # ------------------------------------------------------------ arity (E205, E402)
    Case(
        "atom-arity",
        bat(sub(PLACE, "(At(l) <->", "(At(l, l) <->")),
        "E205",
        7,
        21,
        "the fluent At takes 1 argument(s), got 2",
    ),
    Case(
        "action-term-arity",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> a = goto(near, far);")),
        "E205",
        6,
        17,
        "the action goto takes 1 argument(s), got 2",
    ),
    Case(
        "action-term-without-nature",
        bat(sub(NOISY, "Poss(a) <-> true;", "Poss(a) <-> exists s (a = move(s));")),
        "E205",
        6,
        27,
        "nature's too",
    ),
    Case("ssa-head-arity", bat(sub(PLACE, "[a] At(l)", "[a] At(l, m)")), "E205", 5, 5, "takes 1 argument(s)"),
    Case("ssa-head-arity-no-cascade", bat(sub(PLACE, "[a] At(l)", "[a] At(l, m)")), "E205", 5, 5, forbid="W213"),
    Case("builtin-arity", bat(NOISY + "def D(x) := abs(x, x);\n"), "E205", 9, 13, "abs takes 1 argument(s)"),
    Case(
        "procedure-call-arity",
        prog('theory "t.bat";\nproc p(d) sonar() end\np(1, 2)\n'),
        "E205",
        3,
        1,
        "the procedure p takes 1 argument(s), got 2",
    ),
    Case(
        "nature-argument-given",
        prog(sub(PROG, "move(-1)", "move(-1, 0)")),
        "E402",
        3,
        44,
        "nature chooses y: write move(x)",
    ),
    # ------------------------------------------------------------ sorts (E206, E207, W206)
    Case(
        "enum-of-wrong-sort",
        bat(sub(PLACE, "a = goto(l) |", "a = goto(red) |")),
        "E206",
        5,
        24,
        "must be Place {near, far}, found Color",
    ),
    Case("number-for-enum", bat(sub(PLACE, "a = goto(l) |", "a = goto(3) |")), "E206", 5, 24, "found a number"),
    Case(
        "enum-for-number",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> near + 1 = 2;")),
        "E206",
        6,
        13,
        "'+' needs numbers, found Place",
    ),
    Case(
        "comparing-two-sorts",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> near = red;")),
        "E206",
        6,
        13,
        "never equal",
    ),
    Case(
        "variable-of-two-sorts",
        bat(sub(PLACE, "l = near", "l = red")),
        "E206",
        7,
        35,
        "'l' is used both as Place and as Color",
    ),
    Case(
        "number-as-formula", bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> 3;")), "E206", 6, 13, "expected a formula"
    ),
    Case(
        "sort-not-inferable",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> exists z (true);")),
        "E207",
        6,
        20,
        "cannot infer the sort",
    ),
    Case("literal-out-of-range-in-program", prog(sub(PROG, "move(-1)", "move(7)")), "W206", 3, 49, "7 is not in Step"),
    Case(
        "literal-out-of-range-in-axiom",
        bat(sub(NOISY, "Poss(a) <-> true;", "Poss(a) <-> ~Loc(9);")),
        "W206",
        6,
        18,
        "9 is not in Dist",
    ),
    # ------------------------------------------------------------ free variables, stray comma (W210, W101)
    Case("free-variable-paper-ssa", bat(PAPER), "W210", 5, 50, "'l' is free on the right"),
    Case(
        "free-variable-misspelt-true",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> tru;")),
        "W210",
        6,
        13,
        "did you mean 'true'?",
    ),
    Case(
        "stray-comma",
        bat(sub(PAPER, "exists y, z (a = move(y, z) & Loc(l)", "exists y, z, (a = move(y, z) & Loc(l)")),
        "W101",
        5,
        27,
        "stray ','",
    ),
    # ------------------------------------------------------------ axioms and the initial state
    Case(
        "ssa-constant-in-head", bat(sub(NOISY, "[a] Loc(x)", "[a] Loc(3)")), "E301", 5, 9, "must be distinct variables"
    ),
    Case(
        "ssa-head-not-an-atom",
        bat(sub(NOISY, "[a] Loc(x)", "[a] Loc(x) & Loc(x)")),
        "E301",
        5,
        5,
        "must be a fluent atom",
    ),
    Case(
        "ssa-not-an-equivalence", bat(sub(PLACE, "[a] At(l) <->", "[a] At(l) ->")), "E110", 5, 1, "[a] F(x) <-> formula"
    ),
    Case("statement-not-an-axiom", bat(sub(PLACE, "Poss(a) <-> true;", "At(near);")), "E111", 6, 1, "not an axiom"),
    Case(
        "likelihood-never-defines-u",
        bat(sub(NOISY, " & (y = s & u = 1 | y != s & u = 0)", "")),
        "E302",
        7,
        1,
        "never says what u is",
    ),
    Case(
        "no-likelihood-for-nature",
        bat(NOISY.replace(NOISY.splitlines(keepends=True)[6], "")),
        "E302",
        4,
        1,
        "gives no likelihoods",
    ),
    Case(
        "no-initially",
        bat(PLACE.replace(PLACE.splitlines(keepends=True)[6], "")),
        "E305",
        6,
        18,
        "nothing about the initial state",
    ),
    Case("empty-range", bat(sub(NOISY, "-1..1", "1..-1")), "E203", 2, 13, "write -1..1"),
    Case("fluent-in-definition", bat(PLACE + "def D(x) := At(x);\n"), "E208", 8, 13, "rigid definition"),
    Case(
        "fluent-in-oi",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> true;\noi(a, b) <-> At(near) & a = b;")),
        "E208",
        7,
        14,
        "cannot appear in the oi axiom",
    ),
    Case(
        "know-in-axiom",
        bat(sub(PLACE, "Poss(a) <-> true;", "Poss(a) <-> Know(At(near));")),
        "E210",
        6,
        13,
        "cannot appear in the precondition axiom",
    ),
    Case("recursive-definition", bat(PLACE + "def D(x) := D(x);\n"), "E211", 8, 1, "calls itself"),
    # ------------------------------------------------------------ programs and directives
    Case(
        "fluent-outside-know",
        prog(sub(PROG, "~Know(exists x (Loc(x) & x <= 2))", "~exists x (Loc(x) & x <= 2)")),
        "E400",
        3,
        18,
        "wrap the condition in Know(...)",
    ),
    Case("no-main-program", prog('theory "t.bat";\nproc p() sonar() end\n'), "E403", 2, 21, "no main program"),
    Case("unknown-theory-file", prog(sub(PROG, '"t.bat"', '"tt.bat"')), "E004", 1, 1, "did you mean 't.bat'?"),
    Case("theory-file-of-wrong-kind", prog(sub(PROG, '"t.bat"', '"p.golog"')), "E004", 1, 1, "is not a .bat file"),
    Case(
        "theory-with-errors",
        prog(PROG, sub(ROBOT, "fluent Loc(Dist);", "fluent Loc(Dst);")),
        "E005",
        1,
        1,
        "has errors",
    ),
    Case("program-without-theory", prog("sonar()\n"), "E309", 1, 1, "names no theory"),
    Case(
        "theory-file-name-too-long", prog(sub(PROG, '"t.bat"', '"' + "t" * 300 + '.bat"')), "E004", 1, 1, "cannot find"
    ),
    # ------------------------------------------------------------ mappings (E500-E503, E006)
    Case(
        "unmapped-fluent",
        mapping(MAP.replace(MAP.splitlines(keepends=True)[2], "")),
        "E500",
        9,
        5,
        "the high-level fluent At is not mapped",
    ),
    Case(
        "unmapped-action",
        mapping(MAP[: MAP.index("action goto")]),
        "E501",
        3,
        94,
        "the high-level action goto is not mapped",
    ),
    Case(
        "fluent-mapping-parameters",
        mapping(sub(MAP, "fluent At(l)", "fluent At(l, m)")),
        "E502",
        3,
        1,
        "has 1 parameter(s), the mapping gives 2",
    ),
    Case(
        "action-mapping-parameters",
        mapping(sub(MAP, "action goto(x)", "action goto(x, y)")),
        "E502",
        4,
        1,
        "has 1 parameter(s), the mapping gives 2",
    ),
    Case(
        "fluent-mapping-parameters-no-cascade",
        mapping(sub(MAP, "fluent At(l)", "fluent At(l, m)")),
        "E502",
        3,
        1,
        forbid="E500",
    ),
    Case(
        "mapping-of-unknown-fluent",
        mapping(sub(MAP, "fluent At(l)", "fluent Att(l)")),
        "E503",
        3,
        1,
        "did you mean 'At'?",
    ),
    Case("mapping-without-high", mapping(MAP.replace('high "h.bat";\n', "")), "E006", 1, 1, "no high-level theory"),
    Case(
        "mapping-unknown-low-file", mapping(sub(MAP, '"l.bat"', '"robo.bat"')), "E004", 2, 1, "cannot find 'robo.bat'"
    ),
    Case(
        "fluent-outside-know-in-mapping",
        mapping(sub(MAP, "~Know(exists x (Loc(x) & x <= 2))", "~exists x (Loc(x) & x <= 2)")),
        "E400",
        7,
        22,
        "wrap the condition in Know(...)",
    ),
    Case("nature-argument-in-mapping", mapping(sub(MAP, "move(-1)", "move(-1, 0)")), "E402", 7, 48, "nature chooses y"),
    # ------------------------------------------------------------ traces (load_trace, E600-E602)
    Case("trace-unknown-action", bat(ROBOT), "E600", 1, 11, "did you mean 'move'?", trace="sonar(3), mvoe(-1, 0)"),
    Case("trace-nature-argument-missing", bat(ROBOT), "E601", 1, 1, "nature's arguments too", trace="move(-1)"),
    Case("trace-arity-no-arguments", bat(ROBOT), "E601", 1, 1, "sonar takes 1 argument(s), got 0", trace="sonar"),
    Case(
        "trace-value-out-of-sort", bat(ROBOT), "E602", 2, 1, "9 is not a value of Step", trace="sonar(3)\nmove(-1, 9)"
    ),
    Case("trace-name-for-number", bat(ROBOT), "E602", 1, 1, "near is not a value of Reading", trace="sonar(near)"),
    Case("trace-syntax", bat(ROBOT), "E100", 1, 10, "unexpected ','", trace="sonar(3),,move(1,1)"),
    Case(
        "trace-syntax-terminal-names",
        bat(ROBOT),
        "E100",
        1,
        10,
        "unexpected ','",
        absent="_rangle",
        trace="sonar(3),,move(1,1)",
    ),
    Case("trace-long-inline", bat(ROBOT), "E600", 1, 301, "unknown action 'mvoe'", trace="sonar(3), " * 30 + "mvoe(1)"),
    # ------------------------------------------------------------ model checks (check_paths, E3xx/E7xx)
    Case(
        "initial-state-not-closed-world",
        bat(sub(NOISY, "initially Loc(3);", "initially Loc(3) | Loc(4);")),
        "E306",
        8,
        11,
        "closed-world reading",
    ),
    Case(
        "initial-value-out-of-sort",
        bat(sub(NOISY, "initially Loc(3);", "initially Loc(9);")),
        "E306",
        8,
        11,
        "9 is not in Dist",
    ),
    Case(
        "initial-weight-negative",
        bat(sub(NOISY, "initially Loc(3);", "initially { 0.5: Loc(3), -0.5: Loc(4) };")),
        "E307",
        8,
        26,
        "must be a number >= 0",
    ),
    Case(
        "likelihoods-do-not-sum-to-1",
        bat(sub(NOISY, "(y = s & u = 1 | y != s & u = 0)", "u = 0.5")),
        "E715",
        7,
        1,
        "sum to 1.5",
    ),
    Case(
        "likelihood-several-values",
        bat(sub(NOISY, "(y = s & u = 1 | y != s & u = 0)", "(u = 0.5 | u = 0.25)")),
        "E711",
        7,
        1,
        "several likelihoods",
    ),
    Case("axiom-depends-on-free-variable", bat(PAPER), "E710", 5, 1, "depends on the free variable l"),
]


def _param(case: Case) -> object:
    marks = [pytest.mark.xfail(strict=True, reason=case.xfail)] if case.xfail else []
    return pytest.param(case, id=case.id, marks=marks)


def run_case(case: Case, folder: Path, sources: SourceMap | None = None) -> list[Diagnostic]:
    for name, text in case.files.items():
        (folder / name).write_text(text, encoding="utf-8")
    if case.trace is not None:
        theory = Loader(sources=sources).theory(folder / case.top)
        with pytest.raises(DsctlError) as info:  # the input is wrong: exit status 1, not a usage error
            load_trace(case.trace, theory, sources)
        assert info.value.exit_code == 1
        return info.value.diagnostics
    _, diags = check_paths([str(folder / case.top)], sources=sources)
    return diags


def _words(d: Diagnostic) -> str:
    return "\n".join([d.message, d.hint or "", *d.notes, *d.context])


def first_with_code(case: Case, diags: list[Diagnostic]) -> Diagnostic:
    hits = [d for d in diags if d.code == case.code and d.span is not None and Path(d.span.path).name == case.in_file]
    shown = "\n".join(f"  {d.code} {d.span}: {d.message}" for d in diags)
    assert hits, f"no {case.code} in {case.in_file}; got:\n{shown}"
    return hits[0]


def test_table_is_large_enough() -> None:
    assert len(CASES) >= 40
    assert len({c.id for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_diagnostic(case: Case, tmp_path: Path) -> None:
    diags = run_case(case, tmp_path)
    d = first_with_code(case, diags)
    assert (span_of(d).line, span_of(d).column) == (case.line, case.column), format_diagnostic(d)
    if case.text is not None:
        assert case.text in _words(d), format_diagnostic(d)
    if case.absent is not None:
        assert case.absent not in _words(d), format_diagnostic(d)
    if case.forbid is not None:
        extra = [x for x in diags if x.code == case.forbid]
        assert not extra, "\n".join(format_diagnostic(x) for x in extra)


# ---------------------------------------------------------------- the domains


def _domain_files() -> list[Path]:
    return sorted(p for p in DOMAINS.rglob("*") if p.suffix in (".bat", ".golog", ".map", ".trace"))


@pytest.mark.parametrize("path", _domain_files(), ids=lambda p: str(p.relative_to(DOMAINS)))
def test_domain_file_checks(path: Path) -> None:
    """Every domain file checks without errors, except the paper's text as printed (``-as-printed``).
    (The files under broken/ are defective for verify-mapping, not for check: they must check cleanly.)"""
    loader, diags = check_paths([str(path)])
    errors = [d for d in diags if d.is_error]
    if "-as-printed" not in path.name:
        assert not errors, "\n".join(format_diagnostic(d) for d in errors)
    if any(Path(k).name == "robot-as-printed.bat" for k in loader.files):
        # The paper's Sigma_move as printed: the stray comma, l free in the Loc axiom, x free in the
        # sonar case of the likelihood axiom, and the inconsistency the free l causes.
        codes = [d.code for d in diags]
        assert "W101" in codes and codes.count("W210") >= 2 and "E710" in codes, codes
        where = {(d.code, Path(span_of(d).path).name, span_of(d).line, span_of(d).column) for d in diags if d.span}
        assert ("W101", "robot-as-printed.bat", 15, 20) in where
        assert ("W210", "robot-as-printed.bat", 15, 44) in where  # Loc(l): l is free
        assert ("W210", "robot-as-printed.bat", 20, 35) in where  # Loc(x) in the sonar case: x is free
        assert ("E710", "robot-as-printed.bat", 15, 1) in where


def test_the_as_printed_theory_is_among_the_domains() -> None:
    assert (DOMAINS / "robot" / "robot-as-printed.bat").is_file()


@pytest.mark.parametrize("path", sorted((DOMAINS / "robot").glob("*.trace")), ids=lambda p: p.name)
def test_domain_trace_loads_against_robot(path: Path) -> None:
    theory = Loader().theory(DOMAINS / "robot" / "robot.bat")
    steps = load_trace(str(path), theory)
    assert len(steps) >= 17
    assert [a.name for a, _ in steps[:2]] == ["sonar", "move"]


# ---------------------------------------------------------------- format_diagnostic

HEAD = re.compile(
    r"^(?P<path>.+):(?P<line>\d+):(?P<col>\d+): (?P<sev>error|warning)\[(?P<code>[EW]\d{3})\]: (?P<msg>.+)$"
)


def assert_formatted(d: Diagnostic, source_line: str, sources: SourceMap) -> None:
    out = format_diagnostic(d, sources=sources).splitlines()
    m = HEAD.match(out[0])
    assert m, out[0]
    assert (m["path"], int(m["line"]), int(m["col"])) == (span_of(d).path, span_of(d).line, span_of(d).column)
    assert (m["sev"], m["code"], m["msg"]) == (d.severity, d.code, d.message)
    gutter, sep, src = out[1].partition(" | ")
    assert sep and gutter.strip() == str(span_of(d).line), out[1]
    caret = out[2]
    assert caret.startswith(" " * (len(gutter) + 1) + "| "), caret
    col = caret.index("^") - (len(gutter) + len(sep))
    assert set(caret[caret.index("^") + 1 :]) <= {"~"}
    line = visible(source_line)
    if len(line) <= 160:
        assert src == line, (src, source_line)
        assert col == span_of(d).column - 1, (out[1], caret)
    else:  # a long line: the part around the caret, the caret under the same character
        assert src.strip("…") in line and len(src) <= 162, src
        assert src[col] == line[span_of(d).column - 1], (out[1], caret)


FORMAT_CASES = [c for c in CASES if not c.xfail and c.trace is None]


@pytest.mark.parametrize("case", FORMAT_CASES, ids=lambda c: c.id)
def test_format_diagnostic_shape(case: Case, tmp_path: Path) -> None:
    sources = SourceMap()
    d = first_with_code(case, run_case(case, tmp_path, sources))
    assert case.in_file is not None
    text = case.files[case.in_file]
    assert_formatted(d, text.split("\n")[span_of(d).line - 1], sources)


def test_format_diagnostic_shape_trace_and_hint() -> None:
    case = next(c for c in CASES if c.id == "trace-unknown-action")
    theory = Loader().theory(DOMAINS / "robot" / "robot.bat")
    sources = SourceMap()
    with pytest.raises(DsctlError) as info:
        load_trace(case.trace, theory, sources)  # type: ignore[arg-type]
    d = info.value.diagnostics[0]
    assert_formatted(d, case.trace, sources)  # type: ignore[arg-type]
    assert format_diagnostic(d, sources=sources).splitlines()[-1] == "     = hint: did you mean 'move'?"


def test_format_diagnostic_with_tab_and_unicode() -> None:
    sources = SourceMap()
    text = "sort P = {a};\n\tfluent F(Q);   // ∃ ≡ ¬\n"
    res = parse_text(text, "bat", "<tab>.bat", sources)
    assert res.tree is not None
    _, diags = check_theory(res.tree)  # type: ignore[arg-type]
    d = next(x for x in diags if x.code == "E202")
    assert (span_of(d).line, span_of(d).column) == (2, 11)
    assert_formatted(d, text.split("\n")[1], sources)
    text = "sort P = {a};\nfluent F(P) ≡ ¬;\n"
    d = parse_text(text, "bat", "<uni>.bat", sources).diagnostics[0]
    assert d.code == "E100" and (span_of(d).line, span_of(d).column) == (2, 13)
    assert_formatted(d, text.split("\n")[1], sources)


def test_format_diagnostic_without_span() -> None:
    assert format_diagnostic(error("E999", "something")) == "error[E999]: something"


@pytest.mark.parametrize(
    "sep",
    ["\f\n", "\r", "  // a note\u2028copied from a PDF\n", "  // \x85\n"],
    ids=["formfeed", "cr", "u2028-in-comment", "nel-in-comment"],
)
def test_format_diagnostic_quotes_the_right_line(sep: str) -> None:
    sources = SourceMap()
    text = f"sort P = {{a}};{sep}fluent F(Q);\ninitially true;\n"
    res = parse_text(text, "bat", "<sep-" + "-".join(f"{ord(c):x}" for c in sep) + ">.bat", sources)
    assert res.tree is not None, res.diagnostics
    _, diags = check_theory(res.tree)  # type: ignore[arg-type]
    d = next(x for x in diags if x.code == "E202")
    assert_formatted(d, text.split("\n")[span_of(d).line - 1], sources)


def test_every_syntax_error_of_a_theory_is_reported(tmp_path: Path) -> None:
    """After the first syntax error, the theory's other statements are still parsed (in place)."""
    (tmp_path / "t.bat").write_text(
        "sort P = {a, b};\nfluent F(P)\naction go(P);\n"
        "[a] F(x) <-> a = go(x) | F(x);\nPoss(a) <-> true &;\ninitially F(a) F(b);\n"
    )
    _, diags = check_paths([str(tmp_path / "t.bat")])
    assert [(d.code, span_of(d).line, span_of(d).column) for d in diags] == [
        ("E100", 2, 12),
        ("E100", 5, 19),
        ("E100", 6, 16),
    ]
    assert "expected a formula or a term" in diags[1].message
