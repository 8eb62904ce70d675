"""export --format drn --stream: the same states and transitions as the export of the explored chain
(labels aside), in order, with labels for the true atoms and the program's conditions."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.analysis.chain import explore
from dsctl.cli import main
from dsctl.lang.loader import load_program
from dsctl.output.export import to_drn
from dsctl.output.export.explicit import with_final_worlds
from dsctl.output.stream import atom_label, closed_conditions, stream_drn
from dsctl.semantics.engine import Engine
from tests.conftest import ROOT

PROGRAMS = [
    ROOT / "domains" / "robot" / "robot.golog",
    ROOT / "domains" / "robot" / "goto.golog",
    ROOT / "domains" / "textbook" / "toggle.golog",
    ROOT / "domains" / "delivery" / "delivery.golog",
]


def engine_of(path: Path, exact: bool = False) -> Engine:
    prog, _ = load_program(path, None)
    return Engine(prog, exact=exact)


def model_lines(drn: str) -> list[str]:
    """The model without comments and with state lines cut to their number."""
    body = drn.split("@model\n", 1)[1]
    return [re.sub(r"^(state \d+ \[0\]).*", r"\1", line) for line in body.splitlines()]


def streamed(engine: Engine, **kw: object) -> str:
    buf = io.StringIO()
    stream_drn(engine, buf, **kw)  # type: ignore[arg-type]
    return buf.getvalue()


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
def test_stream_writes_the_explored_chain(path: Path, exact: bool) -> None:
    text = streamed(engine_of(path, exact))
    assert model_lines(text) == model_lines(to_drn(explore(engine_of(path, exact))))
    n = int(text.split("@nr_states\n", 1)[1].split("\n", 1)[0])
    assert len(re.findall(r"^state \d+ ", text, re.M)) == n


@pytest.mark.parametrize("kw", [{"max_states": 40}, {"max_actions": 4}, {"max_states": 40, "max_actions": 3}])
def test_stream_with_bounds(kw: dict) -> None:
    path = PROGRAMS[0]
    text = streamed(engine_of(path), **kw)
    chain = explore(engine_of(path), **kw)
    assert chain.frontier
    assert model_lines(text) == model_lines(to_drn(chain))
    unexplored = {int(m) for m in re.findall(r"^state (\d+) \[0\].*\bunexplored\b", text, re.M)}
    assert unexplored == set(chain.frontier)


def test_stream_labels() -> None:
    """Every program state carries the atoms of its true world; cond1/cond2 mark the states whose
    belief satisfies the robot's two loop conditions."""
    path = PROGRAMS[0]
    text = streamed(engine_of(path))
    chain, ends = with_final_worlds(explore(engine_of(path)))  # numbered as the stream numbers them
    labels = {int(m[0]): m[1].split() for m in re.findall(r"^state (\d+) \[0\] ?(.*)$", text, re.M)}
    for s in range(3, len(chain.states)):
        st = chain.states[s]
        if s in ends:  # a terminated state of a final world: its atoms too
            assert labels[s] == ["terminated"] + [atom_label(a) for a in ends[s].atom_list()]
            continue
        assert st is not None
        atoms = [atom_label(a) for a in st[1].atom_list()]
        assert [lab for lab in labels[s] if lab.startswith("Loc_")] == atoms
    conds = closed_conditions(engine_of(path))
    assert [c[0] for c in conds] == ["cond1", "cond2"]
    assert "¬Know(∃x (Loc(x) ∧ x ≤ 2))" in text  # the header says which condition is which
    assert "cond2" in labels[3] and any("cond1" not in labels[s] for s in range(3, len(chain.states)))


def test_atom_labels() -> None:
    assert atom_label("Loc(3)") == "Loc_3"
    assert atom_label("Loc(-1)") == "Loc_m1"
    assert atom_label("At(r1,k)") == "At_r1_k"
    assert atom_label("Holding") == "Holding"
    assert atom_label('Name("a b")') is None


def test_stream_cli(tmp_path: Path) -> None:
    out = tmp_path / "robot.drn"
    r = CliRunner().invoke(main, ["export", str(PROGRAMS[0]), "--format", "drn", "--stream", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert "wrote" in r.output and "176 states" in r.output
    # 179 states and a terminated state for each of the 4 final worlds
    assert out.read_text(encoding="utf-8").count("\nstate ") == 183
    assert list(tmp_path.iterdir()) == [out]  # the temporary file is gone
    r = CliRunner().invoke(main, ["export", str(PROGRAMS[0]), "--format", "prism", "--stream"])
    assert r.exit_code == 2


def test_stream_refuses_choices(tmp_path: Path) -> None:
    f = tmp_path / "c.golog"
    f.write_text(f'theory "{ROOT / "domains" / "robot" / "robot.bat"}";\nmove(1) | move(-1)\n', encoding="utf-8")
    r = CliRunner().invoke(main, ["export", str(f), "--format", "drn", "--stream"])
    assert r.exit_code == 2 and "E016" in r.output and "without --stream" in r.output
