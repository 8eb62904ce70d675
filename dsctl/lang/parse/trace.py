"""Traces read without the general parser: long plain traces, and traces written as JSON."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any

from ...diagnostics import Diagnostic, error
from ...numbers import Rational, decimal_of, int_of, rational
from .. import syntax as S
from .builder import read_number
from .result import ParseResult

_TRACE_SKIP = re.compile(r"(?:\s+|//[^\n]*|#[^\n]*|/\*.*?\*/)*", re.S)
_TRACE_ACTION = re.compile(r"([^\W\d]\w*'*)\s*(?:\(([^()]*)\))?")
# Matched against an argument with its blanks stripped: one quantifier over blanks only (between a
# minus and its digits), so that a failing match stays linear in the argument's length.
_TRACE_VALUE = re.compile(r"(?:([-−]?\s*(?:\d+(?:\.\d+)?|\.\d+))|([^\W\d]\w*'*))\Z")


def fast_trace(text: str, path: str) -> S.TraceFile | None:
    """Traces of thousands of actions, read without the general parser: the same language (the
    grammar in grammars/trace.lark), or None to let the parser read it and report what is wrong."""
    pos = _TRACE_SKIP.match(text, 0).end()  # type: ignore[union-attr]
    m = re.compile(r"[^\W\d]\w*'*\s*=(?!=)").match(text, pos)
    if m:
        pos = _TRACE_SKIP.match(text, m.end()).end()  # type: ignore[union-attr]
    if pos < len(text) and text[pos] in "<⟨〈":
        pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
    actions: list[S.TraceAction] = []
    line_starts = [0] + [i + 1 for i, c in enumerate(text) if c == "\n"]

    def where(i: int) -> tuple[int, int]:
        import bisect

        k = bisect.bisect_right(line_starts, i) - 1
        return k + 1, i - line_starts[k] + 1

    while pos < len(text):
        if text[pos] in ">⟩〉":
            pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
            return S.TraceFile(path, tuple(actions)) if pos == len(text) else None
        m = _TRACE_ACTION.match(text, pos)
        if not m:
            return None
        args: list[int | Rational | str] = []
        if m.group(2) is not None and m.group(2).strip():
            for part in m.group(2).split(","):
                v = _TRACE_VALUE.match(part.strip())
                if not v:
                    return None
                if v.group(1) is not None:
                    num = "".join(v.group(1).replace("−", "-").split())
                    args.append(read_number(num.lstrip("-")) * (-1 if num.startswith("-") else 1))
                else:
                    args.append(v.group(2))
        (l1, c1), (l2, c2) = where(m.start()), where(m.end())
        actions.append(S.TraceAction(m.group(1), tuple(args), span=S.Span(path, l1, c1, l2, c2, m.start(), m.end())))
        pos = _TRACE_SKIP.match(text, m.end()).end()  # type: ignore[union-attr]
        if pos < len(text) and text[pos] == ",":
            pos = _TRACE_SKIP.match(text, pos + 1).end()  # type: ignore[union-attr]
    return S.TraceFile(path, tuple(actions))


def _json_float(text: str) -> Rational:
    """A JSON number with a point or an exponent, exactly; exponents past 1000 are refused (the
    number 10**exponent would have to be built)."""
    mantissa, _, exp = text.lower().partition("e")
    if exp and abs(int(exp)) > 1000:
        raise ValueError(f"the exponent of {text[:40]} is too large")
    neg = mantissa.startswith("-")
    value = decimal_of(mantissa.lstrip("-")) * (-1 if neg else 1)
    return rational(value) * rational(10) ** int(exp or 0)


def parse_json_trace(text: str, path: str, parse_text: Callable[[str, str, str], ParseResult]) -> ParseResult:
    """A JSON list of actions; an action written as text is read by ``parse_text``."""
    try:
        data = json.loads(text, parse_int=int_of, parse_float=_json_float)
    except json.JSONDecodeError as exc:
        span = S.Span(path, exc.lineno, exc.colno, exc.lineno, exc.colno + 1, exc.pos, exc.pos + 1)
        return ParseResult(None, [error("E105", f"this JSON trace does not parse: {exc.msg}", span)])
    except (ValueError, RecursionError) as exc:
        return ParseResult(None, [error("E105", f"this JSON trace cannot be read: {exc}", S.Span(path, 1, 1, 1, 2))])
    if not isinstance(data, list):
        return ParseResult(None, [error("E105", "a JSON trace must be a list of actions")])
    actions: list[S.TraceAction] = []
    diags: list[Diagnostic] = []
    for i, item in enumerate(data):
        if isinstance(item, str):
            sub = parse_text(item, "trace", f"{path}[{i}]")
            if sub.tree is None or not isinstance(sub.tree, S.TraceFile) or len(sub.tree.actions) != 1:
                diags.append(error("E105", f"entry {i} of the JSON trace is not one action: {item!r}"))
                continue
            actions.append(S.TraceAction(sub.tree.actions[0].name, sub.tree.actions[0].args))
        elif isinstance(item, list) and item and isinstance(item[0], str):
            args: list[Any] = []
            for v in item[1:]:
                if isinstance(v, bool) or not isinstance(v, (int, Rational, str)):
                    diags.append(error("E105", f"entry {i} of the JSON trace has an argument that is not a value"))
                    break
                args.append(v)
            else:
                actions.append(S.TraceAction(item[0], tuple(args)))
        else:
            diags.append(error("E105", f'entry {i} of the JSON trace is neither "move(-1,0)" nor ["move", -1, 0]'))
    if diags:
        return ParseResult(None, diags)
    return ParseResult(S.TraceFile(path, tuple(actions)), [])
