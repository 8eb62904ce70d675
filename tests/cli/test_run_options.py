"""``dsctl run``'s option exclusions: every row of the table, run as the command line it describes."""

from __future__ import annotations

import dataclasses

import click
import pytest

from dsctl.cli import run as run_module
from dsctl.cli.run import EXCLUSIONS, RunOptions, check_options
from dsctl.diagnostics import InputError

from ..conftest import ROBOT, dsctl, usage_error


def _options(*args: str) -> RunOptions:
    """The options click builds from ``dsctl run robot.golog ARGS``."""
    cmd = run_module.run
    with click.Context(cmd) as ctx:
        params = cmd.make_context("run", [f"{ROBOT}/robot.golog", *args], parent=ctx).params
    return RunOptions(**params)


@pytest.mark.parametrize("rule", EXCLUSIONS, ids=[" ".join(r.example) for r in EXCLUSIONS])
def test_each_exclusion_is_refused_with_its_code_and_message(rule: run_module.Exclusion) -> None:
    # the row's own combination, and no row before it, holds
    opts = _options(*rule.example)
    assert rule.when(opts)
    assert [r for r in EXCLUSIONS[: EXCLUSIONS.index(rule)] if r.when(opts)] == []
    out = usage_error(rule.code, "run", f"{ROBOT}/robot.golog", *rule.example)
    assert rule.message in " ".join(out.split()), out


def test_the_examples_are_distinct_rules() -> None:
    assert len({r.message for r in EXCLUSIONS}) == len(EXCLUSIONS)
    assert all(r.code in ("E010", "E012") for r in EXCLUSIONS)


def test_the_options_have_every_parameter_of_run() -> None:
    names = {p.name for p in run_module.run.params}
    assert names == {f.name for f in dataclasses.fields(RunOptions)}


def test_allowed_combinations_pass_the_table() -> None:
    for args in [(), ("--enumerate", "--query", "Holding"), ("--samples", "3", "--jobs", "2"), ("--precision", "0.1"),
                 ("--online", "--executor", "true", "--seed", "1"), ("--csv", "b.csv"), ("--enumerate", "--solver", "storm")]:  # fmt: skip
        check_options(_options(*args))
    with pytest.raises(InputError):
        check_options(_options("--enumerate", "--world", "Loc(4)"))


def test_a_refused_combination_reads_no_file() -> None:
    # the table is checked before the program is loaded: a missing program still gives the option error
    code, out = dsctl("run", "no/such/program.golog", *EXCLUSIONS[0].example)
    assert code == 2 and "error[E010]" in out and "E002" not in out
