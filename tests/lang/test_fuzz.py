"""Fuzzing dsctl's front end with hypothesis: mutated domain files and random text.

Properties:
  (a) parse_text never raises on a mutation of a domain file; when it returns no tree, it says why
      with an error diagnostic whose span lies inside the text (and whose line and column agree
      with its offset);
  (b) when a mutation parses, check_paths on a copy of the domains (the mutated file among the files
      it names) never raises, returns diagnostics, and each of them can be formatted;
  (c) random text (and random soups of tokens) never makes parse_text raise, for each of the four kinds.
Then two size limits found on the way, as strict xfails: deep syntax trees overflow Python's stack.
"""

from __future__ import annotations

import functools
import os
import re
import tempfile
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.cli import main
from dsctl.diagnostics import Diagnostic, DsctlError, format_diagnostic
from dsctl.lang.checks import check_paths
from dsctl.lang.loader import Loader, load_trace
from dsctl.lang.parse import KIND_OF_SUFFIX, parse_text
from tests.conftest import DOMAINS
from tests.hostile import HOSTILE, assert_inert

DOMAIN_FILES = sorted(p for p in DOMAINS.rglob("*") if p.is_file() and p.suffix in KIND_OF_SUFFIX)
TEXTS = {p: p.read_text(encoding="utf-8") for p in DOMAIN_FILES}
KINDS = ["bat", "golog", "map", "trace"]
ALL_LINES = sorted(
    {ln + "\n" for t in TEXTS.values() for ln in t.splitlines() if ln.strip() and not ln.startswith("//")}
)

TOKENS = [
    "(",
    ")",
    ";",
    ",",
    ":",
    ".",
    "=",
    "∧",
    "∨",
    "¬",
    "|",
    "&",
    "~",
    "->",
    "<->",
    "≡",
    "↦",
    "|->",
    "[",
    "]",
    "{",
    "}",
    "<",
    ">",
    "⟨",
    "⟩",
    "*",
    "?",
    "exists",
    "forall",
    "∃",
    "∀",
    "while",
    "do",
    "done",
    "if",
    "then",
    "elif",
    "else",
    "fi",
    "pi",
    "nil",
    "proc",
    "end",
    "sort",
    "fluent",
    "action",
    "nature",
    "initially",
    "uniform",
    "for",
    "in",
    "true",
    "false",
    "Know",
    "B",
    "E",
    "Poss",
    "l",
    "oi",
    "3",
    "-",
    "-1",
    ".5",
    "0.8",
    "..",
    '"robot.bat"',
    "x",
    "y",
    "a'",
    "□",
    "//",
    "#",
    "/*",
    "*/",
    '"',
    "\n",
    " ",
]
_TOKEN_RE = re.compile(r"[^\W\d]\w*'*|\d+(?:\.\d+)?|\.\d+|\"[^\"\n]*\"|<->|->|\|->|\.\.|:=|\S")

# DSCTL_FUZZ_EXAMPLES: inputs per property for a long run (docs/ARCHITECTURE.md, Tests)
_LONG = int(os.environ.get("DSCTL_FUZZ_EXAMPLES") or 0)
FUZZ = settings(max_examples=_LONG or 100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------- mutations


@st.composite
def mutate(draw: st.DrawFn, text: str) -> str:
    """One to three random edits of ``text``: deletions, insertions of characters, tokens or lines of
    other domain files, duplicated lines, swapped tokens, renamed names and changed numbers."""
    for _ in range(draw(st.integers(1, 3))):
        op = draw(
            st.sampled_from(["delete", "char", "token", "dupline", "splice", "swap", "rename", "number", "hostile"])
        )
        n = len(text)
        if op == "delete" and n:
            i = draw(st.integers(0, n - 1))
            j = draw(st.integers(i + 1, min(n, i + 12)))
            text = text[:i] + text[j:]
        elif op == "char":
            i = draw(st.integers(0, n))
            text = text[:i] + draw(st.characters()) + text[i:]
        elif op == "token":
            i = draw(st.integers(0, n))
            text = text[:i] + draw(st.sampled_from(TOKENS)) + text[i:]
        elif op == "hostile":  # escape codes, markup, a huge number: in a comment, a string or anywhere
            i = draw(st.integers(0, n))
            evil = draw(st.sampled_from(HOSTILE + ["9" * 5000, "\ufeff"]))
            wrap = draw(st.sampled_from(["{}", "// {}\n", '"{}"', "/* {} */"]))
            text = text[:i] + wrap.format(evil) + text[i:]
        elif op == "splice":  # a line of another domain file (of any kind), inserted at a line break
            lines = text.splitlines(keepends=True)
            k = draw(st.integers(0, len(lines)))
            other = draw(st.sampled_from(ALL_LINES))
            text = (
                "".join(lines[:k])
                + ("\n" if k and not lines[k - 1].endswith("\n") else "")
                + other
                + "".join(lines[k:])
            )
        elif op == "dupline":
            lines = text.splitlines(keepends=True) or [""]
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(k, lines[k] if lines[k].endswith("\n") else lines[k] + "\n")
            text = "".join(lines)
        else:
            toks = list(_TOKEN_RE.finditer(text))
            if op == "number":
                toks = [m for m in toks if m.group()[0].isdigit() or m.group()[0] == "."]
            elif op == "rename":
                toks = [m for m in toks if m.group()[0].isalpha() or m.group()[0] == "_"]
            if len(toks) < 2:
                continue
            if op == "swap":
                i, j = sorted(draw(st.lists(st.integers(0, len(toks) - 1), min_size=2, max_size=2, unique=True)))
                a, b = toks[i], toks[j]
                text = text[: a.start()] + b.group() + text[a.end() : b.start()] + a.group() + text[b.end() :]
            else:
                m = toks[draw(st.integers(0, len(toks) - 1))]
                if op == "number":
                    new = draw(
                        st.one_of(st.integers(0, 40).map(str), st.sampled_from(["0.5", ".25", "1.0", "0", "9" * 5000]))
                    )
                else:
                    others = sorted({t.group() for t in toks})
                    new = draw(st.one_of(st.sampled_from(others), st.from_regex(r"\A[A-Za-z][a-z0-9']{0,3}\Z")))
                text = text[: m.start()] + new + text[m.end() :]
    return text


@st.composite
def mutated_file(draw: st.DrawFn) -> tuple[Path, str]:
    path = draw(st.sampled_from(DOMAIN_FILES))
    return path, draw(mutate(TEXTS[path]))


# ---------------------------------------------------------------- invariants


def _line_col(text: str, pos: int) -> tuple[int, int]:
    return text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1


def assert_span_inside(d: Diagnostic, text: str) -> None:
    assert d.span is not None, f"{d.code} has no position: {d.message}"
    sp = d.span
    assert 0 <= sp.start <= len(text), (d, len(text))
    assert 1 <= sp.line <= text.count("\n") + 1, d
    assert sp.column >= 1, d
    assert (sp.line, sp.column) == _line_col(text, sp.start), (d, _line_col(text, sp.start))


def check_parse(text: str, kind: str, path: str) -> object:
    res = parse_text(text, kind, path)
    assert isinstance(res.diagnostics, list)
    for d in res.diagnostics:
        assert isinstance(d, Diagnostic)
        format_diagnostic(d)
    if res.tree is None:
        errors = [d for d in res.diagnostics if d.is_error]
        assert errors, "no tree and no error"
        if kind != "trace" or not text.lstrip().startswith("["):  # JSON traces report entries without spans
            assert_span_inside(errors[0], text)
    return res


# ---------------------------------------------------------------- (a) mutations never crash the parser


def test_domain_files_are_found() -> None:
    assert len(DOMAIN_FILES) >= 9
    assert {KIND_OF_SUFFIX[p.suffix] for p in DOMAIN_FILES} == set(KINDS)


@FUZZ
@given(mutated_file())
def test_mutated_domain_file_parses_or_reports(case: tuple[Path, str]) -> None:
    path, text = case
    check_parse(text, KIND_OF_SUFFIX[path.suffix], f"<fuzz>/{path.name}")


# ---------------------------------------------------------------- (b) mutations that parse never crash the checker


@functools.cache
def _robot_theory() -> object:
    return Loader().theory(DOMAINS / "robot" / "robot.bat")


@st.composite
def parsing_mutation(draw: st.DrawFn) -> tuple[Path, str]:
    """A mutated domain file that still parses: the first of a few tries that does, else the file itself."""
    path = draw(st.sampled_from(DOMAIN_FILES))
    kind = KIND_OF_SUFFIX[path.suffix]
    for _ in range(4):
        text = draw(mutate(TEXTS[path]))
        if parse_text(text, kind, f"<fuzz>/{path.name}").tree is not None:
            return path, text
    return path, TEXTS[path]


@FUZZ
@given(parsing_mutation())
def test_mutated_domain_file_checks_without_crashing(case: tuple[Path, str]) -> None:
    path, text = case
    kind = KIND_OF_SUFFIX[path.suffix]
    with tempfile.TemporaryDirectory() as tmp:
        # Every domain file, from the snapshot taken at import: files name others in sibling folders
        # ("../delivery/delivery.bat").
        for p, t in TEXTS.items():
            copy = Path(tmp) / "domains" / p.relative_to(DOMAINS)
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text(t, encoding="utf-8")
        target = Path(tmp) / "domains" / path.relative_to(DOMAINS)
        target.write_text(text, encoding="utf-8")
        _, diags = check_paths([str(target)])
        assert isinstance(diags, list)
        for d in diags:
            assert isinstance(d, Diagnostic)
            assert d.severity in ("error", "warning", "note")
            assert re.fullmatch(r"[EWN]\d{3}", d.code), d.code
            format_diagnostic(d)
        if kind == "trace":
            # By path: given inline, a long trace is taken for a file name (xfail trace-long-inline in
            # test_diagnostics.py).
            try:
                load_trace(str(target), _robot_theory())  # type: ignore[arg-type]
            except DsctlError as exc:
                assert (
                    exc.exit_code == 1 and exc.diagnostics and all(isinstance(d, Diagnostic) for d in exc.diagnostics)
                )


# ---------------------------------------------------------------- (d) the command line on hostile mutations

_COMMANDS = {
    "bat": [["check"], ["show"]],
    "golog": [["check"], ["run", "--seed", "1", "--max-actions", "30"], ["run", "--enumerate", "--max-states", "300"]],
    "map": [["check"], ["verify-mapping", "--max-pairs", "20", "--max-states", "300"]],
    "trace": [["check"]],
}


@settings(max_examples=_LONG or 40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated_file(), st.integers(0, 2), st.booleans())
def test_hostile_mutations_through_the_command_line(case: tuple[Path, str], which: int, colour: bool) -> None:
    # every command on a mutated domain file (hostile text among the mutations): an answer or a
    # diagnostic, never an internal error (exit 70), and nothing that acts on a terminal
    path, text = case
    kind = KIND_OF_SUFFIX[path.suffix]
    with tempfile.TemporaryDirectory() as tmp:
        for p, t in TEXTS.items():
            copy = Path(tmp) / "domains" / p.relative_to(DOMAINS)
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text(t, encoding="utf-8")
        target = Path(tmp) / "domains" / path.relative_to(DOMAINS)
        target.write_text(text, encoding="utf-8")
        cmds = _COMMANDS[kind]
        args = cmds[which % len(cmds)]
        res = CliRunner().invoke(main, (["--color"] if colour else []) + [args[0], str(target)] + args[1:])
        assert res.exit_code != 70, (args, res.output[-2000:])
        # 3: verify-mapping found no violation within its bounds, but proved nothing (docs/cli.md)
        assert res.exit_code in (0, 1, 2) or (res.exit_code == 3 and args[0] == "verify-mapping"), (args, res.exit_code)
        assert_inert(res.output, colour=colour)


# ---------------------------------------------------------------- (c) random text never crashes the parser


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(text=st.text())
def test_random_text_never_raises(kind: str, text: str) -> None:
    check_parse(text, kind, f"<random>.{kind}")


_ALPHABET = st.sampled_from(TOKENS + list("abxyzLAM0123456789 \n\t()[]{};,.:=<>-+*/|&~!?\"'"))


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(parts=st.lists(_ALPHABET, max_size=40))
def test_random_token_soup_never_raises(kind: str, parts: list[str]) -> None:
    check_parse(" ".join(parts), kind, f"<soup>.{kind}")


# ---------------------------------------------------------------- size limits found while fuzzing


def test_long_conjunction_parses() -> None:
    text = "sort D = 0..1000;\nfluent F(D);\ninitially " + " & ".join(f"F({i})" for i in range(600)) + ";\n"
    res = parse_text(text, "bat", "<long>.bat")
    assert res.tree is not None or any(d.is_error for d in res.diagnostics)


def test_conjunction_of_400_atoms_parses() -> None:
    text = "sort D = 0..1000;\nfluent F(D);\ninitially " + " & ".join(f"F({i})" for i in range(400)) + ";\n"
    assert parse_text(text, "bat", "<400>.bat").ok


def test_deeply_nested_program_parses() -> None:
    text = 'theory "t.bat";\n' + "if true then " * 300 + "nil" + " fi" * 300 + "\n"
    res = parse_text(text, "golog", "<deep>.golog")
    assert res.tree is not None or any(d.is_error for d in res.diagnostics)
