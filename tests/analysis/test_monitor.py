"""The monitor judges a run step by step as explain judges it whole: the same verdict, the same
first impossible step and reason, the same beliefs; and it reads its input as it arrives."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from dsctl import api
from dsctl.analysis.explain import any_refinement
from dsctl.analysis.monitor import Monitor
from dsctl.output import explain_text
from dsctl.semantics.engine import Engine
from dsctl.semantics.world import World
from tests.conftest import DELIVERY, DOMAINS, ROBOT, ROOT, dsctl

GRIPPER = DOMAINS / "gripper"


def plain(x: object) -> object:
    """A result with its worlds as their atoms (worlds of two models are different objects)."""
    if isinstance(x, World):
        return tuple(x.atom_list())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: plain(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    return x


CASES = [
    (ROBOT / "goto.golog", str(ROBOT / "z_l.trace")),
    (ROBOT / "goto.golog", str(ROBOT / "z_l-refined.trace")),
    (ROBOT / "robot.golog", str(ROBOT / "z_l.trace")),
    (ROBOT / "robot.golog", str(ROBOT / "z_l-as-printed.trace")),
    (ROBOT / "robot.golog", "sonar(3), sonar(3)"),
    (ROBOT / "robot.golog", "sonar(3), move(-1,-1), sonar(0)"),
    (ROBOT / "robot.golog", "sonar(7)"),
    (DELIVERY / "deliver.golog", str(DELIVERY / "z_deliver.trace")),
    (DELIVERY / "deliver.golog", str(DELIVERY / "z_slip.trace")),
    (DELIVERY / "delivery.golog", str(DELIVERY / "z_lost.trace")),
    (GRIPPER / "pick.golog", str(GRIPPER / "z_false_positive.trace")),
    (GRIPPER / "pick.golog", str(GRIPPER / "z_retry.trace")),
    (GRIPPER / "pick.golog", str(GRIPPER / "z_held.trace")),
]


@pytest.mark.parametrize("program, trace", CASES, ids=lambda x: Path(str(x)).name[:30])
def test_monitor_agrees_with_explain(program: Path, trace: str) -> None:
    prog = api.load_program(program, loader=api.Loader())
    ex = api.explain(trace, prog, exact=True)
    low = prog.mapping.low if prog.mapping is not None else prog.theory
    model = api.Model(low)
    mon = Monitor(Engine(prog, exact=True, representation="beliefs", model=model), model)
    steps = []
    for act, args in api.load_trace(trace, low):
        st = mon.step(model.ground(act, args))
        steps.append(st)
        if st.failure is not None:
            break
    end = mon.end()
    assert end.status == ex.status
    if ex.failure is not None:
        assert end.failure is not None
        assert (end.failure.index, end.failure.kind) == (ex.failure.index, ex.failure.kind)
        # the same reason, part for part: the action, what the program would do instead, the conditions
        # and worlds
        assert plain(end.failure) == plain(ex.failure)
    else:
        assert end.next_steps == ex.next_steps
    ok = [s for s in steps if s.failure is None]
    assert len(ok) == len(ex.steps)
    for s, e in zip(ok, ex.steps):
        assert {str(w): p for w, p in s.belief.rows()} == {str(w): p for w, p in e.belief.rows()}  # type: ignore[union-attr]
    # the high-level action of every step, as the segmentation of a refined program has it
    if ex.segments:
        assert [s.hl_action for s in ok] == [e.tag.pretty() if e.tag else None for e in ex.steps]
    # the same misreadings: at the end of the same high-level steps, on the same atoms (issue 17, item 7)
    got = [(m.hl_action, m.after, m.atom, m.z_h) for s in steps for m in s.misreads]
    got += [(m.hl_action, m.after, m.atom, m.z_h) for m in end.misreads]
    assert got == [(m.hl_action, m.step + 1, m.atom, m.z_h) for m in ex.misread]


def test_monitor_with_a_mapping_reads_a_low_level_program_as_high_level_actions() -> None:
    loader = api.Loader()
    m = loader.mapping(ROBOT / "goto.map")
    prog = loader.program(ROBOT / "robot.golog")
    model = api.Model(m.low)
    mon = Monitor(
        Engine(prog, representation="beliefs", model=model),
        model,
        Engine(any_refinement(m), representation="beliefs", model=model),
    )
    steps = [mon.step(model.ground(act, args)) for act, args in api.load_trace(str(ROBOT / "z_l.trace"), m.low)]
    assert steps[0].hl_events == ["begin goto(near)"] and steps[6].hl_action == "goto(near)"
    # as explain says: no refinement explains move(1, 1) at step 7 (goto(far) begins with sonar())
    assert [s.index for s in steps if s.unexplained] == [7]
    u = steps[7].unexplained
    assert u is not None and str(u.action) == "move(1,1)"
    assert "no refinement explains move(1, 1) here" in explain_text.unexplained(u)
    assert mon.end().status == "complete"


def test_monitor_cli_exit_codes_and_json(tmp_path: Path) -> None:
    lines = tmp_path / "z.lines"
    lines.write_text("sonar(3)\n// a comment\n\nmove(-1, 0)\nsonar(3)\n", encoding="utf-8")
    code, out = dsctl("monitor", ROBOT / "goto.golog", lines)
    assert code == 0 and "z_h: begin goto(near)" in out and "incomplete after 3 actions" in out
    code, out = dsctl("monitor", ROBOT / "goto.golog", lines, "--json")
    objs = [json.loads(x) for x in out.splitlines()]
    assert [o.get("step") for o in objs] == [0, 1, 2, None] and objs[-1]["status"] == "incomplete"
    assert objs[1]["action"] == "move(-1,0)" and objs[1]["next"] == ["sonar()"]
    lines.write_text("sonar(3)\nsonar(3)\nsonar(3)\n", encoding="utf-8")
    code, out = dsctl("monitor", ROBOT / "robot.golog", lines)
    assert code == 1 and "impossible: the program does not allow sonar(3) here: it would do move(-1)" in out
    lines.write_text("sonar(3)\nmove(1)\n", encoding="utf-8")
    code, out = dsctl("monitor", ROBOT / "robot.golog", lines)
    assert code == 1 and "E601" in out


def test_monitor_answers_each_line_as_it_arrives() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "dsctl", "monitor", str(ROBOT / "robot.golog"), "--json"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert proc.stdin is not None and proc.stdout is not None
    try:
        for i, act in enumerate(["sonar(3)", "move(-1, -1)", "sonar(2)"]):
            proc.stdin.write(act + "\n")
            proc.stdin.flush()
            got = json.loads(proc.stdout.readline())  # answered before the next line is written
            assert got["step"] == i
        proc.stdin.close()
        assert json.loads(proc.stdout.readline())["status"] == "incomplete"
    finally:
        proc.stdin.close()
        assert proc.wait(timeout=30) == 0
