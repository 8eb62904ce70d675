"""How dsctl writes numbers: exact rationals as ``p/q`` (JSON strings), floats with enough digits."""

from __future__ import annotations

from fractions import Fraction
from typing import Union

Num = Union[Fraction, float, int]


def zero_of(exact: bool) -> Fraction | float:
    """0 in the arithmetic of a computation: exact rationals or floats."""
    return Fraction(0) if exact else 0.0


def one_of(exact: bool) -> Fraction | float:
    """1 in the arithmetic of a computation: exact rationals or floats."""
    return Fraction(1) if exact else 1.0


def short(x: Num | None, digits: int = 4) -> str:
    """For people: ``0.2727``, ``1``, ``3/11`` when exact and small, ``inf``."""
    if x is None:
        return "–"
    if isinstance(x, float) and x == float("inf"):
        return "∞"
    if isinstance(x, Fraction):
        if x.denominator == 1:
            return str(x.numerator)
        if x.denominator <= 10_000 and abs(x.numerator) <= 10_000_000:
            return f"{x.numerator}/{x.denominator}"
        f = float(x)
        if f == 0.0 or f in (1.0, -1.0) and x not in (1, -1):
            return _tiny(x)  # too close to 0 (or 1) for a float: say how close
        return _g(f, digits)
    if isinstance(x, int):
        return str(x)
    return _g(x, digits)


def _tiny(x: Fraction) -> str:
    """A rational too close to 0 or 1 for floating point, written as 10 to a power."""
    import math

    near = round(x)
    gap = abs(x - near)
    if gap == 0:
        return str(near)
    exp = math.floor(math.log10(gap.numerator) - math.log10(gap.denominator))
    around = "" if near == 0 else f"{near} {'-' if x < near else '+'} "
    return f"{around}≈1e{exp}"


def _g(x: float, digits: int) -> str:
    if x == 0:
        return "0"
    near = round(x)
    gap = x - near
    if near != 0 and abs(gap) < 1e-12 * abs(x) and abs(x) < 1e12:
        return str(int(near))  # floating-point noise around a whole number
    if near != 0 and abs(gap) < 10**-digits:
        # close to a whole number but not equal to it: say how close, e.g. 1 - 2.2e-11
        return f"{int(near)} {'+' if gap > 0 else '-'} {abs(gap):.1e}"
    if 1e-4 <= abs(x) < 1e6:
        s = f"{x:.{digits}f}".rstrip("0").rstrip(".")
        if s in ("0", "-0"):
            return f"{x:.{digits}g}"
        return s
    return f"{x:.{digits - 1}e}"


def prob(x: Num, digits: int = 3) -> str:
    """A probability in a table: ``.273``, ``1``, ``0``, ``<.001``."""
    f = float(x)
    if f == 1:
        return "1"
    if f == 0:
        return "0"
    if f < 10**-digits:
        return f"<.{'0' * (digits - 1)}1"
    s = f"{f:.{digits}f}"
    return s[1:] if s.startswith("0") else s


def to_json(x: Num | None) -> object:
    """Exact numbers as ``"p/q"`` strings, floats as floats, infinity as None."""
    if x is None:
        return None
    if isinstance(x, Fraction):
        return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
    if isinstance(x, float) and (x != x or x in (float("inf"), float("-inf"))):
        return None
    if isinstance(x, int):
        return x
    return float(x)
