"""Text to syntax trees: the lark grammars in ``grammars/`` (installed as ``dsctl/grammars/``), a positional transformer, and syntax errors
turned into diagnostics that say what was expected."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lark.exceptions import UnexpectedInput, VisitError

from ...diagnostics import Diagnostic, InputError, error
from ...numbers import MAX_LITERAL_DIGITS
from ...sources import SourceMap
from .. import syntax as S
from .builder import Builder, wrap_file
from .errors import more_syntax_errors, syntax_diagnostic
from .grammar import KIND_OF_SUFFIX, lark_parser
from .result import ParseResult
from .trace import fast_trace, parse_json_trace

__all__ = ["KIND_OF_SUFFIX", "ParseFn", "ParseResult", "kind_of", "parse_file", "parse_text", "read_source"]


def kind_of(path: str | Path) -> str | None:
    return KIND_OF_SUFFIX.get(Path(path).suffix)


def parse_text(text: str, kind: str, path: str = "<input>", sources: SourceMap | None = None) -> ParseResult:
    """Parse ``text`` as ``kind`` (bat, golog, map or trace); never raises on bad input. The text is
    added to ``sources``, for diagnostics that quote it."""
    if text.startswith("\ufeff"):
        text = text[1:]  # a UTF-8 byte order mark, as some editors write: not part of the text
    if sources is not None:
        sources.add(path, text)
    too_long = _too_long_number(text, path)
    if too_long is not None:
        return ParseResult(None, [too_long])
    if kind == "trace" and text.lstrip().startswith("["):
        return parse_json_trace(text, path, parse_text)
    if kind == "trace":
        fast = fast_trace(text, path)
        if fast is not None:
            return ParseResult(fast, [])
    builder = Builder(path)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 20_000))
    tree = None
    try:
        tree = lark_parser(kind).parse(text)
        node = builder.transform(tree)
    except UnexpectedInput as exc:
        first = syntax_diagnostic(kind, path, text, exc)
        return ParseResult(None, [first] + (more_syntax_errors(text, path, first) if kind == "bat" else []))
    except (RecursionError, VisitError) as exc:
        if isinstance(exc, VisitError) and not isinstance(exc.orig_exc, RecursionError):
            raise exc.orig_exc from exc  # pragma: no cover - a bug in the transformer
        span, depth = _deepest(tree, path)
        return ParseResult(
            None,
            [
                error(
                    "E106",
                    "this nests too deeply for dsctl to read" + (f" (nested {depth:,} deep here)" if depth else ""),
                    span,
                    hint="split deeply nested formulas or programs into definitions or procedures",
                )
            ],
        )
    finally:
        sys.setrecursionlimit(old)
    result = wrap_file(kind, path, node)
    return ParseResult(result, builder.diagnostics)


_LONG_NUMBER = re.compile(rf"\d{{{MAX_LITERAL_DIGITS + 1},}}")


def _too_long_number(text: str, path: str) -> Diagnostic | None:
    """A number literal longer than dsctl reads, located (before parsing: reading it is the cost)."""
    m = _LONG_NUMBER.search(text)
    if m is None:
        return None
    line = text.count("\n", 0, m.start()) + 1
    col = m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1
    return error(
        "E107",
        f"this number has {m.end() - m.start():,} digits; dsctl reads numbers of at most {MAX_LITERAL_DIGITS:,}",
        S.Span(path, line, col, line, col + 1, m.start(), m.start() + 1),
    )


def _deepest(tree: Any, path: str) -> tuple[S.Span, int]:
    """Where a parse tree nests deepest (found without recursion), and how deep: the place to point
    at when the tree is too deep to build syntax from; the start of the file without a tree."""
    best: tuple[int, Any] = (0, None)
    stack = [(tree, 0)] if tree is not None else []
    while stack:
        node, d = stack.pop()
        children = getattr(node, "children", None)
        if children is None:
            continue
        meta = getattr(node, "meta", None)
        if d > best[0] and meta is not None and not getattr(meta, "empty", True):
            best = (d, meta)
        stack.extend((c, d + 1) for c in children)
    meta = best[1]
    if meta is None:
        return S.Span(path, 1, 1, 1, 2), 0
    span = S.Span(path, meta.line, meta.column, meta.line, meta.column + 1, meta.start_pos, meta.start_pos + 1)
    return span, best[0]


def read_source(path: str | Path) -> str:
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(error("E002", f"no such file: {p}")) from None
    except IsADirectoryError:
        raise InputError(error("E002", f"{p} is a folder, not a file")) from None
    except UnicodeDecodeError as exc:
        raise InputError(error("E002", f"{p} is not UTF-8 text ({exc.reason} at byte {exc.start})")) from None
    except OSError as exc:
        import errno

        if exc.errno == errno.ELOOP:
            raise InputError(error("E002", f"{p} is a symbolic link that leads back to itself (a loop)")) from None
        raise InputError(error("E002", f"cannot read {p}: {exc.strerror}")) from None


def parse_file(path: str | Path, kind: str | None = None, sources: SourceMap | None = None) -> ParseResult:
    """Read and parse a file; its kind comes from its suffix unless given."""
    kind = kind or kind_of(path)
    if kind is None:
        raise InputError(
            error("E003", f"{path}: unknown kind of file", hint="dsctl reads .bat, .golog, .map and .trace files")
        )
    return parse_text(read_source(path), kind, str(path), sources)


ParseFn = Callable[[str, str, str], ParseResult]
