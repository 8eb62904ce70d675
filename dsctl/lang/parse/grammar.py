"""The grammars of the four languages, in ``dsctl/lang/grammars/``, and their cached LALR parsers."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

from lark import Lark

from ...diagnostics import InputError, error
from ..parsercache import cached_parser

# Each language is its own grammar file over the shared lexical syntax and expressions.
GRAMMAR_FILES = {
    "bat": ("common", "bat"),
    "golog": ("common", "program", "golog"),
    "map": ("common", "program", "map"),
    "trace": ("common", "trace"),
}
START = {"bat": "bat_file", "golog": "golog_file", "map": "map_file", "trace": "trace_file"}
KIND_OF_SUFFIX = {".bat": "bat", ".golog": "golog", ".map": "map", ".trace": "trace"}


def grammar_dir() -> Path:
    """The grammars, shipped inside the package in dsctl/lang/grammars/."""
    d = Path(__file__).resolve().parent.parent / "grammars"
    if not (d / "common.lark").is_file():
        raise InputError(error("E001", f"dsctl's grammars are missing (looked in {d})"))
    return d


@cache
def lark_parser(kind: str) -> Lark:
    d = grammar_dir()
    text = "\n".join((d / f"{n}.lark").read_text(encoding="utf-8") for n in GRAMMAR_FILES[kind])
    options: dict[str, Any] = {
        "parser": "lalr",
        "start": START[kind],
        "propagate_positions": True,
        "maybe_placeholders": True,
    }
    # Never lark's cache=True: it unpickles a file from the shared temporary folder (see parsercache).
    return cached_parser(kind, text, options, lambda: Lark(text, **options))
