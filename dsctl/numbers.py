"""How dsctl writes numbers: exact rationals as ``p/q`` (JSON strings), floats with enough digits."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from fractions import Fraction
from typing import Union

Num = Union[Fraction, float, int]

MAX_LITERAL_DIGITS = 100_000
"""The longest number literal dsctl reads (longer ones get a located error): reading a decimal
numeral takes time quadratic in its length, so input could otherwise stall dsctl."""

_CHUNK = 2000  # well below Python's limit on int <-> str conversions (4300 digits by default)


def int_of(digits: str) -> int:
    """The whole number a string of decimal digits names, however long (Python's ``int(str)``
    refuses more than 4300 digits)."""
    if len(digits) <= _CHUNK:
        return int(digits)
    k = len(digits) // 2
    return int_of(digits[:-k]) * 10**k + int_of(digits[-k:])


def decimal_of(text: str) -> int | Fraction:
    """A number literal, ``12`` or ``0.25`` or ``.5``, exactly, however many digits it has."""
    whole, _, frac = text.partition(".")
    if not _:
        return int_of(whole)
    return Fraction(int_of((whole or "0") + frac), 10 ** len(frac))


def int_text(n: int) -> str:
    """The decimal numeral of ``n``, however large (``str(n)`` refuses more than 4300 digits)."""
    if n < 0:
        return "-" + int_text(-n)
    if n < 10**_CHUNK:
        return str(n)
    k = (n.bit_length() * 3 // 10) // 2  # about half of the digits
    hi, lo = divmod(n, 10**k)
    return int_text(hi) + int_text(lo).rjust(k, "0")


@contextmanager
def long_numbers() -> Iterator[None]:
    """Python's limit on int <-> str conversions lifted while inside (each command runs inside), so
    that every message and output can show a value of any size. The limit guards against input that
    makes conversions slow; dsctl's own guard is MAX_LITERAL_DIGITS, and computed values (exact
    probabilities) cost more to compute than to print."""
    if not hasattr(sys, "get_int_max_str_digits"):
        yield
        return
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        yield
    finally:
        sys.set_int_max_str_digits(old)


def fraction_text(x: Fraction) -> str:
    """``p/q`` (or ``p`` when whole), however many digits."""
    return int_text(x.numerator) if x.denominator == 1 else f"{int_text(x.numerator)}/{int_text(x.denominator)}"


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
        return fraction_text(x)
    if isinstance(x, float) and (x != x or x in (float("inf"), float("-inf"))):
        return None
    if isinstance(x, int):
        return x
    return float(x)
