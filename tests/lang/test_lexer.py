"""The faster scanners find exactly the tokens lark's own find: the same trees, and the same syntax
errors (kind, place, expected terminals, the token found), on every domain file and on mutations of
them that put operators, keywords and stray characters where they do not belong."""

from __future__ import annotations

import random

import pytest
from lark import Lark
from lark.exceptions import UnexpectedInput

from dsctl.lang.parse.grammar import START, build_parser, grammar_texts, lark_parser
from dsctl.lang.parse.lexer import SharedScannerLexer, faster_lexing
from tests.conftest import ROOT

INSERTS = [";", "(", ")", "x", ",", "|", "||", "->", "if", "fi", "*", "1", "#", '"', "⟨", ",(", "sort", "then", "∃"]
INSERTS += ["theory", ":", "~", "<", "⟩", "'", ".", "-", "sorted", "nature", "□", "|->", "//c\n", "/*", "Θ", ".."]
INSERTS += ["1.5", ".5.", "<->", "$", "\t", "\n", "≤", "↦", "π", "pi", "done", "x'", "9x", ""]


def _outcome(parser: Lark, text: str) -> tuple[object, ...]:
    try:
        return ("tree", repr(parser.parse(text)))
    except UnexpectedInput as exc:
        token = getattr(exc, "token", None)
        expected = getattr(exc, "expected", None) or getattr(exc, "allowed", None) or []
        return (type(exc).__name__, exc.pos_in_stream, exc.line, exc.column, sorted(expected), repr(token))


def _samples(kind: str, rng: random.Random) -> list[str]:
    out = []
    for path in sorted(ROOT.glob(f"domains/**/*.{kind}")):
        text = path.read_text(encoding="utf-8")
        out.append(text)
        for _ in range(12):
            i = rng.randrange(len(text) + 1)
            out.append(text[:i] + rng.choice(INSERTS) + text[i + rng.randrange(3) :])
    return out


@pytest.mark.parametrize("kind", sorted(START))
def test_the_same_tokens_as_lark(kind: str) -> None:
    texts = grammar_texts(kind)
    stock, fast = build_parser(kind, texts), faster_lexing(build_parser(kind, texts))
    assert isinstance(fast.parser.lexer.root_lexer, SharedScannerLexer)
    assert not isinstance(stock.parser.lexer.root_lexer, SharedScannerLexer)
    samples = _samples(kind, random.Random(kind))
    assert len(samples) > 30
    errors = 0
    for text in samples:
        want = _outcome(stock, text)
        assert _outcome(fast, text) == want, text
        errors += want[0] != "tree"
    assert 0 < errors < len(samples)  # the mutations reach both the trees and the errors


def test_dsctl_parses_with_the_faster_scanners() -> None:
    for kind in START:
        assert isinstance(lark_parser(kind).parser.lexer.root_lexer, SharedScannerLexer)


def test_another_lark_version_lexes_with_larks_own_scanners(monkeypatch: pytest.MonkeyPatch) -> None:
    """The private method the faster scanners replace may change in any release: outside the tested
    versions the parser keeps lark's lexer, and parses the same."""
    import lark as lark_module

    from dsctl.lang.parse import lexer as lexer_module

    assert lexer_module.lark_is_tested()  # the installed lark is one of them: the other tests see the fast path
    for version in ["1.4.0", "2.0.0", "1.1.8", "1.0", "", "dev"]:
        assert not lexer_module.lark_is_tested(version), version
    for version in ["1.1.9", "1.2.2", "1.3.1", "1.3.10rc1"]:
        assert lexer_module.lark_is_tested(version), version
    texts = grammar_texts("bat")
    stock = build_parser("bat", texts)
    monkeypatch.setattr(lark_module, "__version__", "1.4.0")
    kept = faster_lexing(build_parser("bat", texts))
    assert not isinstance(kept.parser.lexer.root_lexer, SharedScannerLexer)
    text = (ROOT / "domains/robot/robot.bat").read_text(encoding="utf-8")
    assert repr(kept.parse(text)) == repr(stock.parse(text))
