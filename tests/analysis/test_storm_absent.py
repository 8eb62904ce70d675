"""--solver storm without stormpy (an optional GPL extra): a usage error that says how to get it."""

from __future__ import annotations

import sys

import pytest
from click.testing import CliRunner

from dsctl.cli import main
from tests.conftest import ROOT

ROBOT = ROOT / "domains" / "robot" / "robot.golog"


def test_solver_storm_without_stormpy(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "stormpy", None)  # import stormpy now raises ImportError
    r = CliRunner().invoke(main, ["run", str(ROBOT), "--enumerate", "--solver", "storm"])
    assert r.exit_code == 2
    assert "error[E015]: --solver storm needs Storm's Python bindings (stormpy)" in r.output
    assert "pip install 'dsctl[storm]'" in r.output
    assert "Traceback" not in r.output
