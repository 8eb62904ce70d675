"""Lark's contextual lexer with cheaper scanners: the same tokens, without a regular expression
compiled for every parser state.

Lark's LALR parser lexes with one scanner per set of terminals a parser state accepts, each a single
regular expression: the alternation of those terminals, in lark's order. Compiling them is most of
the time of parsing a first file: 37 of them, about 50 ms, for the paper's robot.bat. An alternation
matched at a position gives the first alternative that matches there, so trying the terminals one
after another, in the same order, each with its own expression (compiled once for all the states),
finds the same token. Likewise the keywords that a name pattern also matches (lark's "unless"
callbacks) are found by looking the name up instead of matching an alternation of them.

:func:`faster_lexing` switches a built parser to these scanners; tests/lang/test_lexer.py compares
its tokens, trees and errors with lark's own scanners. It overrides a private method of lark's
``BasicLexer`` (``_build_scanner``), so it does so only for the versions of lark it was tested with
(:data:`TESTED_LARK`); with any other version dsctl lexes with lark's own scanners, a little slower and
otherwise the same.
"""

from __future__ import annotations

import re
from functools import cache
from typing import Any

import lark
from lark import Lark
from lark.lexer import BasicLexer, ContextualLexer, PatternRE, PatternStr, TerminalDef, UnlessCallback

# the lark versions whose BasicLexer._build_scanner this module replaces: from 1.1.9 up to, not
# including, 1.4 (pyproject.toml asks for lark>=1.1.9,<2; a later 1.x falls back to lark's lexer)
TESTED_LARK = ((1, 1, 9), (1, 4))


def _version(text: str) -> tuple[int, ...]:
    """``"1.3.1"`` as ``(1, 3, 1)``; the numeric prefix of each part (``"0rc1"`` is 0); () when unreadable."""
    parts = []
    for part in text.split("."):
        digits = re.match(r"\d+", part)
        if digits is None:
            break
        parts.append(int(digits.group()))
    return tuple(parts)


def lark_is_tested(version: str | None = None) -> bool:
    """Whether ``version`` (default: the installed lark's) is one :func:`faster_lexing` was tested with."""
    v = _version(lark.__version__ if version is None else version)
    low, high = TESTED_LARK
    return bool(v) and low <= v < high and callable(getattr(BasicLexer, "_build_scanner", None))


@cache
def _compiled(regexp: str, flags: int) -> re.Pattern[str]:
    return re.compile(regexp, flags)


class TerminalScanner:
    """Matches terminals one by one, in the order given: what lark's single alternation finds."""

    def __init__(self, terminals: list[TerminalDef], flags: int) -> None:
        self.terminals = terminals
        self.allowed_types = {t.name for t in terminals}
        self._patterns = [(_compiled(t.pattern.to_regexp(), flags), str(t.name)) for t in terminals]

    def match(self, text: Any, pos: int) -> tuple[str, str] | None:
        """The first terminal that matches at ``pos`` of lark's text slice, and what it matches."""
        for pattern, name in self._patterns:
            m = pattern.match(text.text, pos, text.end)
            if m:
                return m.group(0), name
        return None

    def fullmatch(self, text: str) -> str | None:
        for pattern, name in self._patterns:
            if pattern.fullmatch(text):
                return name
        return None


class KeywordTable:
    """The terminal of a keyword: the first of the literal strings that equals the text (a plain
    literal fully matches exactly itself)."""

    def __init__(self, terminals: list[TerminalDef]) -> None:
        self.table: dict[str, str] = {}
        for t in terminals:
            self.table.setdefault(t.pattern.value, str(t.name))

    def fullmatch(self, text: str) -> str | None:
        return self.table.get(text)


def _keywords(terminals: list[TerminalDef], flags: int) -> KeywordTable | TerminalScanner:
    plain = flags == 0 and all(isinstance(t.pattern, PatternStr) and not t.pattern.flags for t in terminals)
    return KeywordTable(terminals) if plain else TerminalScanner(terminals, flags)


class SharedScannerLexer(BasicLexer):
    """lark's BasicLexer, building a :class:`TerminalScanner` where lark builds its ``Scanner``."""

    def _build_scanner(self) -> Any:
        # lark.lexer._create_unless, with cheaper scanners: string terminals that a regular expression
        # of the same priority also matches become that terminal's "unless" callback.
        flags = self.g_regex_flags
        strs = [t for t in self.terminals if isinstance(t.pattern, PatternStr)]
        embedded: set[TerminalDef] = set()
        self.callback = {}
        for retok in self.terminals:
            if not isinstance(retok.pattern, PatternRE):
                continue
            regexp = _compiled(retok.pattern.to_regexp(), flags)
            unless = []
            for strtok in strs:
                if strtok.priority != retok.priority:
                    continue
                s = strtok.pattern.value
                m = regexp.match(s)
                if m and m.group(0) == s:
                    unless.append(strtok)
                    if set(strtok.pattern.flags) <= set(retok.pattern.flags):
                        embedded.add(strtok)
            if unless:
                self.callback[retok.name] = UnlessCallback(_keywords(unless, flags))  # type: ignore[arg-type]
        return TerminalScanner([t for t in self.terminals if t not in embedded], flags)


def faster_lexing(parser: Lark) -> Lark:
    """``parser`` (a built or loaded LALR parser with lark's contextual lexer), set to lex with
    :class:`SharedScannerLexer`; unchanged when it is not of that form (another version of lark, or
    options dsctl does not use: bytes, the regex module, lexer callbacks)."""
    if not lark_is_tested():
        return parser
    lexer = getattr(getattr(parser, "parser", None), "lexer", None)
    if not isinstance(lexer, ContextualLexer):
        return parser
    basics = [*lexer.lexers.values(), lexer.root_lexer]
    usual = all(
        type(b) is BasicLexer and b._scanner is None and b.re is re and not b.use_bytes and not b.user_callbacks
        for b in basics
    )
    if not usual:
        return parser
    for b in basics:
        b.__class__ = SharedScannerLexer
    return parser
