"""Syntax errors turned into diagnostics that say what was expected, and recovery to report more than one."""

from __future__ import annotations

import difflib
import re
from typing import Any

from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from ...diagnostics import Diagnostic, error
from .. import syntax as S
from .grammar import lark_parser

# ---------------------------------------------------------------- syntax errors


_PRETTY = {
    "NAME": "a name",
    "NUMBER": "a number",
    "STRING": 'a quoted file name ("x.bat")',
    "CMP": "a comparison (= != < <= > >=)",
    "IFF": "'<->'",
    "IMPLIES": "'->'",
    "AND": "'&'",
    "OR": "'|'",
    "NOT": "'~'",
    "MINUS": "'-'",
    "PLUS": "'+'",
    "MULOP": "'*' or '/'",
    "STAR": "'*'",
    "MAPSTO": "'|->'",
    "NATURE": "'nature'",
    "BOX": "'□'",
    "STRAY_COMMA": "','",
    "_LANGLE": "'⟨'",
    "_RANGLE": "'⟩'",
    "$END": "the end of the file",
    "FORMULA": "a formula or a term",
}

_KEYWORDS = (
    "sort fluent action def rigid initially uniform for in if then elif else fi while do done nil proc end "
    "theory mapping high low pi exists forall nature true false"
).split()


def _describe_terminal(kind: str, name: str) -> str:
    if name in _PRETTY:
        return _PRETTY[name]
    try:
        term = lark_parser(kind).get_terminal(name)
    except KeyError:
        return name
    pattern = term.pattern
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return name.lower()


_EXPR_START = {"NAME", "NUMBER", "LPAR", "NOT", "MINUS"}


def _expected(kind: str, names: set[str] | frozenset[str] | list[str]) -> list[str]:
    names = set(names)
    if _EXPR_START <= names:
        # where any formula or term may start, say so instead of listing every way one can start
        lark = lark_parser(kind)
        starters = {
            t.name
            for t in lark.terminals
            if t.pattern.type == "str"
            and t.pattern.value in ("exists", "forall", "∃", "∀", "true", "false", "⊤", "⊥", "if")
        }
        names = (names - _EXPR_START - starters) | {"FORMULA"}
    hidden = {"STRAY_COMMA", "COMMENT"}
    descs = sorted({_describe_terminal(kind, n) for n in names if n not in hidden})
    return descs


def _pos_to_linecol(text: str, pos: int) -> tuple[int, int]:
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return line, col


def _previous_token_end(text: str, pos: int) -> int:
    """Where the last token before ``pos`` ends (skipping blanks, line and block comments).

    It walks back with bounded searches and never copies the text before ``pos``: a long file (or
    a long comment line) before a syntax error costs time in proportion to what it skips, not to
    its size times its lines (issue 18, item 6)."""
    i = pos
    while i > 0:
        j = i
        while j > 0 and text[j - 1].isspace():
            j -= 1
        if j != i:
            i = j
            continue
        if text.endswith("*/", 0, i):
            start = text.rfind("/*", 0, i)
            if start >= 0:
                i = start
                continue
        line_start = text.rfind("\n", 0, i) + 1
        marks = [k for k in (text.find("//", line_start, i), text.find("#", line_start, i)) if k >= 0]
        if marks:
            k = min(marks)
            if not text.count('"', line_start, k) % 2:
                i = k
                continue
        return i
    return 0


def _previous_word(text: str, end: int) -> tuple[str, int] | None:
    """The name that ends at ``end`` (a letter or ``_`` then letters, digits, ``_``), and where it starts.

    A walk back over the word's characters: a regular expression anchored at ``end`` and searched
    from the start of the file tried every earlier run of letters to its end, quadratic in a long
    comment line (issue 18, item 6)."""
    start = end
    while start > 0 and _WORD_CHAR.match(text[start - 1]):
        start -= 1
    while start < end and not _WORD_START.match(text[start]):  # a digit: a name cannot start with it
        start += 1
    return (text[start:end], start) if start < end else None


_WORD_CHAR = re.compile(r"\w")
_WORD_START = re.compile(r"[^\W\d]")


def syntax_diagnostic(kind: str, path: str, text: str, exc: UnexpectedInput) -> Diagnostic:
    """One clear diagnostic for a syntax error: what was found, what was expected, and where."""
    pos = getattr(exc, "pos_in_stream", None) or 0
    expected: list[str] = []
    found = "this"
    at_end = False
    width = 1
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        names: Any = exc.expected
        ip = getattr(exc, "interactive_parser", None)
        if ip is not None:
            try:  # LALR merges states; simulating each token gives the exact set
                names = ip.accepts() or names
            except Exception:  # pragma: no cover - fall back to the table's set
                pass
        expected = _expected(kind, names)
        if tok.type == "$END":
            at_end = True
            pos = len(text)
        else:
            pos = tok.start_pos if tok.start_pos is not None else pos
            word = _word_at(text, pos)
            found = f"'{word or tok}'"
            width = max(1, len(word or str(tok)))
    elif isinstance(exc, UnexpectedCharacters):
        if pos >= len(text):
            at_end = True
        else:
            found = f"'{text[pos]}'"
            if not _can_start_token(kind, text[pos]):
                found = f"character '{text[pos]}' (U+{ord(text[pos]):04X}), which dsctl's languages do not use"
            else:
                expected = _expected(kind, exc.allowed or set())
    elif isinstance(exc, UnexpectedEOF):
        at_end = True
        pos = len(text)
        expected = _expected(kind, [str(x) for x in exc.expected])
    if at_end:
        found = "end of file"

    prev_end = _previous_token_end(text, pos)
    if at_end:
        pos = prev_end  # point just after the last thing written, not at a line that does not exist
    line, col = _pos_to_linecol(text, pos)
    span = S.Span(path, line, col, line, col + width, pos, pos + width)
    hint = None

    # A missing ';' is best shown right after the statement it should end.
    if "';'" in expected:
        pline, pcol = _pos_to_linecol(text, prev_end)
        if pline < line or at_end:
            span = S.Span(path, pline, pcol, pline, pcol + 1, prev_end, prev_end + 1)
            hint = "add ';' here"
    # A misspelt keyword: the word found is close to a keyword the grammar wanted there, or the word
    # before it, standing where a statement starts, is close to some keyword.
    wanted = [e[1:-1] for e in expected if e[1:-1] in _KEYWORDS]
    close_here: list[str] = []
    if isinstance(exc, UnexpectedToken) and exc.token.type == "NAME":
        close_here = difflib.get_close_matches(str(exc.token), wanted, n=1, cutoff=0.6)
        if close_here:
            hint = f"did you mean '{close_here[0]}'?"
    if not close_here and hint is None:
        before = _previous_word(text, prev_end if not at_end else pos)
        if before is not None and _starts_statement(text, before[1]):
            close = difflib.get_close_matches(before[0], _KEYWORDS, n=1, cutoff=0.75)
            if close and close[0] != before[0]:
                wline, wcol = _pos_to_linecol(text, before[1])
                span = S.Span(path, wline, wcol, wline, wcol + len(before[0]), before[1], before[1] + len(before[0]))
                hint = f"did you mean '{close[0]}'?"
    if not at_end and pos < len(text) and text[pos] in "⊂⇔⇒⇐∈":
        hint = "dsctl writes implication as '->' or '⊃' and equivalence as '<->' or '≡'"

    exp_text = ", ".join(expected[:12]) + (", …" if len(expected) > 12 else "")
    message = f"unexpected {found}"
    if expected:
        message += f"; expected {exp_text}"
    return error("E100", message, span, hint=hint)


def _word_at(text: str, pos: int) -> str | None:
    m = re.match(r"[^\W\d]\w*'*", text[pos:])
    return m.group(0) if m else None


def _starts_statement(text: str, pos: int) -> bool:
    """Whether only blanks, comments or a ';' stand between the line's start (or the last ';') and pos."""
    before = text[:pos]
    cut = max(before.rfind("\n"), before.rfind(";"))
    return before[cut + 1 :].strip() == ""


def _can_start_token(kind: str, ch: str) -> bool:
    """Whether some terminal of the language can begin with ``ch``."""
    lark = lark_parser(kind)
    for t in lark.terminals:
        pat = t.pattern
        try:
            if pat.type == "str":
                if pat.value.startswith(ch):
                    return True
            elif re.match(pat.to_regexp(), ch + "a0") or re.match(pat.to_regexp(), ch):
                return True
        except re.error:  # pragma: no cover
            return True
    return ch.isspace()


def _statements(text: str) -> list[tuple[int, int]]:
    """The top-level statements of a theory: spans ending in a ';' outside brackets, strings and
    comments."""
    out: list[tuple[int, int]] = []
    depth = 0
    start = 0
    i = 0
    n = len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i) or c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
            continue
        if c == '"':
            j = text.find('"', i + 1)
            i = n if j < 0 else j + 1
            continue
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth = max(0, depth - 1)
        elif c == ";" and depth == 0:
            out.append((start, i + 1))
            start = i + 1
        i += 1
    if text[start:].strip():
        out.append((start, n))
    return out


def more_syntax_errors(text: str, path: str, first: Diagnostic, limit: int = 20) -> list[Diagnostic]:
    """After the first syntax error of a theory, parse its other statements one by one (each in
    place, so that positions stay right) and report their syntax errors too."""
    assert first.span is not None
    out: list[Diagnostic] = []
    for start, end in _statements(text):
        if end <= first.span.start or start <= first.span.start < end:
            continue  # before the first error, or the statement that holds it
        chunk = "".join(ch if ch == "\n" else " " for ch in text[:start]) + text[start:end]
        try:
            lark_parser("bat").parse(chunk)
        except UnexpectedInput as exc:
            out.append(syntax_diagnostic("bat", path, chunk, exc))
            if len(out) >= limit:
                break
        except Exception:  # pragma: no cover - deep nesting and the like: the first error stands
            break
    return out
