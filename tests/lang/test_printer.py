"""The printer of ``dsctl show``: what it prints parses back to the same tree.

(1) every domain file parses, prints, reparses to an equal tree, and printing is idempotent;
(2) a table of tricky expressions, programs and files round-trips (some with their exact output);
(3) random syntax trees (hypothesis) of expressions, programs, theories, program files, mappings
    and traces round-trip.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.lang import syntax as S
from dsctl.lang.parse import KIND_OF_SUFFIX, parse_text
from dsctl.lang.printer import format_expr, format_file, format_program, format_trace_actions
from tests.conftest import DOMAINS

DOMAIN_FILES = sorted(p for ext in KIND_OF_SUFFIX for p in DOMAINS.rglob(f"*{ext}") if p.is_file())
PATH = "<printed>"

PROPERTY = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def parse_ok(text: str, kind: str, path: str = PATH) -> S.SourceFile:
    res = parse_text(text, kind, path)
    errors = [d.message for d in res.diagnostics if d.is_error]
    assert res.tree is not None and not errors, f"does not parse as {kind}: {errors}\n{text}"
    return res.tree


def parse_expr(text: str) -> S.Expr:
    tree = parse_ok(f"def f := {text};", "bat")
    assert isinstance(tree, S.TheoryFile)
    (item,) = tree.items
    assert isinstance(item, S.DefDecl)
    return item.body


def parse_program(text: str) -> S.Program:
    tree = parse_ok(text, "golog")
    assert isinstance(tree, S.ProgramFile) and tree.main is not None
    return tree.main


def roundtrip_expr(e: S.Expr) -> str:
    text = format_expr(e)
    assert parse_expr(text) == e, text
    return text


def roundtrip_program(p: S.Program) -> str:
    text = format_program(p)
    assert parse_program(text) == p, text
    return text


def roundtrip_file(tree: S.SourceFile, kind: str) -> str:
    text = format_file(tree)
    again = parse_ok(text, kind, tree.path)
    assert again == tree, text
    assert format_file(again) == text
    return text


# ---------------------------------------------------------------- (1) the domain files


def test_domain_files_found() -> None:
    assert {p.suffix for p in DOMAIN_FILES} == set(KIND_OF_SUFFIX)


@pytest.mark.parametrize("path", DOMAIN_FILES, ids=lambda p: str(p.relative_to(DOMAINS)))
def test_domain_file_roundtrip(path: Path) -> None:
    kind = KIND_OF_SUFFIX[path.suffix]
    tree = parse_ok(path.read_text(encoding="utf-8"), kind, str(path))
    text = format_file(tree)
    again = parse_ok(text, kind, str(path))
    assert again == tree
    assert format_file(again) == text  # idempotent


# ---------------------------------------------------------------- (2) tricky cases

# (source, how it prints, or None when only the round trip is checked)
EXPRESSIONS = [
    ("a | b & c", "a ∨ b ∧ c"),
    ("(a | b) & c", "(a ∨ b) ∧ c"),
    ("(a & b) & (c & d)", "a ∧ b ∧ c ∧ d"),
    ("a -> b -> c", "a ⊃ b ⊃ c"),
    ("(a -> b) -> c", "(a ⊃ b) ⊃ c"),
    ("a <-> b <-> c", "a ≡ b ≡ c"),
    ("a <-> (b <-> c)", "a ≡ (b ≡ c)"),
    ("(a <-> b) -> c | d", "(a ≡ b) ⊃ c ∨ d"),
    ("~a = b", "¬a = b"),
    ("~~(a & b)", "¬¬(a ∧ b)"),
    ("x - -1", "x - -1"),
    ("x - (-1)", "x - -1"),
    ("--1", "--1"),
    ("-(1)", "-1"),
    ("-(x + 1) * -y", "-(x + 1) * -y"),
    ("x - (y - z)", "x - (y - z)"),
    ("x - y - z", "x - y - z"),
    ("x / (y * z)", "x / (y * z)"),
    ("-.8 + .8 * 1.0", "-.8 + .8 * 1.0"),
    ("exists x (F(x)) & G", "∃x (F(x)) ∧ G"),
    ("exists x. F(x) & G", "∃x (F(x) ∧ G)"),
    ("~exists x, y (F(x, y)) | G", "¬∃x, y (F(x, y)) ∨ G"),
    ("exists x (F(x) & exists x (G(x)))", "∃x (F(x) ∧ ∃x (G(x)))"),
    ("forall x: Dist, y (x = y -> forall y: Step (x < y))", "∀x: Dist, y (x = y ⊃ ∀y: Step (x < y))"),
    ("exists x (a) = b", "∃x (a = b)"),
    ("(exists x (a)) = b", "(∃x (a)) = b"),
    ("exists x, (F(x))", "∃x (F(x))"),
    ("a < b <= c", "a < b ∧ b ≤ c"),
    ("(a < b) = c", "(a < b) = c"),
    ("a != b & a >= c", "a ≠ b ∧ a ≥ c"),
    ("if a then b elif c then d else e", "if a then b elif c then d else e"),
    ("if a then b else if c then d else e", "if a then b else if c then d else e"),
    (
        "if (if a then b else c) then (if d then e else f) else g",
        "if (if a then b else c) then (if d then e else f) else g",
    ),
    ("1 + (if a then b else c) = 2", "1 + (if a then b else c) = 2"),
    ("Θ(if a then b else c, .1)", "Θ(if a then b else c, .1)"),
    ("B(F(x) : .5)", "B(F(x)) = .5"),
    ("Know(a | b) & E(x) > 2", "Know(a ∨ b) ∧ E(x) > 2"),
    ("f() = g & true | false", "f() = g ∧ true ∨ false"),
    ("a' = a''", "a' = a''"),
]

PROGRAMS = [
    ("(a(); b())*", "(a(); b())*"),
    ("a(); (b() | c()); d()", "a();\n(b() | c());\nd()"),
    ("a(); b() | c()", "a(); b() | c()"),
    ("(a() | b()) | c()", "a() | b() | c()"),
    ("a(); (b(); c())", "a();\nb();\nc()"),
    ("pi x: S. (a(x); b())", "π x: S. (a(x); b())"),
    ("(pi x. a(x))*", "(π x. a(x))*"),
    ("pi x. a(x)*", "π x. a(x)*"),
    ("pi x, y. pi z. a(x, y, z); b()", "π x, y. π z. a(x, y, z);\nb()"),
    ("(a()*)*", "(a()*)*"),
    ("a", "a()"),
    ("if a then b() fi", "if a then\n  b()\nfi"),
    ("if a then nil else ?(b | c) fi", "if a then\n  nil\nelse\n  ?(b ∨ c)\nfi"),
    (
        "while a do while b do c(); d() done done",
        "while a do\n  while b do\n    c();\n    d()\n  done\ndone",
    ),
    ("if a then if b then c() fi elif d then e() else f() fi", None),
    ("(while a do b() done)*; c()", None),
    ("(while a do b() done | c()); d()", None),
    ("pi x. (while a do b() done; c())", None),
    ("pi x. while a do b() done*", None),
    ("?(if a then b else c)", None),
    ("while if a then b else c do d() done", "while (if a then b else c) do\n  d()\ndone"),
    ("sonar(); while ~Know(exists x (Loc(x) & x <= 2)) do move(-1); sonar() done", None),
]

FILES = [
    (
        "bat",
        """sort D = -10..-2; sort P = {a, b, -1, 2}; sort Q = {}; sort A = D;
        fluent F; fluent G(D, P); fluent H(x: D); fluent loc: D; fluent f(D): P;
        action noop; action m(D, nature y: D, nature P);
        def c = 3; rigid g(u) := if u = 1 then .5 else 0;
        [a] loc(x) = y <-> a = m(y) | loc(x) = y & ~exists z (a = m(z));
        Poss(a) <-> true;  l(a, u) <-> u = 1;  oi(a, b) <-> a = b;
        l(m(x, y)) = (if x = y then .6 else .4);  □l(noop()) = 1;
        initially F & forall x (G(x, a) <-> x = 3);
        initially uniform { H(x) for x in 2..4 for y in {a, b}, G(1, b) for z in D, };
        initially { .7: H(3), 0.3: H(4) for x in P };""",
    ),
    ("bat", "initially {if a then .5 else .25: F};"),
    (
        "golog",
        """theory "robot.bat"; mapping "goto.map";
        proc approach(d) while ~Know(exists x (Loc(x) & x <= d)) do move(-1); sonar() done end;
        proc noop() nil end
        proc choose(x: P, y) pi z: P. (goto(z); ?(z = x)) | goto(y) end
        approach(2); noop()""",
    ),
    ("golog", 'theory "x.bat";'),
    ("golog", ""),
    (
        "map",
        """high "goto.bat"; low "robot.bat";
        fluent At(l) |-> l = near & exists x (Loc(x) & x <= 2) | l = far;
        fluent Z |-> true;
        action goto(x: Place) |-> sonar(); if x = near then move(-1) fi
        action stay |-> nil;
        action pick(x, y) |-> a() | b(); c()""",
    ),
    ("trace", "z = <sonar(3), move(-1, 0), look(near), go(.5), stop, halt()>"),
    ("trace", "⟨⟩"),
]


@pytest.mark.parametrize(("source", "printed"), EXPRESSIONS, ids=[s for s, _ in EXPRESSIONS])
def test_tricky_expression(source: str, printed: str | None) -> None:
    e = parse_expr(source)
    text = roundtrip_expr(e)
    if printed is not None:
        assert text == printed


@pytest.mark.parametrize(("source", "printed"), PROGRAMS, ids=[s for s, _ in PROGRAMS])
def test_tricky_program(source: str, printed: str | None) -> None:
    p = parse_program(source)
    text = roundtrip_program(p)
    if printed is not None:
        assert text == printed


@pytest.mark.parametrize(("kind", "source"), FILES, ids=[f"{k}-{i}" for i, (k, _) in enumerate(FILES)])
def test_tricky_file(kind: str, source: str) -> None:
    roundtrip_file(parse_ok(source, kind), kind)


def test_bad_axioms_are_printed_as_formulas() -> None:
    source = "Poss(m(a)) <-> true; [a] F; x = 1;"
    tree = parse_text(source, "bat", PATH).tree
    assert tree is not None and all(isinstance(i, S.BadAxiom) for i in tree.items)  # type: ignore[union-attr]
    text = format_file(tree)
    assert parse_text(text, "bat", PATH).tree == tree
    assert text == "Poss(m(a)) ≡ true;\n\nF;\n\nx = 1;\n"


def test_numbers_without_text() -> None:
    e = S.And((S.Compare("=", S.Name("x"), S.Num(Fraction(1, 4))), S.Compare("<", S.Num(-3), S.Num(7))))
    assert roundtrip_expr(e) == "x = 0.25 ∧ -3 < 7"
    assert roundtrip_expr(S.Num(Fraction(-5, 2))) == "-2.5"
    assert roundtrip_expr(S.Neg(S.Num(-2))) == "--2"


def test_long_axiom_breaks_before_or() -> None:
    parts = " | ".join(f"a = move{i}(x, y) & Loc(x) & u = {i}" for i in range(4))
    tree = parse_ok(f"l(a, u) <-> {parts};", "bat")
    text = roundtrip_file(tree, "bat")
    lines = text.splitlines()
    assert len(lines) == 4 and all(line.lstrip().startswith("∨ ") for line in lines[1:])
    assert lines[1].index("∨") == lines[0].index("≡")


def test_format_program_indent() -> None:
    p = parse_program("a(); while b do c() done")
    assert format_program(p, 4) == "    a();\n    while b do\n      c()\n    done"


def test_trace_actions() -> None:
    actions = (S.TraceAction("sonar", (3,)), S.TraceAction("move", (-1, Fraction(1, 2), "near")))
    assert format_trace_actions(actions) == "⟨sonar(3), move(-1, 0.5, near)⟩"
    long = S.TraceFile(PATH, tuple(S.TraceAction("sonar", (i,)) for i in range(60)))
    text = roundtrip_file(long, "trace")
    assert len(text.splitlines()) > 1


# ---------------------------------------------------------------- (3) random trees

# Names that are no keyword of any of the languages.
NAMES = st.sampled_from(["a", "b", "x", "y", "F", "G", "Θ", "a'", "Know", "B"])
SORTS = st.sampled_from(["D", "P"])
INT = st.integers(0, 30)
DECIMALS = [(".8", Fraction(4, 5)), ("0.5", Fraction(1, 2)), ("1.0", Fraction(1)), ("2.25", Fraction(9, 4))]


@st.composite
def numbers(draw: st.DrawFn) -> S.Num:
    value: int | Fraction
    if draw(st.booleans()):
        n = draw(INT)
        text, value = str(n), n
    else:
        text, value = draw(st.sampled_from(DECIMALS))
    negative = draw(st.booleans()) and value != 0
    if negative:
        text, value = "-" + text, -value
    if draw(st.integers(0, 4)) == 0:
        text = ""  # made by a program, not read: printed from its value
    return S.Num(value, text)


def _positive_literal(e: S.Expr) -> bool:
    """``-(3)`` reads as the literal -3, so Neg of a non-negative literal has no text of its own."""
    return isinstance(e, S.Num) and not (e.text or str(e.value)).startswith("-")


def _tuple_of(children: st.SearchStrategy, min_size: int, max_size: int) -> st.SearchStrategy:
    return st.lists(children, min_size=min_size, max_size=max_size).map(tuple)


def _flat(cls: type, children: st.SearchStrategy) -> st.SearchStrategy:
    """n-ary nodes as the parser makes them: at least two parts, none of the same kind."""
    return _tuple_of(children.filter(lambda c: not isinstance(c, cls)), 2, 3).map(cls)


VARDECLS = _tuple_of(st.builds(S.VarDecl, NAMES, st.none() | SORTS), 1, 2)


def expressions(max_leaves: int = 12) -> st.SearchStrategy:
    leaves = st.one_of(NAMES.map(S.Name), numbers(), st.booleans().map(S.Bool))

    def extend(children: st.SearchStrategy) -> st.SearchStrategy:
        return st.one_of(
            st.builds(S.App, NAMES, _tuple_of(children, 0, 2)),
            children.filter(lambda c: not _positive_literal(c)).map(S.Neg) | children.map(S.Not),
            st.builds(S.BinOp, st.sampled_from("+-*/"), children, children),
            st.builds(S.Compare, st.sampled_from(["=", "!=", "<", "<=", ">", ">="]), children, children),
            _flat(S.And, children),
            _flat(S.Or, children),
            st.builds(S.Implies, children, children),
            st.builds(S.Iff, children, children),
            st.builds(S.Quant, st.sampled_from(["exists", "forall"]), VARDECLS, children),
            st.builds(S.Cond, _tuple_of(st.tuples(children, children), 1, 2), children),
        )

    return st.recursive(leaves, extend, max_leaves=max_leaves)


SMALL_EXPRS = expressions(4)


def programs() -> st.SearchStrategy:
    leaves = st.one_of(
        st.just(S.Nil()),
        SMALL_EXPRS.map(S.Test),
        st.builds(S.Call, NAMES, _tuple_of(SMALL_EXPRS, 0, 2)),
    )

    def extend(children: st.SearchStrategy) -> st.SearchStrategy:
        return st.one_of(
            _flat(S.Seq, children),
            _flat(S.Choice, children),
            children.map(S.Star) | st.builds(S.Pi, VARDECLS, children),
            st.builds(S.If, _tuple_of(st.tuples(SMALL_EXPRS, children), 1, 2), st.none() | children),
            st.builds(S.While, SMALL_EXPRS, children),
        )

    return st.recursive(leaves, extend, max_leaves=10)


SORT_BODIES = st.one_of(
    st.builds(S.RangeSort, st.integers(-5, 5), st.integers(-5, 5)),
    _tuple_of(st.one_of(NAMES, st.integers(-3, 3)), 0, 3).map(S.EnumSort),
    SORTS.map(S.AliasSort),
)
PARAMS = _tuple_of(st.builds(S.Param, SORTS, st.none() | NAMES), 0, 2)
ACTION_PARAMS = _tuple_of(st.builds(S.Param, SORTS, st.none() | NAMES, st.booleans()), 0, 3)
ALTERNATIVE_FORMULAS = expressions(6)
GENERATORS = _tuple_of(st.builds(S.Generator, NAMES, SORT_BODIES), 0, 2)


@st.composite
def initially(draw: st.DrawFn) -> S.Initially:
    kind = draw(st.sampled_from(["known", "uniform", "weighted"]))
    if kind == "known":
        return S.Initially(kind, (S.Alternative(draw(ALTERNATIVE_FORMULAS)),))
    n = draw(st.integers(1, 3))
    alts = tuple(
        S.Alternative(
            draw(ALTERNATIVE_FORMULAS),
            draw(SMALL_EXPRS) if kind == "weighted" else None,
            draw(GENERATORS),
        )
        for _ in range(n)
    )
    return S.Initially(kind, alts)


AXIOM_BODIES = expressions(8)
THEORY_ITEMS = st.one_of(
    st.builds(S.SortDecl, NAMES, SORT_BODIES),
    st.builds(S.FluentDecl, NAMES, PARAMS, st.none() | SORTS),
    st.builds(S.ActionDecl, NAMES, ACTION_PARAMS),
    st.builds(S.DefDecl, NAMES, _tuple_of(NAMES, 0, 3), AXIOM_BODIES),
    st.builds(S.SuccessorStateAxiom, NAMES, SMALL_EXPRS, AXIOM_BODIES),
    st.builds(S.PreconditionAxiom, NAMES, AXIOM_BODIES),
    st.builds(S.LikelihoodAxiom, NAMES, NAMES, AXIOM_BODIES),
    st.builds(S.LikelihoodEquation, st.builds(S.App, NAMES, _tuple_of(SMALL_EXPRS, 0, 2)), AXIOM_BODIES),
    st.builds(S.OIAxiom, NAMES, NAMES, AXIOM_BODIES),
    initially(),
)
DIRECTIVE_TARGETS = st.sampled_from(["robot.bat", "goto.map", "a b/c.bat", ""])
PROGS = programs()


@st.composite
def program_files(draw: st.DrawFn) -> S.ProgramFile:
    directives = draw(
        _tuple_of(st.builds(S.Directive, st.sampled_from(["theory", "mapping"]), DIRECTIVE_TARGETS), 0, 2)
    )
    procs = draw(
        _tuple_of(
            st.builds(S.ProcDecl, NAMES, _tuple_of(st.builds(S.VarDecl, NAMES, st.none() | SORTS), 0, 2), PROGS), 0, 2
        )
    )
    return S.ProgramFile(PATH, directives, procs, draw(st.none() | PROGS))


@st.composite
def mapping_files(draw: st.DrawFn) -> S.MappingFile:
    directives = draw(_tuple_of(st.builds(S.Directive, st.sampled_from(["high", "low"]), DIRECTIVE_TARGETS), 0, 2))
    params = _tuple_of(st.builds(S.VarDecl, NAMES, st.none() | SORTS), 0, 2)
    fluents = draw(_tuple_of(st.builds(S.FluentMapping, NAMES, params, AXIOM_BODIES), 0, 2))
    actions = draw(_tuple_of(st.builds(S.ActionMapping, NAMES, params, PROGS), 0, 2))
    return S.MappingFile(PATH, directives, fluents, actions)


TRACE_VALUES = st.one_of(st.integers(-20, 20), st.sampled_from([v for _, v in DECIMALS]).map(Fraction), NAMES)
TRACE_ACTIONS = _tuple_of(st.builds(S.TraceAction, NAMES, _tuple_of(TRACE_VALUES, 0, 3)), 0, 30)


@PROPERTY
@given(expressions())
def test_random_expression_roundtrip(e: S.Expr) -> None:
    roundtrip_expr(e)


@PROPERTY
@given(PROGS)
def test_random_program_roundtrip(p: S.Program) -> None:
    roundtrip_program(p)


@PROPERTY
@given(_tuple_of(THEORY_ITEMS, 0, 5))
def test_random_theory_roundtrip(items: tuple[S.TheoryItem, ...]) -> None:
    roundtrip_file(S.TheoryFile(PATH, items), "bat")


@PROPERTY
@given(program_files())
def test_random_program_file_roundtrip(tree: S.ProgramFile) -> None:
    roundtrip_file(tree, "golog")


@PROPERTY
@given(mapping_files())
def test_random_mapping_roundtrip(tree: S.MappingFile) -> None:
    roundtrip_file(tree, "map")


@PROPERTY
@given(TRACE_ACTIONS)
def test_random_trace_roundtrip(actions: tuple[S.TraceAction, ...]) -> None:
    roundtrip_file(S.TraceFile(PATH, actions), "trace")
    line = format_trace_actions(actions)
    tree = parse_ok(line, "trace")
    assert isinstance(tree, S.TraceFile) and tree.actions == actions
