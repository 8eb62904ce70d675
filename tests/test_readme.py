"""The README stays true: its set-up commands match CI, and every command it shows prints what it says."""

from __future__ import annotations

import re
import subprocess
import sys

from tests.conftest import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")


def setup_commands() -> list[str]:
    """The indented command lines of the 'Set up' section."""
    section = README.split("## Set up", 1)[1].split("\n## ", 1)[0]
    return [line.strip() for line in section.splitlines() if line.startswith("    ") and line.strip()]


def test_readme_has_exactly_two_setup_commands() -> None:
    cmds = setup_commands()
    assert len(cmds) == 2, cmds
    run, test = cmds
    assert "pip install ." in run and "dsctl " in run and "domains/robot/" in run
    assert "pytest" in test


def test_ci_runs_the_readme_test_command() -> None:
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    test = setup_commands()[1]
    assert test in [line.strip() for line in ci.splitlines()], "the README's test command must be .ci/run's"


def test_readme_command_outputs_are_current() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "readme.py"), "--check"], capture_output=True, text=True, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-4000:]


def test_readme_shows_every_command() -> None:
    shown = set(re.findall(r"^\$ dsctl ([a-z-]+)", README, re.M))
    assert {"check", "show", "run", "explain", "verify-mapping", "export"} <= shown
