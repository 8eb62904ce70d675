"""The belief column names worlds by the atoms in which they differ; the atoms true in all of them
are said to be certain, never left out so that a certain atom reads as false or uncertain."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from dsctl import api
from dsctl.cli import main
from dsctl.output.render.worlds import belief_inline, certain_atoms, world_labels

ROOT = Path(__file__).resolve().parents[2]
DELIVERY = ROOT / "domains/delivery"


def test_atoms_true_in_every_world_are_said_to_be_certain() -> None:
    prog = api.load_program(DELIVERY / "delivery.golog")
    r = api.run(prog, seed=1)
    after_feel = r.steps[4].belief  # feel(letter, held): the letter is held for sure, the place is not
    assert r.steps[4].action.pretty() == "feel(letter, held)"
    assert len(after_feel.worlds()) > 1
    assert all(("Holding", ("letter",)) in w.atoms for w in after_feel.worlds())
    labels = world_labels(after_feel.worlds())
    assert not any("Holding" in label for label in labels.values())  # named by where they differ
    assert "Holding(letter)" in certain_atoms(after_feel.worlds())
    text = belief_inline(after_feel, 4)
    assert text.startswith("Pos(0) .89  Pos(1) .11") and "certain: Holding(letter), ObjIn(parcel,hall)" in text
    robot = api.run(api.load_program(ROOT / "domains/robot/robot.golog"), seed=1)
    one = robot.steps[0].belief  # after sonar(3): one world, named by all its atoms
    assert len(one.worlds()) == 1 and belief_inline(one) == "Loc(3) 1"
    assert belief_inline(robot.steps[1].belief) == "Loc(2) .60  Loc(1) .20  Loc(3) .20"  # nothing in common


def test_the_belief_column_says_what_is_certain() -> None:
    res = CliRunner().invoke(main, ["--width", "250", "run", str(DELIVERY / "delivery.golog"), "--seed", "1"])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert "Pos(0) .50  Pos(1) .50  certain: ObjIn(letter,mailroom), ObjIn(parcel,hall)" in lines[1]
    row = next(line for line in lines if "feel(letter, held)" in line)
    assert row.rstrip().endswith("Pos(0) .89  Pos(1) .11  certain: Holding(letter), ObjIn(parcel,hall)")
    res = CliRunner().invoke(
        main,
        ["--width", "250", "explain", "trace", str(DELIVERY / "z_deliver.trace"),
         "--program", str(DELIVERY / "delivery.golog")],
    )  # fmt: skip
    row = next(line for line in res.output.splitlines() if "feel(letter, held)" in line)
    assert "Pos(1) .89  Pos(0) .11  certain: Holding(letter), ObjIn(parcel,hall)" in row
