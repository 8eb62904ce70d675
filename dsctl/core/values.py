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
        d = v.denominator
        while d % 2 == 0:
            d //= 2
        while d % 5 == 0:
            d //= 5
        if d == 1:
            return _decimal(v)
        return f"{int_text(v.numerator)}/{int_text(v.denominator)}"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, int):
        return int_text(v)  # any size: str() refuses more than 4300 digits outside a command
    return str(v)


def _decimal(v: Rational) -> str:
    sign = "-" if v < 0 else ""
    v = abs(v)
    whole = v.numerator // v.denominator
    rest = v - whole
    digits = []
    while rest:
        rest *= 10
        d = rest.numerator // rest.denominator
        digits.append(str(d))
        rest -= d
    return f"{sign}{int_text(whole)}.{''.join(digits)}"
