"""The Python API: every function that runs a program takes what api.load_program returns (or an
engine), says so when given something else, has a docstring; summaries print compactly."""

from __future__ import annotations

import inspect

import pytest

from dsctl import api
from tests.conftest import ROBOT


@pytest.fixture(scope="module")
def prog() -> api.ProgramDef:
    return api.load_program(ROBOT / "robot.golog")


def test_functions_take_a_program(prog: api.ProgramDef) -> None:
    assert api.run(prog, seed=1).status == "terminated"
    assert api.sample_run(prog).status == "terminated"
    assert api.sample_many(prog, 20, seed=1).runs == 20
    chain = api.explore(prog)
    by_program = api.analyse(prog).expected_actions
    assert by_program == api.analyse(chain).expected_actions == api.analyse(api.Engine(prog)).expected_actions
    assert round(by_program, 4) == 17.9007  # type: ignore[arg-type]
    assert api.explain("sonar(3)", prog).status == "incomplete"
    exact = api.engine(prog, exact=True)
    assert api.sample_many(exact, 5, seed=2).runs == 5


@pytest.mark.parametrize("fn", [api.run, api.sample_run, api.explore, api.analyse, api.engine])
def test_a_wrong_argument_says_what_was_expected(fn: object) -> None:
    with pytest.raises(TypeError, match="api.load_program"):
        fn("domains/robot/robot.golog")  # type: ignore[operator]


def test_every_public_function_has_a_docstring() -> None:
    for name in api.__all__:
        obj = getattr(api, name)
        if inspect.isfunction(obj):
            assert obj.__doc__ and len(obj.__doc__) > 20, name


def test_a_sample_summary_prints_compactly(prog: api.ProgramDef) -> None:
    s = api.sample_many(prog, 2000, seed=1)
    text = repr(s)
    assert len(text) < 400 and "2000 runs" in text and "terminated 2000" in text
    assert len(repr(api.run(prog, seed=1))) < 300
