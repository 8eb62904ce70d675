"""dsctl's one number layer: the exact rational type, how rationals are made (from ints, from decimal
or ``p/q`` text), written (``p/q``, JSON strings), turned into floats and compared, and how numbers
are shown to people.

Every engine makes its rationals through this module (``rational``, ``ZERO``, ``ONE``,
``decimal_of``, ``rational_of_text``) and tests for them with ``isinstance(x, Rational)``, never by
naming ``fractions.Fraction``: so the rational arithmetic can come from a faster library.

Backends: Python's ``fractions.Fraction`` always; ``gmpy2.mpq`` (GMP) when gmpy2 is installed, e.g.
with ``pip install 'dsctl[fast]'``, which is then chosen by itself. The environment variable
``DSCTL_RATIONALS`` (``fraction`` or ``gmpy2``) chooses one by name. Both give identical results:
every rational is exact, whole values are Python ints wherever they become values of a sort
(``whole``), floats are the correctly rounded ones, and texts are the same.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from fractions import Fraction
from typing import TYPE_CHECKING, Union

BACKENDS = ("fraction", "gmpy2", "flint")
"""The rational arithmetics dsctl can run on, the fastest installed one first when none is chosen."""


def _backend() -> tuple[str, type]:
    """The rational class to use: the one ``DSCTL_RATIONALS`` names, else gmpy2's if installed."""
    wanted = os.environ.get("DSCTL_RATIONALS", "").strip().lower()
    if wanted not in ("", *BACKENDS):
        wanted = ""  # an unknown name: the default (a program must not fail over this)
    if wanted == "flint":
        try:
            from flint import fmpq
        except ImportError:
            pass
        else:
            return "flint", fmpq
    if wanted in ("", "gmpy2"):
        try:
            from gmpy2 import mpq
        except ImportError:
            pass  # not installed: Fraction (a choice by name too, since results are the same)
        else:
            return "gmpy2", mpq
    return "fraction", Fraction


if TYPE_CHECKING:
    Rational = Fraction  # the backends have Fraction's arithmetic; typed as Fraction
    BACKEND: str
else:
    BACKEND, Rational = _backend()
"""``BACKEND`` names the rational arithmetic in use; ``Rational`` is its class."""

RATIONALS: tuple[type[Rational], ...] = tuple({Rational, Fraction})
"""The rational types the output functions accept: the backend's, and Fraction (from a library
caller), so that ``short``, ``to_json`` and ``format_value`` never fail on either."""

Num = Union[Rational, float, int]

ZERO: Rational = Rational(0)
ONE: Rational = Rational(1)
HALF: Rational = Rational(1, 2)


def rational(p: int | Rational | Fraction | float = 0, q: int = 1) -> Rational:
    """The exact rational ``p/q`` (``q`` must not be 0) in the arithmetic in use; a float gives the
    rational it is exactly (``0.1`` is 3602879701896397/36028797018963968)."""
    if type(p) is Rational:
        return p if q == 1 else p / q
    if isinstance(p, float):
        n, d = p.as_integer_ratio()  # ValueError for nan and inf, as Fraction(nan) raises
        return Rational(n, d * q)
    if isinstance(p, Fraction):
        return Rational(p.numerator, p.denominator * q)
    return Rational(int(p), q)


def num_den(x: Rational) -> tuple[int, int]:
    """Numerator and denominator (> 0) as Python ints."""
    return int(x.numerator), int(x.denominator)


def whole(x: Rational) -> int | Rational:
    """``x`` as a Python int when it is whole (as sorts hold whole values), else ``x``."""
    return int(x.numerator) if x.denominator == 1 else x


def to_float(x: Num) -> float:
    """The float nearest to ``x`` (every backend rounds correctly; 0.0 or inf beyond float's range)."""
    if isinstance(x, RATIONALS):
        n, d = num_den(x)
        try:
            return n / d  # Python's int division rounds correctly, as Fraction's float() does
        except OverflowError:
            return float("inf") if n > 0 else float("-inf")
    return float(x)


def less(a: Num, b: Num) -> bool:
    """``a < b`` exactly, also between a float and a rational (a float is the rational it is exactly;
    Fraction and gmpy2 compare so themselves, python-flint's fmpq refuses floats)."""
    if isinstance(a, float) and isinstance(b, RATIONALS):
        if not math.isfinite(a):
            return a < 0  # -inf is below every rational; inf and nan are not
        a = rational(a)
    elif isinstance(b, float) and isinstance(a, RATIONALS):
        if not math.isfinite(b):
            return b > 0
        b = rational(b)
    return a < b


def rational_of_text(text: str) -> Rational:
    """A number written ``0.95``, ``.5``, ``3``, ``19/20`` or ``-1/2``, exactly; ValueError otherwise
    (no floats' exponents, no blanks inside, no ``nan``: what a person writes for a probability)."""
    t = text.strip()
    sign = 1
    if t[:1] in ("-", "+"):
        sign = -1 if t[0] == "-" else 1
        t = t[1:]
    p, slash, q = t.partition("/")
    if slash:
        if not (p.isdigit() and q.isdigit() and p.isascii() and q.isascii()):
            raise ValueError(f"not a number: {text!r}")
        den = int_of(q)
        if den == 0:
            raise ValueError(f"zero denominator: {text!r}")
        return rational(sign * int_of(p), den)
    whole_part, dot, frac = t.partition(".")
    digits = whole_part + frac
    if not digits or not digits.isdigit() or not digits.isascii() or (dot and not frac and not whole_part):
        raise ValueError(f"not a number: {text!r}")
    return rational(sign * int_of(digits or "0"), 10 ** len(frac))


MAX_LITERAL_DIGITS = 100_000
"""The longest number literal dsctl reads (longer ones get a located error): reading a decimal
numeral takes time quadratic in its length, so input could otherwise stall dsctl."""

_CHUNK = 2000  # well below Python's limit on int <-> str conversions (4300 digits by default)
_SMALL = 10**_CHUNK  # below it, str() is enough (computed once: it is a 2,001-digit number)


def int_of(digits: str) -> int:
    """The whole number a string of decimal digits names, however long (Python's ``int(str)``
    refuses more than 4300 digits)."""
    if len(digits) <= _CHUNK:
        return int(digits)
    k = len(digits) // 2
    return int_of(digits[:-k]) * 10**k + int_of(digits[-k:])


def decimal_of(text: str) -> int | Rational:
    """A number literal, ``12`` or ``0.25`` or ``.5``, exactly, however many digits it has."""
    whole_part, dot, frac = text.partition(".")
    if not dot:
        return int_of(whole_part)
    return rational(int_of((whole_part or "0") + frac), 10 ** len(frac))


def int_text(n: int) -> str:
    """The decimal numeral of ``n``, however large (``str(n)`` refuses more than 4300 digits)."""
    n = int(n)  # a backend's own integer type (gmpy2's mpz) too
    if n < 0:
        return "-" + int_text(-n)
    if n < _SMALL:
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


def fraction_text(x: Rational) -> str:
    """``p/q`` (or ``p`` when whole), however many digits: the text and JSON form of a rational."""
    n, d = num_den(x)
    return int_text(n) if d == 1 else f"{int_text(n)}/{int_text(d)}"


def zero_of(exact: bool) -> Rational | float:
    """0 in the arithmetic of a computation: exact rationals or floats."""
    return ZERO if exact else 0.0


def one_of(exact: bool) -> Rational | float:
    """1 in the arithmetic of a computation: exact rationals or floats."""
    return ONE if exact else 1.0


def share(k: int, n: int, exact: bool) -> Rational | float:
    """``k/n`` in the arithmetic of a computation (a uniform choice among n)."""
    return rational(k, n) if exact else k / n


SHOWN_DENOMINATORS = 10**6
"""The largest denominator ``short`` writes a rational with (``p/q``); beyond it, a decimal marked ≈."""


def short(x: Num | None, digits: int = 4) -> str:
    """For people: a float as ``0.2727`` (``digits`` places), ``∞``; an exact rational as ``p/q`` when
    its denominator is at most SHOWN_DENOMINATORS (``3/11``, ``1``), else as a decimal marked as
    rounded: ``≈0.3333``, ``≈1 - 2.2e-11``, ``≈1e-400`` (docs/cli.md, "How numbers are printed")."""
    if x is None:
        return "–"
    if isinstance(x, float) and x == float("inf"):
        return "∞"
    if isinstance(x, RATIONALS):
        n, d = num_den(x)
        if d == 1:
            return int_text(n)
        if d <= SHOWN_DENOMINATORS:
            return f"{int_text(n)}/{d}"
        f = to_float(x)
        near = round(f)
        if f == 0.0 or near != 0 and abs(f - near) < 1e-12 * abs(f):
            return _tiny(x)  # too close to 0 (or a whole number) for a float: say how close
        return "≈" + _g(f, digits)
    if isinstance(x, int):
        return str(x)
    return _g(float(x), digits)


def _tiny(x: Rational) -> str:
    """A rational too close to 0 or 1 for floating point, written as 10 to a power."""
    near = int(round(x))
    gap = abs(x - near)
    if gap == 0:
        return str(near)
    n, d = num_den(gap)
    exp = math.floor(math.log10(n) - math.log10(d))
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
    """A probability in a table: ``.273``, ``1``, ``0``, ``<.001``, ``>.999``. ``1`` and ``0`` only for
    exactly 1 and 0: a value that rounds to them (an exact one too close to 1 for a float, or a float
    that rounds up) reads ``>.999`` or ``<.001``, so that nothing uncertain reads as certain."""
    if x == 1:
        return "1"
    if x == 0:
        return "0"
    f = to_float(x)
    if f < 10**-digits:
        return f"<.{'0' * (digits - 1)}1"
    s = f"{f:.{digits}f}"
    if not s.startswith("0"):  # 1.000: below 1, but not by enough to show
        return f">.{'9' * digits}"
    return s[1:]


def to_json(x: Num | None) -> object:
    """Exact numbers as ``"p/q"`` strings, floats as floats, infinity as None."""
    if x is None:
        return None
    if isinstance(x, RATIONALS):
        return fraction_text(x)
    if isinstance(x, float) and (x != x or x in (float("inf"), float("-inf"))):
        return None
    if isinstance(x, int):
        return x
    return float(x)
