"""Fuzzing dsctl's front end with hypothesis: mutated domain files and random text.

Properties:
  (a) parse_text never raises on a mutation of a domain file; when it returns no tree, it says why
      with an error diagnostic whose span lies inside the text (and whose line and column agree
      with its offset);
  (b) when a mutation parses, check_paths on a copy of the domain (the mutated file beside the files
      it names) never raises, returns diagnostics, and each of them can be formatted;
  (c) random text never makes parse_text raise, for each of the four kinds.
"""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.check import check_theory
from dsctl.errors import Diagnostic, InputError, format_diagnostic
from dsctl.loader import check_paths, load_trace
from dsctl.parse import KIND_OF_SUFFIX, parse_text

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains"
DOMAIN_FILES = sorted(p for p in DOMAINS.rglob("*") if p.is_file() and p.suffix in KIND_OF_SUFFIX)
TEXTS = {p: p.read_text(encoding="utf-8") for p in DOMAIN_FILES}
KINDS = ["bat", "golog", "map", "trace"]

TOKENS = [
    "(", ")", ";", ",", ":", ".", "=", "∧", "∨", "¬", "|", "&", "~", "->", "<->", "≡", "↦", "|->", "[", "]",
    "{", "}", "<", ">", "⟨", "⟩", "*", "?", "exists", "forall", "∃", "∀", "while", "do", "done", "if", "then",
    "elif", "else", "fi", "pi", "nil", "proc", "end", "sort", "fluent", "action", "nature", "initially",
    "uniform", "for", "in", "true", "false", "Know", "B", "E", "Poss", "l", "oi", "3", "-", "-1", ".5", "0.8",
    "..", '"robot.bat"', "x", "y", "a'", "□", "//", "#", "/*", "*/", '"', "\n", " ",
]
_TOKEN_RE = re.compile(r"[^\W\d]\w*'*|\d+(?:\.\d+)?|\.\d+|\"[^\"\n]*\"|<->|->|\|->|\.\.|:=|\S")

FUZZ = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------- mutations


@st.composite
def mutate(draw: st.DrawFn, text: str) -> str:
    """One to three random edits of ``text``."""
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "char", "token", "dupline", "swap", "rename", "number"]))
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
                text = (text[: a.start()] + b.group() + text[a.end(): b.start()] + a.group() + text[b.end():])
            else:
                m = toks[draw(st.integers(0, len(toks) - 1))]
                if op == "number":
                    new = draw(st.one_of(st.integers(0, 40).map(str), st.sampled_from(["0.5", ".25", "1.0", "0"])))
                else:
                    others = sorted({t.group() for t in toks})
                    new = draw(st.one_of(st.sampled_from(others), st.from_regex(r"\A[A-Za-z][a-z0-9']{0,3}\Z")))
                text = text[: m.start()] + new + text[m.end():]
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


_ROBOT_THEORY = None


def _robot_theory() -> object:
    global _ROBOT_THEORY
    if _ROBOT_THEORY is None:
        from dsctl.parse import parse_file

        _ROBOT_THEORY, diags = check_theory(parse_file(DOMAINS / "robot" / "robot.bat").tree)  # type: ignore[arg-type]
        assert not any(d.is_error for d in diags)
    return _ROBOT_THEORY


@FUZZ
@given(mutated_file())
def test_mutated_domain_file_checks_without_crashing(case: tuple[Path, str]) -> None:
    path, text = case
    kind = KIND_OF_SUFFIX[path.suffix]
    res = parse_text(text, kind, f"<fuzz>/{path.name}")
    if res.tree is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / path.parent.name
        shutil.copytree(path.parent, folder)
        target = folder / path.name
        target.write_text(text, encoding="utf-8")
        _, diags = check_paths([str(target)])
        assert isinstance(diags, list)
        for d in diags:
            assert isinstance(d, Diagnostic)
            assert d.severity in ("error", "warning", "note")
            assert re.fullmatch(r"[EW]\d{3}", d.code), d.code
            format_diagnostic(d)
        if kind == "trace":
            # By path: given inline, a long trace is taken for a file name (see the xfail below).
            try:
                load_trace(str(target), _robot_theory())  # type: ignore[arg-type]
            except InputError as exc:
                assert exc.diagnostics and all(isinstance(d, Diagnostic) for d in exc.diagnostics)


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
