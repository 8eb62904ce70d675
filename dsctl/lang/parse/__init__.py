"""Text to syntax trees: the lark grammars in ``dsctl/lang/grammars/``, a positional transformer, and syntax errors
turned into diagnostics that say what was expected."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from lark.exceptions import UnexpectedInput, VisitError

from ...diagnostics import InputError, error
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
    if sources is not None:
        sources.add(path, text)
    if kind == "trace" and text.lstrip().startswith("["):
        return parse_json_trace(text, path, parse_text)
    if kind == "trace":
        fast = fast_trace(text, path)
        if fast is not None:
            return ParseResult(fast, [])
    builder = Builder(path)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 20_000))
    try:
        tree = lark_parser(kind).parse(text)
        node = builder.transform(tree)
    except UnexpectedInput as exc:
        first = syntax_diagnostic(kind, path, text, exc)
        return ParseResult(None, [first] + (more_syntax_errors(text, path, first) if kind == "bat" else []))
    except (RecursionError, VisitError) as exc:
        if isinstance(exc, VisitError) and not isinstance(exc.orig_exc, RecursionError):
            raise exc.orig_exc from exc  # pragma: no cover - a bug in the transformer
        return ParseResult(
            None,
            [
                error(
                    "E106",
                    "the file nests too deeply for dsctl to read",
                    S.Span(path, 1, 1, 1, 2),
                    hint="split deeply nested formulas or programs into definitions or procedures",
                )
            ],
        )
    finally:
        sys.setrecursionlimit(old)
    result = wrap_file(kind, path, node)
    return ParseResult(result, builder.diagnostics)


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
