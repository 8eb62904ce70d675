"""What got in a new user's way: colour and NO_COLOR, checking traces, one exit code per class of
outcome, JSON errors, the wrong kind of file, piped output."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.cli import main
from dsctl.output.render.console import make_console
from tests.conftest import usage_error

ROOT = Path(__file__).resolve().parents[2]
ROBOT = "domains/robot"


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)


def dsctl(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, list(args), catch_exceptions=False)
    return res.exit_code, res.output


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_no_color_is_honoured_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sys, "stdout", _Terminal())
    monkeypatch.delenv("NO_COLOR", raising=False)
    monkeypatch.setenv("TERM", "xterm-256color")
    assert make_console(None, None).color_system is not None
    monkeypatch.setenv("NO_COLOR", "1")
    assert make_console(None, None).color_system is None
    assert make_console(True, None).color_system is not None  # --color wins over the environment
    monkeypatch.setenv("NO_COLOR", "")  # empty means unset
    assert make_console(None, None).color_system is not None


def test_check_checks_a_trace_against_the_theory_it_is_given_with(tmp_path: Path) -> None:
    bad = tmp_path / "bad.trace"
    bad.write_text("⟨sonar(3), move(1)⟩\n", encoding="utf-8")
    code, out = dsctl("check", f"{ROBOT}/robot.golog", str(bad))
    assert code == 1 and "E601" in out and "move takes 2 argument(s), got 1" in out
    code, out = dsctl("check", f"{ROBOT}/goto.map", str(bad))  # the mapping's low-level theory
    assert code == 1 and "E601" in out
    code, out = dsctl("check", str(bad))
    assert code == 0 and "only its syntax was checked (no theory was given)" in out
    code, out = dsctl("check", f"{ROBOT}/robot.golog", f"{ROBOT}/z_l.trace")
    # (the one warning is the theory's, W713: enough moves leave Dist)
    assert code == 0 and out.rstrip().endswith("3 files checked, 0 errors, 1 warning") and "W713" in out


def test_one_exit_code_per_class(tmp_path: Path) -> None:
    assert dsctl("check", f"{ROBOT}/robot.golog")[0] == 0
    assert dsctl("explain", "trace", f"{ROBOT}/z_l-refined.trace", "--program", f"{ROBOT}/goto.golog")[0] == 0
    # the answer is no, or the input is wrong: 1
    assert dsctl("explain", "trace", f"{ROBOT}/z_l.trace", "--program", f"{ROBOT}/goto.golog")[0] == 1
    assert dsctl("explain", "trace", "sonar(3), move(1)", "--program", f"{ROBOT}/robot.golog")[0] == 1
    assert dsctl("explain", "trace", "sonar(3), mvoe(1, 1)", "--program", f"{ROBOT}/robot.golog")[0] == 1
    assert dsctl("verify-mapping", f"{ROBOT}/goto-as-printed.map")[0] == 1
    # usage: 2
    assert dsctl("run", f"{ROBOT}/robot.golog", "--no-such-option")[0] == 2
    assert dsctl("run", "no/such/file.golog")[0] == 2
    usage_error("E011", "explain", "trace", "sonar(3)")


def test_internal_errors_exit_70(monkeypatch: pytest.MonkeyPatch) -> None:
    import dsctl.analysis.explain as explain

    def broken(*a: object, **k: object) -> None:
        raise ZeroDivisionError("boom")

    monkeypatch.setattr(explain, "explain_trace", broken)
    code, out = dsctl("explain", "trace", "sonar(3)", "--program", f"{ROBOT}/robot.golog")
    assert code == 70 and "internal error: ZeroDivisionError: boom" in out and "Traceback" not in out
    code, out = dsctl("explain", "trace", "sonar(3)", "--program", f"{ROBOT}/robot.golog", "--json")
    assert code == 70 and json.loads(out)["error"]["kind"] == "internal"


@pytest.mark.parametrize(
    "args, code, kind",
    [
        (["run", "no/such/file.golog"], 2, "usage"),
        (["run", f"{ROBOT}/robot.golog", "--bogus"], 2, "usage"),
        (["run", f"{ROBOT}/robot.bat"], 2, "usage"),
        (["explain", "trace", "sonar(3), move(1)", "--program", f"{ROBOT}/robot.golog"], 1, "input"),
        (["run", f"{ROBOT}/robot-as-printed.golog", "--seed", "1"], 1, "input"),
    ],
)
def test_with_json_every_error_is_a_json_object_on_stdout(args: list[str], code: int, kind: str) -> None:
    res = CliRunner().invoke(main, [*args, "--json"])  # result.stdout holds standard output alone
    assert res.exit_code == code
    obj = json.loads(res.stdout)
    assert obj["error"]["kind"] == kind and obj["error"]["exit_code"] == code and obj["error"]["message"]


def test_json_usage_errors_through_the_installed_entry_point() -> None:
    # the dsctl command enters through dsctl.start (Ctrl-C guard), not click's standalone mode
    res = subprocess.run(
        [sys.executable, "-m", "dsctl", "run", f"{ROBOT}/robot.golog", "--bogus", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 2
    obj = json.loads(res.stdout)
    assert obj["error"]["kind"] == "usage" and "--bogus" in obj["error"]["message"]


def test_run_on_a_theory_says_to_run_a_program() -> None:
    code, out = dsctl("run", f"{ROBOT}/robot.bat")
    assert code == 2
    assert "robot.bat is a theory, not a program: run a program that names it" in out
    assert "dsctl run domains/robot/robot.golog" in out
    code, out = dsctl("run", f"{ROBOT}/goto.map")
    assert code == 2 and "is a mapping" in out and "--map" in out


def test_piped_output_has_no_trailing_spaces_and_no_hard_wrap() -> None:
    env = dict(os.environ, COLUMNS="", NO_COLOR="1")
    env.pop("COLUMNS")
    cmd = [sys.executable, "-m", "dsctl", "explain", "trace", f"{ROBOT}/z_l-as-printed.trace", "--program",
           f"{ROBOT}/robot.golog"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT).stdout
    lines = out.splitlines()
    assert lines and all(line == line.rstrip() for line in lines)
    # the reason is one line, longer than 100 columns, not cut in two
    because = [line for line in lines if line.startswith("  because ")]
    assert because and len(because[0]) > 100 and because[0].endswith("(.181)")


def test_decisions_print_the_degree_of_belief_they_compare() -> None:
    code, out = dsctl(
        "--no-color", "explain", "trace", "grasp(ok), sense(no)", "--program", "domains/gripper/retry.golog"
    )
    # after a grasp and a negative reading: B(Holding) = .8·.1 / (.8·.1 + .2·.9) = 4/13
    assert code == 0 and "because B(Holding) < 0.95 is true: B(Holding) = 0.3077" in out
    code, out = dsctl("--no-color", "explain", "trace", "grasp(ok), sense(no)", "--program", "domains/gripper/retry.golog",
                      "--exact")  # fmt: skip
    assert "B(Holding) = 4/13" in out


def test_shell_completion_works_as_documented() -> None:
    doc = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "_DSCTL_COMPLETE=bash_source dsctl" in doc
    exe = Path(sys.executable).parent / "dsctl"  # the installed command, whose name the variable is made of
    if not exe.exists():
        pytest.skip(f"dsctl is not installed as a command next to {sys.executable}")
    env = dict(os.environ, _DSCTL_COMPLETE="bash_source")
    script = subprocess.run([exe], env=env, capture_output=True, text=True).stdout
    assert "_dsctl_completion" in script
    env = dict(os.environ, _DSCTL_COMPLETE="bash_complete", COMP_WORDS="dsctl mon", COMP_CWORD="1")
    out = subprocess.run([exe], env=env, capture_output=True, text=True).stdout
    assert "monitor" in out


def test_a_reader_that_goes_away_is_not_an_error_of_dsctls() -> None:
    # dsctl ... | head: the pipe closes early; dsctl stops quietly with SIGPIPE's status, no traceback
    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "dsctl",
            "explain",
            "trace",
            f"{ROBOT}/z_l-refined.trace",
            "--program",
            f"{ROBOT}/goto.golog",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert p.stdout is not None and p.stderr is not None
    p.stdout.read(5)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) in (0, 1, 141), err  # 0/1: everything fitted in the pipe before it closed
    assert "Traceback" not in err and "internal error" not in err
