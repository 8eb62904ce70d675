"""Fuzzing dsctl's other ways in with hypothesis: the online protocol, monitor feeds and every output
option (issue 18, item 7). The front end's fuzzer is tests/lang/test_fuzz.py; the hostile text both
use is tests/hostile.py.

Properties, for every input: an answer or a diagnostic with exit status 0, 1 or 2 (130 never, 70
never: an internal error is a bug), nothing on the terminal that acts on it, JSON output that
parses, and HTML that keeps its content security policy.

  (a) ``run --online`` against a fake executor that answers each action with a fuzzed line (good
      answers, wrong arities, values outside the sorts, huge and non-finite numbers, deep nesting,
      bytes that are not UTF-8, hostile text, an executor that stops);
  (b) ``monitor`` fed mutated and hostile action lines on its standard input, as text and as JSON;
  (c) every output option (``--json``, ``--html``, ``--csv``, ``--trace-out``, ``export``) of every
      command on a mutated domain file.

The number of inputs per property is small enough for the normal test run; set DSCTL_FUZZ_EXAMPLES
for a long run (docs/ARCHITECTURE.md, Tests).
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.cli import main
from dsctl.numbers import long_numbers
from tests.conftest import DOMAINS, ROBOT
from tests.hostile import HOSTILE, assert_inert
from tests.lang.test_fuzz import KIND_OF_SUFFIX, TEXTS, mutate, mutated_file


def fuzz(default: int) -> Any:
    """Hypothesis settings: ``default`` inputs, or DSCTL_FUZZ_EXAMPLES for a long run."""
    n = int(os.environ.get("DSCTL_FUZZ_EXAMPLES") or default)
    return settings(
        max_examples=n, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
    )


def invoke(args: list[str], stdin: str | bytes | None = None) -> Any:
    return CliRunner().invoke(main, args, input=stdin)


def assert_answer(res: Any, args: list[str], allowed: tuple[int, ...] = (0, 1, 2)) -> None:
    assert res.exit_code != 70, (args, res.output[-3000:])
    assert res.exit_code in allowed, (args, res.exit_code, res.output[-3000:])
    assert_inert(res.output)


def json_values(text: str) -> list[object]:
    """``text`` read as JSON values one after another (JSON lines, or one indented object): a
    ValueError when any part of it is not JSON."""
    dec, i = json.JSONDecoder(), 0
    values: list[object] = []
    with long_numbers():
        while True:
            while i < len(text) and text[i] in " \t\r\n":
                i += 1
            if i == len(text):
                return values
            value, i = dec.raw_decode(text, i)
            values.append(value)


# ---------------------------------------------------------------- (a) the online protocol

_EXECUTOR = r"""
import sys
answers = [bytes.fromhex(h) for h in sys.argv[1].split(",") if h] if len(sys.argv) > 1 else []
for line in sys.stdin.buffer:
    if b'"end"' in line[:20] or not answers:
        break
    sys.stdout.buffer.write(answers.pop(0))
    sys.stdout.buffer.flush()
"""


def _nature(v: object) -> str:
    return '{"nature": [' + (v if isinstance(v, str) else json.dumps(v)) + "]}\n"


# Found by this fuzzer: a number JSON reads as an infinite float was an internal error (OverflowError:
# cannot convert Infinity to integer ratio). The online loop now refuses it, naming the step.
NON_FINITE = ["1e400", "-1e400", "Infinity", "-Infinity"]


ANSWER = st.one_of(
    st.integers(-3, 8).map(_nature),  # sonar readings and move outcomes: in the sort and out of it
    st.integers(-12, 23).map(_nature),
    st.sampled_from(
        [
            '{"nature": []}\n',
            '{"nature": [1, 2]}\n',
            '{"nature": "3"}\n',
            '{"nature": null}\n',
            "{}\n",
            "[]\n",
            "3\n",
            "null\n",
            '"text"\n',
            _nature(1.5),
            _nature(0.0),
            _nature("3"),
            _nature("NaN"),
            *(_nature(x) for x in NON_FINITE),
            _nature('"1/2"'),
            _nature('"-0"'),
            _nature('" 3"'),
            _nature("true"),
            _nature("9" * 5000),
            _nature('"' + "9" * 5000 + '"'),
            _nature("[[[[1]]]]"),
            _nature("{}"),
            "[" * 100_000 + "\n",
            '{"nature": [3], "extra": {"a": [1, 2, {"b": null}]}}\n',
            '{"nature": [3]}{"nature": [3]}\n',
            '{"nature": [3]}',  # no newline: the executor then stops
            "\n",
            "   \n",
            "not json\n",
            "x" * 200_000 + "\n",
        ]
    ),
    st.sampled_from(HOSTILE).map(lambda h: json.dumps({"error": h}) + "\n"),
    st.sampled_from(HOSTILE).map(lambda h: h + "\n"),
    st.sampled_from(HOSTILE).map(lambda h: _nature(json.dumps(h))),
    st.binary(max_size=40).map(lambda b: b.decode("latin-1") + "\n"),
)


@pytest.mark.parametrize("number", NON_FINITE)
def test_online_non_finite_answer_is_a_diagnostic(number: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "executor.py"
        exe.write_text(_EXECUTOR, encoding="utf-8")
        command = f"{sys.executable} -S {exe} {_nature(number).encode().hex()}"
        args = ["run", str(ROBOT / "robot.golog"), "--online", "--executor", command, "--max-actions", "4"]
        assert_answer(invoke(args), args)


@fuzz(8)
@given(
    answers=st.lists(ANSWER, max_size=6),
    program=st.sampled_from(["robot.golog", "goto.golog"]),
    output=st.sampled_from([[], ["--json"], ["--trace-out", "{tmp}/run.trace"], ["--exact"]]),
)
def test_online_runs_answer_every_executor_line(answers: list[str], program: str, output: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        exe = Path(tmp) / "executor.py"
        exe.write_text(_EXECUTOR, encoding="utf-8")
        hexes = ",".join(a.encode("utf-8", "surrogateescape").hex() for a in answers)
        command = f"{sys.executable} -S {exe} {hexes}"
        opts = [o.format(tmp=tmp) for o in output]
        args = ["run", str(ROBOT / program), "--online", "--executor", command, "--timeout", "20",
                "--max-actions", "8", *opts]  # fmt: skip
        res = invoke(args)
        assert_answer(res, args)
        if "--json" in opts:
            json_values(res.output)
        trace = Path(tmp) / "run.trace"
        if trace.exists():  # the trace so far is a trace dsctl reads back
            back = invoke(["check", str(trace)])
            assert back.exit_code == 0, back.output


# ---------------------------------------------------------------- (b) monitor feeds

_ACTION_LINES = sorted(
    {
        a.strip() + "\n"
        for p, t in TEXTS.items()
        if p.suffix == ".trace"
        for a in t.replace("⟨", ",").replace("⟩", ",").split("),")
        if a.strip(" ,\n") and not a.lstrip().startswith("//")
    }
)
_ROBOT_ACTIONS = ["sonar(3)", "move(-1, 0)", "sonar(2)", "move(-1, -1)", "move(1, 1)", "sonar(1)"]


@st.composite
def feed(draw: st.DrawFn) -> str:
    """Lines of actions: the robot's, other domains', mutated, hostile, comments and blanks."""
    lines = draw(
        st.lists(
            st.one_of(
                st.sampled_from(_ROBOT_ACTIONS).map(lambda a: a + "\n"),
                st.sampled_from(_ACTION_LINES),
                st.sampled_from(_ROBOT_ACTIONS).flatmap(lambda a: mutate(a)).map(lambda a: a + "\n"),
                st.sampled_from(HOSTILE).map(lambda h: h + "\n"),
                st.sampled_from(["\n", "// a comment\n", "sonar(" + "9" * 5000 + ")\n", "move(1e400, 0)\n", "\ufeff"]),
            ),
            max_size=10,
        )
    )
    return "".join(lines)


@fuzz(15)
@given(lines=feed(), how=st.sampled_from([["robot.golog"], ["goto.golog"]]), as_json=st.booleans())
def test_monitor_answers_every_feed(lines: str, how: list[str], as_json: bool) -> None:
    args = ["monitor", str(ROBOT / how[0]), "-", *(["--json"] if as_json else [])]
    # as bytes: a lone surrogate of the mutations is bytes that are not UTF-8 on the standard input
    res = invoke(args, stdin=lines.encode("utf-8", "surrogatepass"))
    assert_answer(res, args)
    if as_json:
        json_values(res.output)


# ---------------------------------------------------------------- (c) every output option

# per kind of file: a command and its output options ({out} is a file in the temporary folder)
_OUTPUTS = {
    "golog": [
        ["run", "--seed", "1", "--max-actions", "20", "--json"],
        ["run", "--seed", "1", "--max-actions", "20", "--html", "{out}.html"],
        ["run", "--seed", "1", "--max-actions", "20", "--csv", "{out}.csv"],
        ["run", "--samples", "5", "--seed", "1", "--max-actions", "20", "--json"],
        ["run", "--samples", "5", "--seed", "1", "--max-actions", "20", "--html", "{out}.html"],
        ["run", "--enumerate", "--max-states", "200", "--json"],
        ["run", "--enumerate", "--max-states", "200", "--html", "{out}.html"],
        ["export", "--format", "prism", "--max-states", "200", "-o", "{out}.prism"],
        ["export", "--format", "drn", "--max-states", "200"],
        ["export", "--format", "dot", "--max-states", "200"],
    ],
    "map": [
        ["verify-mapping", "--max-pairs", "20", "--max-states", "200", "--json"],
        ["verify-mapping", "--max-pairs", "20", "--max-states", "200", "--html", "{out}.html"],
    ],
    "trace": [
        ["explain", "trace", "--program", str(ROBOT / "robot.golog"), "--json"],
        ["explain", "trace", "--program", str(ROBOT / "robot.golog"), "--html", "{out}.html"],
        ["explain", "trace", "--program", str(ROBOT / "robot.golog"), "--csv", "{out}.csv"],
        ["explain", "trace", "--program", str(ROBOT / "goto.golog"), "--json"],
    ],
    "bat": [["show"], ["check"]],
}


@fuzz(12)
@given(case=mutated_file(), which=st.integers(0, 20))
def test_every_output_option_on_mutated_files(case: tuple[Path, str], which: int) -> None:
    path, text = case
    kind = KIND_OF_SUFFIX[path.suffix]
    with tempfile.TemporaryDirectory() as tmp:
        for p, t in TEXTS.items():
            copy = Path(tmp) / "domains" / p.relative_to(DOMAINS)
            copy.parent.mkdir(parents=True, exist_ok=True)
            copy.write_text(t, encoding="utf-8")
        target = Path(tmp) / "domains" / path.relative_to(DOMAINS)
        target.write_text(text, encoding="utf-8")
        cmds = _OUTPUTS[kind]
        template = cmds[which % len(cmds)]
        out = str(Path(tmp) / "out")
        words = template[:2] if template[0] == "explain" else template[:1]
        args = [*words, str(target), *(a.format(out=out) for a in template[len(words) :])]
        res = invoke(args)
        # 3: verify-mapping found no violation within its bounds, but proved nothing (docs/cli.md)
        assert_answer(res, args, (0, 1, 2, 3) if args[0] == "verify-mapping" else (0, 1, 2))
        if "--json" in args:
            json_values(res.output)
        for written in Path(tmp).glob("out.*"):
            data = written.read_text(encoding="utf-8")
            if written.suffix == ".html":
                policy = data.split('http-equiv="Content-Security-Policy" content="', 1)[1].split('"', 1)[0]
                scripts = policy.split("script-src ", 1)[1].split(";")[0].split()
                assert scripts and all(src.startswith("'sha256-") for src in scripts), policy
            assert_inert(data.replace("\r\n", " ").replace("\n", " ").replace("\t", " "))
