"""Hostile input that made dsctl slow or crash (issue 18): each test counts work or compares sizes,
never time."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import Any

from dsctl.core.values import format_value
from dsctl.lang.parse import errors
from dsctl.numbers import long_numbers
from tests.conftest import ROBOT, ROOT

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

    def __getitem__(self, key: Any) -> str:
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


# ---------------------------------------------------------------- small crashes (issue 18, item 7)


def _cli(args: list[str], env: dict[str, str] | None = None) -> Any:
    from click.testing import CliRunner

    from dsctl.cli import main

    return CliRunner().invoke(main, args, env=env)


def test_a_nul_in_a_named_path_is_a_located_error(tmp_path: Path) -> None:
    (tmp_path / "p.golog").write_text('theory "a\0b.bat";\nnil\n', encoding="utf-8")
    (tmp_path / "m.map").write_text('high "h\0.bat";\nlow "l\0.bat";\n', encoding="utf-8")
    for name, lines in (("p.golog", [1]), ("m.map", [1, 2])):
        res = _cli(["check", str(tmp_path / name)])
        assert res.exit_code == 1, res.output
        for line in lines:
            assert f"{name}:{line}:1: error[E004]:" in res.output, res.output
        assert "NUL character" in res.output and "\0" not in res.output
        assert "internal error" not in res.output


def test_a_cluster_address_dsctl_cannot_use_is_a_usage_error() -> None:
    from dsctl.analysis.shards import cluster_address

    golog = str(ROBOT / "robot.golog")
    for address, says in (
        ("tls://127.0.0.1:8786", "tls:// needs TLS certificates"),
        ("bogus address", "is not a scheduler address"),
        ("tcp://[::1", "is not a scheduler address"),
        ("tcp://127.0.0.1:99999", "port 99999 is not 1 to 65535"),
        ("ucx://h:1", "over tcp:// only"),
    ):
        res = _cli(["run", golog, "--samples", "4", "--cluster", address])
        assert res.exit_code == 2, (address, res.output)
        assert "error[E014]" in res.output and says in res.output, res.output
    assert cluster_address("127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    assert cluster_address("TCP://[::1]:08786") == "tcp://[::1]:8786"


def test_a_malformed_cluster_address_leaves_no_traceback_at_exit() -> None:
    # the half-built client failed again when it was collected at exit: a traceback after 20 s
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "dsctl", "run", str(ROBOT / "robot.golog"), "--samples", "4", "--cluster", "bogus"]
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and "E014" in res.stderr, res.stderr


def test_an_unusable_columns_gives_the_usual_output() -> None:
    from dsctl.output.render.console import columns

    args = ["run", str(ROBOT / "robot.golog"), "--enumerate"]
    usual = _cli(args)
    assert usual.exit_code == 0 and usual.output.strip()
    for value in ("0", "abc", "-5", "", " ", "٣"):
        res = _cli(args, env={"COLUMNS": value})
        assert (res.exit_code, res.output) == (0, usual.output), value
    for value, width in (("10", 40), ("1", 40), ("99999999999999999999", 400), ("9" * 5000, 400), ("0400", 400)):
        assert columns(value) == width
        res = _cli(args, env={"COLUMNS": value})
        assert res.exit_code == 0 and "termination probability" in res.output, value
        assert res.output == _cli(args, env={"COLUMNS": str(width)}).output, value  # laid out for the clamp
    wide = _cli(args, env={"COLUMNS": "99999999999999999999"})
    assert len(max(wide.output.splitlines(), key=len)) > 100  # 400 columns, not the 100 of a pipe
    assert _cli(["explain", "--help"], env={"COLUMNS": "0"}).exit_code == 0


def _interrupt(*args: object, **kwargs: object) -> Any:
    raise KeyboardInterrupt


def test_ctrl_c_during_the_analysis_prints_what_was_computed(monkeypatch: Any, tmp_path: Path) -> None:
    import dsctl.analysis.statistics as statistics

    args = ["run", str(ROBOT / "robot.golog"), "--enumerate", "--exact"]
    whole, whole_json = _cli(args), json.loads(_cli([*args, "--json"]).output)
    monkeypatch.setattr(statistics, "top_traces", _interrupt)
    res = _cli(args)
    assert res.exit_code == 130, res.output
    assert "partial result (interrupted during the analysis)" in res.output
    assert "the most likely traces and what follows them were not computed" in res.output
    prob = next(line for line in whole.output.splitlines() if line.startswith("termination probability"))
    assert prob in res.output.splitlines()  # the values computed are the whole chain's
    assert "most likely traces (of" not in res.output
    monkeypatch.setattr(statistics, "length_distribution", _interrupt)
    early = _cli(args)
    assert early.exit_code == 130 and prob in early.output.splitlines()
    assert "the run lengths and what follows them were not computed" in early.output
    assert "run length" not in early.output.replace("the run lengths", "")  # not an empty chart
    page = tmp_path / "r.html"
    assert _cli([*args, "--html", str(page)]).exit_code == 130
    report = page.read_text(encoding="utf-8")
    assert "interrupted during the analysis" in report and "Run length" not in report
    monkeypatch.undo()
    monkeypatch.setattr(statistics, "top_traces", _interrupt)
    part = _cli([*args, "--json"])
    assert part.exit_code == 130
    data = json.loads(part.output)
    assert data["partial"] is True and data["interrupted"] == "analysis" and data["traces"] == []
    assert data["termination_probability"] == whole_json["termination_probability"]
    assert whole_json["interrupted"] is None and whole_json["partial"] is False


def test_ctrl_c_before_the_first_value_prints_the_exploration(monkeypatch: Any) -> None:
    import dsctl.analysis.statistics as statistics

    args = ["run", str(ROBOT / "robot.golog"), "--enumerate"]
    monkeypatch.setattr(statistics, "reach", _interrupt)
    res = _cli(args)
    assert res.exit_code == 130, res.output
    assert "states: 176, transitions: 497" in res.output
    assert "no probability was computed" in res.output and "termination probability" not in res.output
    data = json.loads(_cli([*args, "--json"]).output)
    assert (data["states"], data["partial"], data["interrupted"]) == (176, True, "analysis")
    assert "termination_probability" not in data


def test_json_lines_are_inert_and_read_back() -> None:
    # found by the online protocol's fuzzer: an executor's error text, with a right-to-left
    # override, reached the terminal through run --online --json (and monitor --json's lines)
    from dsctl.output import jsonout
    from tests.hostile import HOSTILE, assert_inert

    obj = {"reason": "".join(HOSTILE), "n": 10**5000}
    text = jsonout.line(obj)
    assert_inert(text)
    with long_numbers():
        assert "\n" not in text and json.loads(text) == obj
