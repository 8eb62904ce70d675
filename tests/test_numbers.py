"""The number layer (dsctl/numbers.py): making, writing, converting and comparing rationals, and
the same results from every rational backend that is installed."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dsctl import numbers as N

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------- the layer itself


@pytest.mark.parametrize(
    "text, value",
    [
        ("0.95", Fraction(19, 20)),
        (".5", Fraction(1, 2)),
        ("5.", Fraction(5)),
        ("3", Fraction(3)),
        ("19/20", Fraction(19, 20)),
        ("-1/2", Fraction(-1, 2)),
        (" 2/4 ", Fraction(1, 2)),
        ("+0.25", Fraction(1, 4)),
    ],
)
def test_rational_of_text_reads_decimals_and_fractions_exactly(text: str, value: Fraction) -> None:
    r = N.rational_of_text(text)
    assert isinstance(r, N.Rational) and r == N.rational(value)


@pytest.mark.parametrize("text", ["", ".", "1e5", "nan", "inf", "1/0", "1.5/2", "/2", "1/", "٣", "1 /2", "0x10"])
def test_rational_of_text_refuses_what_is_not_a_plain_number(text: str) -> None:
    with pytest.raises(ValueError):
        N.rational_of_text(text)


def test_rational_of_text_takes_numerals_longer_than_pythons_limit() -> None:
    r = N.rational_of_text("1/" + "3" * 6000)
    assert N.fraction_text(r) == "1/" + "3" * 6000


def test_rational_makes_the_backends_type_from_ints_fractions_and_floats() -> None:
    for x in (N.rational(3), N.rational(1, 3), N.rational(Fraction(2, 6)), N.rational(0.1), N.rational(N.HALF)):
        assert type(x) is N.Rational
    assert N.rational(0.1) == Fraction(0.1)  # the float's exact value, not 1/10
    assert N.rational(N.rational(1, 3), 2) == N.rational(1, 6)
    with pytest.raises(ValueError):
        N.rational(math.nan)


def test_whole_values_become_python_ints() -> None:
    w = N.whole(N.rational(6, 3))
    assert type(w) is int and w == 2
    assert N.whole(N.rational(1, 3)) == N.rational(1, 3)
    n, d = N.num_den(N.rational(-4, 6))
    assert (type(n), type(d), n, d) == (int, int, -2, 3)


@given(st.integers(-(10**40), 10**40), st.integers(1, 10**40))
def test_to_float_rounds_as_fraction_does(p: int, q: int) -> None:
    assert N.to_float(N.rational(p, q)) == float(Fraction(p, q))


def test_to_float_of_values_past_floats_range() -> None:
    assert N.to_float(N.rational(1, 10**400)) == 0.0
    assert N.to_float(N.rational(10**400)) == math.inf
    assert N.to_float(N.rational(-(10**400))) == -math.inf


@given(st.floats(allow_nan=False), st.integers(-(10**20), 10**20), st.integers(1, 10**20))
def test_less_compares_floats_with_rationals_exactly(f: float, p: int, q: int) -> None:
    r = N.rational(p, q)
    assert N.less(f, r) == (f < Fraction(p, q))
    assert N.less(r, f) == (Fraction(p, q) < f)


def test_less_is_exact_where_floats_round() -> None:
    third = N.rational(1, 3)
    assert N.less(1 / 3, third)  # 0.333...33 (a double) is below 1/3
    assert not N.less(third, 1 / 3)
    assert N.less(-math.inf, third) and not N.less(math.inf, third) and not N.less(math.nan, third)


def test_text_and_json_of_rationals_of_any_size() -> None:
    big = N.rational(10**5000 + 1, 3)
    text = N.fraction_text(big)
    assert text.endswith("/3") and len(text) == 5003
    assert N.to_json(big) == text and N.to_json(N.rational(4, 2)) == "2" and N.to_json(N.rational(1, 3)) == "1/3"
    assert N.short(N.rational(1, 3)) == "1/3" and N.short(N.rational(1, 10**400)) == "≈1e-400"


# ---------------------------------------------------------------- every backend, the same results


def _available(backend: str) -> bool:
    return backend == "fraction" or importlib.util.find_spec({"gmpy2": "gmpy2", "flint": "flint"}[backend]) is not None


def test_the_fastest_installed_backend_is_chosen_by_itself() -> None:
    env = {k: v for k, v in os.environ.items() if k != "DSCTL_RATIONALS"}
    out = subprocess.run(
        [sys.executable, "-c", "from dsctl import numbers; print(numbers.BACKEND)"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    assert out == ("gmpy2" if _available("gmpy2") else "fraction")


# Exact analyses, and float ones where float beliefs meet exact constants (θ, B(...) >= .9).
COMMANDS = [
    ["run", "--enumerate", "--exact", "domains/textbook/sonar3.golog", "--json"],
    ["run", "--enumerate", "--exact", "domains/robot/robot.golog", "--json"],
    ["run", "--enumerate", "--exact", "domains/textbook/toggle.golog"],
    ["run", "--enumerate", "domains/robot/robot.golog", "--json"],
    ["run", "domains/robot/goto.golog", "--samples", "200", "--seed", "3", "--json"],
    ["explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/robot.golog", "--json"],
    ["explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/robot.golog", "--exact"],
    ["verify-mapping", "domains/robot/goto.map", "--json"],
    ["verify-mapping", "domains/gripper/pick.map", "--threshold", "0.95", "--max-pairs", "300", "--json"],
    ["verify-mapping", "domains/robot/goto.map", "--exact", "--json"],
]

SCRIPT = """
import sys
from click.testing import CliRunner
from dsctl import numbers
from dsctl.cli import main
print(numbers.BACKEND)
for args in {commands!r}:
    r = CliRunner().invoke(main, args, catch_exceptions=False)
    print("=====", " ".join(args), "exit", r.exit_code)
    print(r.output)
"""


def _outputs(backend: str) -> tuple[str, str]:
    env = {**os.environ, "DSCTL_RATIONALS": backend, "COLUMNS": "100"}
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(commands=COMMANDS)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    chosen, _, rest = proc.stdout.partition("\n")
    return chosen, rest


@pytest.mark.parametrize("backend", ["gmpy2", "flint"])
def test_every_backend_gives_byte_identical_outputs(backend: str) -> None:
    if not _available(backend):
        extra = {"gmpy2": "fast", "flint": "flint"}[backend]
        pytest.skip(f"{backend} is not installed (pip install 'dsctl[{extra}]' brings it)")
    chosen, reference = _outputs("fraction")
    assert chosen == "fraction"
    chosen, theirs = _outputs(backend)
    assert chosen == backend  # the backend was in use, not a silent fall-back to Fraction
    assert theirs == reference
    for block in reference.split("=====")[1:]:
        head, _, body = block.partition("\n")
        assert " exit 70" not in head, (head, body[:400])  # no internal error in any of them
        if "--json" in head:
            json.loads(body)


def test_no_module_but_the_number_layer_names_fraction() -> None:
    """Every engine goes through dsctl/numbers.py, so the rational backend is one choice."""
    named = [
        str(p.relative_to(ROOT))
        for p in sorted((ROOT / "dsctl").rglob("*.py"))
        if p.name != "numbers.py" and "Fraction" in p.read_text(encoding="utf-8")
    ]
    assert named == []


def test_exact_numbers_are_printed_by_the_documented_rule() -> None:
    # denominators up to 10**6 as p/q, larger ones as a decimal marked ≈ (docs/cli.md, issue 17, item 7)
    assert N.short(N.rational(12_345, 100_003)) == "12345/100003"  # was 0.1234, with nothing to say it is rounded
    assert N.short(N.rational(999_999, 10**6)) == "999999/1000000"
    assert N.short(N.rational(123_456_789, 7)) == "123456789/7"
    assert N.short(N.rational(10**6, 3 * 10**6 + 1)) == "≈0.3333"
    assert N.short(N.rational(10**12 - 22, 10**12)) == "≈1 - 2.2e-11"
    assert N.short(N.rational(7 * 10**9 + 1, 10**7 + 1)) == "≈700 - 7.0e-05"
    assert N.short(N.rational(2 * 10**13, 3 * 10**10 + 1)) == "≈666.6667"
    assert N.short(1 - N.rational(1, 10**40)) == "1 - ≈1e-40"
    assert N.short(N.rational(1, 3)) == "1/3" and N.short(N.rational(5)) == "5"
    assert N.short(1 / 3) == "0.3333"  # a float is a float: never marked
    for x in (N.rational(1, 10**6 + 1), N.rational(2**70 + 1, 2**71), N.rational(10**30 + 7, 10**31)):
        assert N.short(x).startswith("≈") and N.to_json(x) == N.fraction_text(x)  # JSON stays exact


def test_a_proven_interval_that_looks_like_one_number() -> None:
    from dsctl.output.phrases import between

    eps = N.rational(1, 10**16 * 9)
    assert between(1 - eps, N.ONE) == "1  (proven to within ≈1.111e-17)"  # one end is 1 exactly
    third = N.rational(10**6, 3 * 10**6 + 1)
    assert between(third, third + eps) == "≈0.3333  (proven to within ≈1.111e-17)"
    assert between(N.rational(1, 4), N.rational(1, 2)) == "at least 1/4, at most 1/2"
    assert between(third, third) == "≈0.3333"


def test_a_probability_in_a_table_reads_certain_only_when_it_is() -> None:
    """The belief column prints 1 and 0 only for exactly 1 and 0: an exact degree just below 1 (which a
    float cannot tell from 1), or a float that rounds up to 1.000, reads >.999; one just above 0 reads
    <.001."""
    from dsctl.numbers import prob, rational

    assert prob(1) == "1" and prob(rational(1)) == "1" and prob(1.0) == "1"
    assert prob(0) == "0" and prob(rational(0)) == "0"
    assert prob(rational(1) - rational(1, 10**30)) == ">.999"
    assert prob(0.9996) == ">.999" and prob(0.9996, 2) == ">.99"
    assert prob(rational(1, 10**400)) == "<.001"
    assert prob(0.273) == ".273" and prob(rational(3, 11), 2) == ".27"


def test_a_bound_is_never_rounded_across_what_it_bounds() -> None:
    """'at least 0.0244' for 1/41 = 0.024390… was false: a lower bound is printed rounded down (a digit
    more where four digits would round it up), an upper bound rounded up; exact p/q stays as it is."""
    from dsctl.numbers import rational
    from dsctl.output.phrases import at_least, at_most, between

    assert at_least(1 / 41) == "0.02439" and float(at_least(1 / 41)) <= 1 / 41
    assert at_most(1 / 41) == "0.0244"
    assert at_least(rational(1, 41)) == "1/41"  # exact
    big = rational(10**7 + 1, 3 * 10**7)  # 0.33333336…: four digits round down, as a lower bound may
    assert at_least(big) == "≈0.3333"
    assert at_most(big).startswith("≈") and float(at_most(big).removeprefix("≈")) >= 10**7 / (3 * 10**7)
    assert between(1 / 41, 0.5) == "at least 0.02439, at most 0.5"
