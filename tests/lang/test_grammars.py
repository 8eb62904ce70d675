"""The grammars are composed with lark's %import, from the package's own files only, and every name
that reaches the syntax builder or an error message is the language's plain name."""

from __future__ import annotations

import pytest
from lark.exceptions import UnexpectedCharacters

from dsctl.lang.parse.builder import Builder
from dsctl.lang.parse.grammar import START, build_parser, grammar_texts, lark_parser


@pytest.mark.parametrize("kind", sorted(START))
def test_no_imported_name_is_mangled(kind: str) -> None:
    """lark renames an imported symbol that the import does not list (``common__binop``): the
    builder would then not see it. So every rule and terminal of every language has its plain name,
    and every rule that can name a tree node is one the builder builds (or inlines)."""
    parser = lark_parser(kind)
    assert not [t.name for t in parser.terminals if "__" in t.name.lstrip("_")]
    shown = set()
    for r in parser.rules:
        kept = [s for s in r.expansion if not getattr(s, "filter_out", False)]
        if r.alias or not r.options.expand1 or len(kept) > 1:  # a rule that makes a tree node
            shown.add(str(r.alias or r.origin.name))
    shown = {n for n in shown if not n.startswith("_") and n != START[kind]}
    assert not sorted(n for n in shown if "__" in n or not callable(getattr(Builder, n, None)))


def test_imports_are_read_from_the_given_texts_only() -> None:
    """A grammar that imports a file dsctl was not given fails to build: lark never looks for it
    on disk or in its own library (which has a grammar called common too)."""
    texts = grammar_texts("bat")
    assert sorted(texts) == ["bat", "common"]
    with pytest.raises(LookupError, match="not one of them"):
        build_parser("bat", {**texts, "bat": texts["bat"] + "\n%import .elsewhere (THING)\n"})
    with pytest.raises(LookupError):
        build_parser("bat", {"bat": texts["bat"]})


def test_a_changed_import_changes_the_parser() -> None:
    """The parser is built from the texts given, imported ones included (what the cache keys on)."""
    texts = grammar_texts("trace")
    changed = {**texts, "common": texts["common"].replace("NAME: /[^\\W\\d]\\w*'*/", "NAME: /[a-z]+/")}
    assert changed["common"] != texts["common"]
    assert build_parser("trace", texts).parse("sonar(3), Move(1)")
    with pytest.raises(UnexpectedCharacters):
        build_parser("trace", changed).parse("sonar(3), Move(1)")
