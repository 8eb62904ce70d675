"""Values of the resolved forms: sorts, ground actions, and how a value is written."""

from __future__ import annotations

from typing import Literal, Union

from ..numbers import RATIONALS, Rational, int_text

Value = Union[int, Rational, float, str, bool, "GroundAction"]
SortKind = Literal[
    "enum", "int", "real", "action", "bool", "unknown"
]  # unknown: a reference to an undeclared sort, already reported


# ---------------------------------------------------------------- sorts


class Sort:
    """A finite sort (an enumeration or an integer range), or one of the infinite ones: real, action."""

    __slots__ = ("name", "kind", "values", "_members", "lo", "hi")

    def __init__(self, name: str, kind: SortKind, values: tuple[Value, ...] = (), lo: int = 0, hi: int = -1):
        self.name = name
        self.kind = kind
        self.values = values
        self._members = frozenset(values)
        self.lo = lo
        self.hi = hi

    @staticmethod
    def int_range(name: str, lo: int, hi: int) -> Sort:
        return Sort(name, "int", tuple(range(lo, hi + 1)), lo, hi)

    @property
    def finite(self) -> bool:
        return self.kind in ("enum", "int", "bool")

    @property
    def numeric(self) -> bool:
        return self.kind in ("int", "real")

    def __contains__(self, v: object) -> bool:
        if self.kind == "real":
            return isinstance(v, (int, float, *RATIONALS)) and not isinstance(v, bool)
        if self.kind == "action":
            return isinstance(v, GroundAction)
        return v in self._members

    def describe(self) -> str:
        if self.kind == "int" and self.values and self.values == tuple(range(self.lo, self.hi + 1)):
            return f"{self.name} ({self.lo}..{self.hi})"
        if self.kind == "enum":
            shown = ", ".join(str(v) for v in self.values[:6])
            more = ", …" if len(self.values) > 6 else ""
            return f"{self.name} {{{shown}{more}}}"
        return self.name

    def __repr__(self) -> str:
        return f"Sort({self.name})"


REAL = Sort("real", "real")
ACTION = Sort("action", "action")
BOOL = Sort("bool", "bool", (False, True))


class GroundAction:
    """A ground action with all its arguments, nature's included; interned by the model."""

    __slots__ = ("name", "args", "_hash", "_str")

    def __init__(self, name: str, args: tuple[Value, ...]):
        self.name = name
        self.args = args
        self._hash = hash((name, args))
        self._str = f"{name}({','.join(format_value(a) for a in args)})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GroundAction) and self.name == other.name and self.args == other.args

    def __hash__(self) -> int:
        return self._hash

    def __str__(self) -> str:
        return self._str

    def pretty(self) -> str:
        return f"{self.name}({', '.join(format_value(a) for a in self.args)})"

    def __repr__(self) -> str:
        return f"GroundAction({self._str})"


def format_value(v: object) -> str:
    """Values as the languages write them: ``-1``, ``0.8``, ``2/3``, ``near``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, RATIONALS):
        if v.denominator == 1:
            return int_text(v.numerator)
        if _decimal_places(int(v.denominator)) is not None:
            return _decimal(v)
        return f"{int_text(v.numerator)}/{int_text(v.denominator)}"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, int):
        return int_text(v)  # any size: str() refuses more than 4300 digits outside a command
    return str(v)


def _decimal_places(d: int) -> int | None:
    """How many decimal places ``n/d`` (in lowest terms) takes, when ``d`` is ``2**a * 5**b``: max(a, b).

    None for any other denominator. Found from the bit length, not by dividing out 2s and 5s one
    at a time: that is quadratic in a literal of 40,000 digits (issue 18, item 6)."""
    a = (d & -d).bit_length() - 1
    odd = d >> a
    if odd == 1:
        return a
    if odd % 5:  # most denominators (2/3, an exact probability's): no power of 5 to compute
        return None
    b = max(1, round((odd.bit_length() - 1) / _LOG2_5))
    for guess in (b, b - 1, b + 1):
        if guess > 0 and 5**guess == odd:
            return max(a, guess)
    return None


_LOG2_5 = 2.321928094887362  # log2(5)


def _decimal(v: Rational) -> str:
    """The decimal numeral of ``v``, whose denominator is ``2**a * 5**b``: all of its digits, scaled
    to a whole number at once (a digit at a time with rational arithmetic is quadratic)."""
    sign = "-" if v < 0 else ""
    n, d = abs(int(v.numerator)), int(v.denominator)
    k = _decimal_places(d)
    assert k is not None
    if k == 0:
        return f"{sign}{int_text(n)}"
    digits = int_text(n * (10**k // d)).rjust(k + 1, "0")
    return f"{sign}{digits[:-k]}.{digits[-k:]}"
