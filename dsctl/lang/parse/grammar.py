"""The grammars of the four languages, in ``grammars/`` at the top of the source tree (installed inside
the package as ``dsctl/grammars/``), and their cached LALR parsers.

Each language is one grammar file that takes what it shares with the others through lark's
``%import``: ``bat`` and ``trace`` import ``common`` (the lexical syntax and expressions), ``golog``
and ``map`` import ``program`` (Golog programs), which imports ``common``. The imported files are
read here, never by lark from the file system: lark is given them through :class:`GrammarFiles`,
which refuses any name it was not given, so the texts the parser cache keys on are exactly the
texts the parser is built from.
"""

from __future__ import annotations

import re
from functools import cache
from pathlib import Path
from typing import Any

from lark import Lark

from ...diagnostics import InputError, error
from ..parsercache import cached_parser
from .lexer import faster_lexing

START = {"bat": "bat_file", "golog": "golog_file", "map": "map_file", "trace": "trace_file"}
KIND_OF_SUFFIX = {".bat": "bat", ".golog": "golog", ".map": "map", ".trace": "trace"}

# ``%import .name (...)`` or ``%import .name.rule``: dsctl's grammars import only each other, relatively.
_IMPORT = re.compile(r"^%import\s+\.(\w+)", re.MULTILINE)


def grammar_dirs() -> list[Path]:
    """Where the grammars may be, in order: inside the installed package (``dsctl/grammars/``, where
    ``pip install .`` puts the files of ``grammars/``), then ``grammars/`` beside the package in a
    source tree (where an editable install, or a checkout on the path, reads them)."""
    package = Path(__file__).resolve().parent.parent.parent
    return [package / "grammars", package.parent / "grammars"]


def grammar_dir() -> Path:
    """The folder the grammars are read from: the first of :func:`grammar_dirs` that has them."""
    for d in grammar_dirs():
        if (d / "common.lark").is_file():
            return d
    looked = " and ".join(str(d) for d in grammar_dirs())
    raise InputError(error("E001", f"dsctl's grammars are missing (looked in {looked})"))


def grammar_texts(kind: str) -> dict[str, str]:
    """The text of the grammar of ``kind`` and of every grammar it imports (directly or not), by
    name, the language's own first."""
    d = grammar_dir()
    texts: dict[str, str] = {}
    todo = [kind]
    while todo:
        name = todo.pop()
        if name in texts:
            continue
        path = d / f"{name}.lark"
        try:
            texts[name] = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise InputError(error("E001", f"dsctl's grammar {path} cannot be read: {exc.strerror}")) from None
        todo.extend(_IMPORT.findall(texts[name]))
    return texts


class GrammarFiles:
    """Lark's import loader for dsctl's grammars: serves only the texts it was given.

    Any other name is an error (a ``LookupError``, which lark does not catch), never a file looked
    up on disk or in lark's own library of grammars."""

    def __init__(self, texts: dict[str, str]) -> None:
        self.texts = texts

    def __call__(self, base_path: object, grammar_path: str) -> tuple[str, str]:
        name = grammar_path.removesuffix(".lark")
        if name not in self.texts:
            raise LookupError(f"dsctl's grammars import {grammar_path!r}, which is not one of them")
        return f"{name}.lark", self.texts[name]

    def __repr__(self) -> str:  # stable: lark writes the options into its own cache keys
        return f"GrammarFiles({', '.join(sorted(self.texts))})"


def parser_options(kind: str) -> dict[str, Any]:
    return {
        "parser": "lalr",
        "start": START[kind],
        "propagate_positions": True,
        "maybe_placeholders": True,
    }


def build_parser(kind: str, texts: dict[str, str]) -> Lark:
    """The parser of ``kind`` built from ``texts`` (see :func:`grammar_texts`), uncached."""
    return Lark(texts[kind], source_path=f"{kind}.lark", import_paths=[GrammarFiles(texts)], **parser_options(kind))


@cache
def lark_parser(kind: str) -> Lark:
    texts = grammar_texts(kind)
    # Never lark's cache=True: it unpickles a file from the shared temporary folder (see parsercache).
    return faster_lexing(cached_parser(kind, texts, parser_options(kind), lambda: build_parser(kind, texts)))
