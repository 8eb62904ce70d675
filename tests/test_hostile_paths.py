"""Hostile input that made dsctl slow or crash (issue 18): each test counts work or compares sizes,
never time."""

from __future__ import annotations

import sys
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from dsctl.core.values import format_value
from dsctl.lang.parse import errors
from dsctl.numbers import long_numbers

# ---------------------------------------------------------------- quadratic paths (issue 18, item 6)


def _python_steps(fn: Callable[[], object]) -> int:
    """How many lines of Python ``fn`` runs (a count of work that does not depend on the machine)."""
    steps = 0

    def tracer(frame: Any, event: str, arg: object) -> Any:
        nonlocal steps
        if event == "line":
            steps += 1
        return tracer

    sys.settrace(tracer)
    try:
        fn()
    finally:
        sys.settrace(None)
    return steps


def _reference_decimal(v: Fraction) -> str:
    """The digit-at-a-time expansion (the former way): the reference for the scaled one."""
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
    return f"{sign}{whole}.{''.join(digits)}"


def test_decimals_are_written_as_before() -> None:
    cases = [Fraction(n, 2**a * 5**b) for n in (1, -1, 3, 7, -123, 10**6 + 1) for a in range(7) for b in range(7)]
    cases += [Fraction(int("9" * 300), 10**300), Fraction(-1, 2**70), Fraction(3, 5**90), Fraction(10**40 + 1, 2**3)]
    for v in cases:
        if v.denominator != 1:
            assert format_value(v) == _reference_decimal(v), v
    assert format_value(Fraction(1, 3)) == "1/3"
    assert format_value(Fraction(7, 2 * 3 * 5)) == "7/30"
    assert format_value(Fraction(1, 5**40 * 3)) == f"1/{5**40 * 3}"


def test_a_long_decimal_is_written_in_steps_that_do_not_grow_with_its_digits() -> None:
    # A 40,000-digit literal was quoted in a message digit by digit with rational arithmetic: 44 s.
    short = Fraction((10**1000 - 1) // 9, 10**1000)  # 0.111...1
    long = Fraction((10**16000 - 1) // 9, 10**16000)
    with long_numbers():
        assert format_value(long) == "0." + "1" * 16000
    few, many = _python_steps(lambda: format_value(short)), _python_steps(lambda: format_value(long))
    assert many <= few + 200, (few, many)  # the former expansion ran a loop per digit


class _CountingText(str):
    """A text that counts the characters its readers take from it, by index or slice."""

    taken = 0

    def __getitem__(self, key: Any) -> str:  # type: ignore[override]
        got = str.__getitem__(self, key)
        _CountingText.taken += len(got)
        return got


def test_the_word_before_a_syntax_error_is_found_without_reading_the_file_before_it() -> None:
    # A long comment line before a syntax error: the word before the error was looked for with a
    # regular expression over all the text before it, quadratic in the comment (over 60 s for 100 KB).
    text = _CountingText("// " + "x" * 100_000 + "\n⟨sonar(3), move @@")
    end = text.index(" @@")
    _CountingText.taken = 0
    assert errors._previous_word(text, end) == ("move", end - 4)
    assert _CountingText.taken <= 20, _CountingText.taken
    _CountingText.taken = 0
    assert errors._previous_token_end(text, len(text) - 2) == end
    assert _CountingText.taken <= 20, _CountingText.taken


def test_previous_token_and_word_as_before() -> None:
    cases = [
        ("a b", 3, 3),
        ("foo  // c\n  ", 12, 3),
        ("x /* y */ ", 10, 1),
        ('p "a // b" ', 11, 10),
        ("# c\n# d\n", 8, 0),
        ("abc1 # x", 8, 4),
        ("3abc", 4, 4),
    ]
    for text, pos, want in cases:
        assert errors._previous_token_end(text, pos) == want, text
    assert errors._previous_word("foo bar_1", 9) == ("bar_1", 4)
    assert errors._previous_word("12ab", 4) == ("ab", 2)
    assert errors._previous_word("x 12", 4) is None
    assert errors._previous_word("", 0) is None
    assert errors._previous_word("Größe", 5) == ("Größe", 0)
