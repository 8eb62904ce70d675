"""The syntax of temporal properties (``check-property``): PRISM's operators around state formulas
written in dsctl's own formula syntax.

    P=? [ F φ ]    P>=0.9 [ G φ ]    Pmin=? [ φ U ψ ]    P=? [ X φ ]    P<0.1 [ F<=3 φ ]
    R=? [ F φ ]    Rmax=? [ C<=10 ]

This module reads the temporal layer only: the operator, the bound and the text (with its column)
of each state formula. The state formulas are parsed and checked against the theory by
``analysis.properties``, which also reads the labels ``"terminated"``, ``"stuck"`` and
``"diverged"`` in them. A property that does not read is an ``InputError`` located in its text."""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..diagnostics import InputError, error
from ..numbers import Rational, decimal_of, rational
from ..span import Span

LABELS = ("terminated", "stuck", "diverged")
MAX_STEPS = 1_000_000  # the largest step bound k (a bigger one is refused, not iterated)


@dataclass(frozen=True)
class StateText:
    """A state formula as written, with the 0-based offset of its first character in the property."""

    text: str
    offset: int


@dataclass(frozen=True)
class PropertySyntax:
    text: str
    kind: str  # "P" (a probability) | "R" (expected actions)
    opt: str | None  # None (P=?: the value, or min and max for a program with choices) | "min" | "max"
    op: str | None  # None for =?, else one of >= > <= <
    bound: Rational | None
    path: str  # "F" | "G" | "X" | "U" | "C"
    steps: int | None  # the step bound k of F<=k, G<=k, U<=k, C<=k (None: unbounded)
    left: StateText | None  # φ of φ U ψ
    right: StateText | None  # the one state formula of F, G, X, the ψ of U; None for C<=k


def _fail(path: str, text: str, at: int, message: str, hint: str | None = None) -> InputError:
    at = max(0, min(at, len(text)))
    span = Span(path, 1, at + 1, 1, at + 2, at, at + 1)
    return InputError(error("E024", message, span, hint=hint))


HINT = "write e.g. 'P=? [ F Holding ]', 'P>=0.9 [ G ~\"stuck\" ]', 'Pmax=? [ φ U<=5 ψ ]' or 'R=? [ C<=10 ]'"

_HEAD = re.compile(r"\s*(Pmin|Pmax|P|Rmin|Rmax|R)(\{\s*\"actions\"\s*\})?\s*")
_CMP = re.compile(r"(=\?|>=|<=|>|<)\s*")
_NUM = re.compile(r"(\d{1,40}(?:\.\d{0,40})?|\.\d{1,40})(?:[eE][-+]?\d{1,3})?\s*")
_BOUND = re.compile(r"\s*<=\s*(\d+)\s*")


def parse_property(text: str, path: str = "<property>") -> PropertySyntax:
    """The temporal layer of one property; an ``InputError`` located at the first thing that does
    not read (a Span on line 1 of ``text``, registered by the caller under ``path``)."""
    m = _HEAD.match(text)
    if not m:
        raise _fail(
            path, text, len(text) - len(text.lstrip()), "a property starts with P, Pmin, Pmax, R, Rmin or Rmax", HINT
        )
    head = m.group(1)
    kind = head[0]
    opt = head[1:] or None
    i = m.end()
    c = _CMP.match(text, i)
    if not c:
        raise _fail(path, text, i, f"expected '=?' or a comparison (>=, >, <=, <) after {head}", HINT)
    op = None if c.group(1) == "=?" else c.group(1)
    i = c.end()
    bound: Rational | None = None
    if op is not None:
        n = _NUM.match(text, i)
        if not n:
            raise _fail(path, text, i, f"expected a number after {op}", HINT)
        bound = _bound_of(n.group(0).strip())
        if kind == "P" and bound > 1:
            raise _fail(path, text, i, f"a probability bound is at most 1, not {n.group(0).strip()}")
        i = n.end()
        if opt is not None:
            raise _fail(
                path,
                text,
                m.start(1),
                f"{head} asks for a value: write {head}=?, or P{op}{n.group(0).strip()} for a bound that must hold "
                "under every strategy",
            )
    if i >= len(text) or text[i] != "[":
        raise _fail(path, text, i, "expected '[' and the path formula", HINT)
    close = text.rfind("]")
    if close <= i or text[close + 1 :].strip():
        at = close + 1 if close > i else len(text)
        raise _fail(path, text, at, "expected the property to end with ']'", HINT)
    body_start = i + 1
    body = text[body_start:close]
    lead = len(body) - len(body.lstrip())
    j = body_start + lead
    rest = text[j:close]
    if kind == "R":
        cm = re.match(r"C\s*<=\s*(\d+)\s*$", rest)
        if cm:
            return PropertySyntax(text, kind, opt, op, bound, "C", _steps(path, text, j, cm.group(1)), None, None)
        if not re.match(r"F(?![A-Za-z0-9_'])", rest):
            raise _fail(path, text, j, "an expected-actions property is R=? [ F φ ] or R=? [ C<=k ]", HINT)
        phi = _state(path, text, j + 1, close)
        return PropertySyntax(text, kind, opt, op, bound, "F", None, None, phi)
    om = re.match(r"([FGX])(?![A-Za-z0-9_'])", rest)
    if om:
        oper = om.group(1)
        k = j + 1
        steps = None
        bm = _BOUND.match(text, k)
        if bm and oper == "X":
            raise _fail(path, text, bm.start(), "X is after the next action: it takes no step bound", HINT)
        if bm:
            steps = _steps(path, text, bm.start(1), bm.group(1))
            k = bm.end()
        return PropertySyntax(text, kind, opt, op, bound, oper, steps, None, _state(path, text, k, close))
    u = _until(body)
    if u is None:
        raise _fail(path, text, j, "expected a path formula: F φ, G φ, X φ or φ U ψ", HINT)
    at = body_start + u
    left = _state(path, text, body_start, at)
    k = at + 1
    steps = None
    bm = _BOUND.match(text, k)
    if bm:
        steps = _steps(path, text, bm.start(1), bm.group(1))
        k = bm.end()
    return PropertySyntax(text, kind, opt, op, bound, "U", steps, left, _state(path, text, k, close))


def _steps(path: str, text: str, at: int, digits: str) -> int:
    k = int(digits) if len(digits) <= 8 else MAX_STEPS + 1
    if k > MAX_STEPS:
        raise _fail(path, text, at, f"a step bound is at most {MAX_STEPS:,}")
    return k


def _state(path: str, text: str, start: int, end: int) -> StateText:
    s = text[start:end]
    lead = len(s) - len(s.lstrip())
    body = s.strip()
    if not body:
        raise _fail(path, text, start + lead, "expected a state formula here", HINT)
    return StateText(body, start + lead)


def _until(body: str) -> int | None:
    """The offset of the until operator: the word U outside every parenthesis (a fluent named U
    can still be written, in parentheses)."""
    depth = 0
    for k, ch in enumerate(body):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif (
            ch == "U"
            and depth == 0
            and (k == 0 or not (body[k - 1].isalnum() or body[k - 1] in "_'\""))
            and (k + 1 == len(body) or not (body[k + 1].isalnum() or body[k + 1] in "_'\""))
        ):
            return k
    return None


def _bound_of(text: str) -> Rational:
    """A bound as written, ``0.9``, ``.5``, ``1e-3``, exactly (the exponent is at most three digits)."""
    mantissa, _, exponent = text.lower().partition("e")
    value = rational(decimal_of(mantissa))
    e = int(exponent) if exponent else 0
    return value * 10**e if e >= 0 else value / 10**-e
