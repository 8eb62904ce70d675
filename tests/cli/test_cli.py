"""The command line: exit codes, help, JSON schemas, and golden human output."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import GOLDEN, ROOT, dsctl, dsctl_json, usage_error

ROBOT = "domains/robot"  # relative: the goldens show paths as a user types them


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("COLUMNS", "100")


# ---------------------------------------------------------------- exit codes and help


def _every_command() -> list[list[str]]:
    """Every command and subcommand dsctl has, as registered (tests/cli/test_registry.py checks that
    every declared one is), and the group itself."""
    from dsctl.cli import main

    out: list[list[str]] = [[]]
    for name, cmd in sorted(main.commands.items()):
        out.append([name])
        out += [[name, sub] for sub in sorted(getattr(cmd, "commands", {}))]
    return out


@pytest.mark.parametrize("cmd", _every_command(), ids=lambda c: " ".join(c) or "dsctl")
def test_help(cmd: list[str]) -> None:
    code, out = dsctl(*cmd, "--help")
    assert code == 0 and re.search(rf"^Usage: \S+{''.join(' ' + c for c in cmd)} \[OPTIONS\]", out, re.MULTILINE), out


def test_exit_codes() -> None:
    assert dsctl("check", f"{ROBOT}/robot.golog")[0] == 0
    assert dsctl("check", f"{ROBOT}/robot-as-printed.bat")[0] == 1
    code, out = dsctl("check", "no/such/file.bat")
    assert code == 2 and "E002" in out and "Traceback" not in out
    code, out = dsctl("check", "README.md")
    assert code == 2 and "E003" in out
    usage_error("E010", "run", f"{ROBOT}/robot.golog", "--enumerate", "--seed", "1")
    assert dsctl("verify-mapping", f"{ROBOT}/goto.map")[0] == 0
    assert dsctl("verify-mapping", f"{ROBOT}/goto-as-printed.map")[0] == 1
    code, out = dsctl("run", f"{ROBOT}/robot-as-printed.golog", "--seed", "1")
    assert code == 1 and "E710" in out and "Traceback" not in out


def test_check_json() -> None:
    code, data = dsctl_json("check", f"{ROBOT}/robot-as-printed.bat")
    assert code == 1
    assert data["errors"] == 2 and data["warnings"] == 3
    d = data["diagnostics"][0]
    assert set(d) >= {"severity", "code", "message", "path", "line", "column"}


def test_show_reparses(tmp_path: Path) -> None:
    from dsctl.lang.parse import parse_file, parse_text

    for name in ("robot.bat", "goto.map", "goto.golog", "z_l.trace"):
        code, out = dsctl("show", f"{ROBOT}/{name}")
        assert code == 0
        original = parse_file(ROOT / ROBOT / name).tree
        again = parse_text(out, name.rsplit(".", 1)[1], str(tmp_path / name)).tree
        assert again is not None and original is not None
        assert _shape(again, root=True) == _shape(original, root=True), name


def _shape(node: object, root: bool = False) -> object:
    """A syntax tree with its positions and its file's path left out (the printed file lays it out anew,
    elsewhere): node classes, fields and values, recursively."""
    from dsctl.lang.syntax.base import Span

    if isinstance(node, Span):
        return None
    if isinstance(node, (list, tuple)):
        return [_shape(x) for x in node]
    if isinstance(node, dict):
        return {k: _shape(v) for k, v in node.items()}
    slots = [n for c in type(node).__mro__ for n in getattr(c, "__slots__", ())]
    fields = getattr(node, "__dataclass_fields__", None) or {n: None for n in slots}
    if not fields:
        return node
    return (
        type(node).__name__,
        {
            f: _shape(getattr(node, f))
            for f in fields
            if f != "span" and not (root and f == "path") and hasattr(node, f)
        },
    )


# ---------------------------------------------------------------- run


def test_run_json_schema() -> None:
    code, data = dsctl_json("run", f"{ROBOT}/robot.golog", "--seed", "3")
    assert code == 0
    (r,) = data["runs"]
    assert r["status"] == "terminated" and r["trace"][0].startswith("sonar(")
    assert all(" " not in a for a in r["trace"])
    step = r["steps"][1]
    assert set(step) >= {"action", "belief"}
    assert abs(sum(b["probability"] for b in step["belief"]) - 1) < 1e-9
    assert all(isinstance(b["world"], list) for b in step["belief"])
    assert data["summary"]["runs"] == 1


def test_run_exact_numbers_are_strings() -> None:
    _, data = dsctl_json("run", f"{ROBOT}/robot.golog", "--seed", "3", "--exact")
    probs = [b["probability"] for b in data["runs"][0]["steps"][2]["belief"]]
    assert all(isinstance(p, str) for p in probs)
    _, data = dsctl_json("run", f"{ROBOT}/robot.golog", "--enumerate", "--exact")
    assert data["expected_actions"] == "84551781961/4723367936"
    assert data["termination_probability"] == "1"


def test_enumerate_json_schema() -> None:
    code, data = dsctl_json("run", f"{ROBOT}/goto.golog", "--enumerate", "--top", "2")
    assert code == 0
    assert data["representation"] == "support"
    assert data["states"] == 193
    assert data["termination_probability"] == 1 and data["stuck_probability"] == 0
    assert abs(data["expected_actions"] - 18.9007401300613) < 1e-9
    assert abs(sum(data["length_distribution"].values()) - 1) < 1e-9
    assert len(data["traces"]) == 2 and data["traces"][0]["probability"] >= data["traces"][1]["probability"]
    (hl,) = data["hl_traces"]
    assert hl["trace"] == ["goto(near)", "goto(far)"] and hl["status"] == "terminated"
    assert hl["probability"] == pytest.approx(1, abs=1e-12)
    names = [h["hl_action"] for h in data["hl_actions"]]
    assert names == ["goto(near)", "goto(far)"]


def test_samples_summary() -> None:
    code, data = dsctl_json("run", f"{ROBOT}/goto.golog", "--samples", "300", "--seed", "1")
    s = data["summary"]
    assert code == 0 and s["runs"] == 300 and s["terminated"] == 300
    assert s["hl_traces"][0]["trace"] == ["goto(near)", "goto(far)"]
    assert 15 < s["mean_length"] < 23


def test_choice_strategies_change_the_run(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text("fluent F;\naction a;\naction b;\n[x] F <-> x = a | F;\ninitially ~F;\n")
    (tmp_path / "t.golog").write_text('theory "t.bat";\n(a() | b()); (a() | b())\n')
    _, first = dsctl_json("run", str(tmp_path / "t.golog"), "--choice", "first")
    _, last = dsctl_json("run", str(tmp_path / "t.golog"), "--choice", "last")
    assert first["runs"][0]["trace"] == ["a()", "a()"] and last["runs"][0]["trace"] == ["b()", "b()"]
    _, en = dsctl_json("run", str(tmp_path / "t.golog"), "--enumerate")
    assert en["termination_probability"] == {"min": 1.0, "max": 1.0}


def test_world_option() -> None:
    _, data = dsctl_json("run", f"{ROBOT}/robot.golog", "--seed", "1", "--world", "Loc(3)")
    assert data["runs"][0]["initial_world"] == ["Loc(3)"] and data["runs"][0]["status"] == "terminated"


def test_world_option_outside_the_belief_is_an_error_with_the_step() -> None:
    code, out = dsctl("run", f"{ROBOT}/robot.golog", "--seed", "1", "--world", "Loc(9)")
    assert code == 1 and "E720" in out and "step 0" in out


# ---------------------------------------------------------------- explain


def test_explain_verdicts_on_the_paper() -> None:
    _, ex = dsctl_json("explain", "trace", f"{ROBOT}/z_l-as-printed.trace", "--program", f"{ROBOT}/robot.golog")
    assert ex["status"] == "incomplete" and ex["next"] == ["move(1)"] and ex["failure"] is None
    assert len(ex["steps"]) == 17
    _, ex = dsctl_json(
        "explain", "trace", f"{ROBOT}/z_l.trace", "--program", f"{ROBOT}/robot.golog", "--map", f"{ROBOT}/goto.map"
    )
    assert ex["status"] == "complete"
    assert ex["hl_trace"] == ["goto(near)"] and ex["unexplained"]["index"] == 7
    assert ex["segments"] == [
        {
            "hl_action": "goto(near)",
            "start": 0,
            "end": 7,
            "complete": True,
            "belief": {"At(near)": 1.0, "At(far)": 0.0},
            "actual_agrees": True,
        }
    ]
    assert ex["misread"] == [] and ex["actual_world_known"] is True
    _, ex = dsctl_json("explain", "trace", f"{ROBOT}/z_l-refined.trace", "--program", f"{ROBOT}/goto.golog")
    assert ex["status"] == "complete" and ex["hl_trace"] == ["goto(near)", "goto(far)"]
    assert [(s["start"], s["end"]) for s in ex["segments"]] == [(0, 7), (7, 20)]
    assert ex["segmentations"] == 1 and ex["unexplained"] is None


@pytest.mark.parametrize(
    "trace,index,kind",
    [
        ("sonar(3), sonar(3)", 1, "program"),  # the program moves after the first reading
        ("sonar(3), move(-1,-1), sonar(0)", 2, "likelihood"),  # at 2 metres the sonar cannot read 0
        ("sonar(7)", 0, "belief"),  # the robot is sure it is at 3
    ],
)
def test_explain_impossible_for_each_reason(trace: str, index: int, kind: str) -> None:
    code, ex = dsctl_json("explain", "trace", trace, "--program", f"{ROBOT}/robot.golog")
    assert code == 1  # impossible: the answer is no
    assert ex["status"] == "impossible"
    assert (ex["failure"]["index"], ex["failure"]["kind"]) == (index, kind)
    assert len(ex["steps"]) == index


def test_explain_without_program_reads_any_refinement() -> None:
    _, ex = dsctl_json(
        "explain",
        "trace",
        "sonar(3), move(-1,-1), sonar(2), move(-1,-1), sonar(1), sonar(1)",
        "--map",
        f"{ROBOT}/goto.map",
    )
    # after goto(near), one more sonar(1) starts another goto: near again (it ends at once) or far
    assert ex["hl_trace"][0] == "goto(near)"
    assert ex["segmentations"] >= 2


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_runs_explain_as_complete_with_their_tags(seed: int) -> None:
    _, run = dsctl_json("run", f"{ROBOT}/goto.golog", "--seed", str(seed))
    r = run["runs"][0]
    trace = ", ".join(r["trace"])
    _, ex = dsctl_json("explain", "trace", trace, "--program", f"{ROBOT}/goto.golog")
    assert ex["status"] == "complete"
    tags = [s["hl_action"] for s in r["steps"]]
    seg_tags = [s["hl_action"] for s in ex["segments"] for _ in range(s["start"], s["end"])]
    assert seg_tags == tags
    assert ex["hl_trace"] == r["hl_trace"]


# ---------------------------------------------------------------- verify and export


def test_verify_json() -> None:
    code, v = dsctl_json("verify-mapping", f"{ROBOT}/goto.map")
    assert code == 0 and v["sound"] is True and v["complete"] is True and v["bounded"] is False
    assert v["pairs"] == 19 and v["violations"] == []
    code, v = dsctl_json("verify-mapping", f"{ROBOT}/goto-as-printed.map")
    assert code == 1 and v["sound"] is False and v["complete"] is False
    assert [x["kind"] for x in v["violations"]] == ["initial state"]
    assert v["errors"][0]["code"] == "E710"


@pytest.mark.parametrize("fmt,marker", [("prism", "dtmc"), ("drn", "@type: DTMC"), ("dot", "digraph")])
def test_export(fmt: str, marker: str, tmp_path: Path) -> None:
    code, out = dsctl("export", f"{ROBOT}/robot.golog", "--format", fmt)
    assert code == 0 and marker in out and "terminated" in out
    code, _ = dsctl("export", f"{ROBOT}/robot.golog", "--format", fmt, "-o", str(tmp_path / f"r.{fmt}"))
    assert code == 0 and (tmp_path / f"r.{fmt}").stat().st_size > 100


# ---------------------------------------------------------------- golden output


GOLDEN_CASES = {
    "samples": ["run", f"{ROBOT}/robot.golog", "--samples", "400", "--seed", "1", "--top", "2"],
    "explain-impossible": ["explain", "trace", "sonar(3), move(-1,-1), sonar(0)", "--program", f"{ROBOT}/goto.golog"],
    "enumerate-toggle": ["run", "domains/textbook/toggle.golog", "--enumerate", "--exact", "--top", "2"],
    "verify-broken-loop": ["verify-mapping", "domains/broken/robot-wait-without-sensing.map"],
}


@pytest.mark.parametrize("name", sorted(GOLDEN_CASES))
def test_golden(name: str) -> None:
    _, out = dsctl("--width", "100", *GOLDEN_CASES[name])
    out = "\n".join(line.rstrip() for line in out.splitlines()) + "\n"
    path = GOLDEN / f"{name}.txt"
    if os.environ.get("DSCTL_UPDATE_GOLDEN"):
        path.parent.mkdir(exist_ok=True)
        path.write_text(out, encoding="utf-8")
    assert path.is_file(), f"no golden output {path.name}: write it with DSCTL_UPDATE_GOLDEN=1 and read it"
    assert out == path.read_text(encoding="utf-8")
