"""monitor's JSON lines and text are built in output/ from the monitor's steps alone: the command only
passes them on (through emit), so the stage gives, without the command line, what the command prints."""

from __future__ import annotations

import io
from pathlib import Path

from dsctl import api
from dsctl.analysis.monitor import Monitor, MonitorEnd, MonitorStep
from dsctl.output import jsonout
from dsctl.output.jsonout.monitor import monitor_end_json, monitor_step_json
from dsctl.output.render.console import make_console
from dsctl.output.render.monitor import monitor_end, monitor_step
from dsctl.semantics.engine import Engine
from tests.conftest import ROBOT, dsctl

TRACE = "sonar(3)\nmove(-1,-1)\nsonar(0)\n"  # the third action is impossible


def _followed() -> tuple[list[MonitorStep], MonitorEnd]:
    prog = api.load_program(ROBOT / "robot.golog", loader=api.Loader())
    model = api.Model(prog.theory)
    mon = Monitor(Engine(prog, representation="beliefs", model=model), model)
    steps = []
    for act, args in api.load_trace(TRACE.replace("\n", ", ").rstrip(", "), prog.theory):
        steps.append(mon.step(model.ground(act, args)))
        if steps[-1].failure is not None:
            break
    return steps, mon.end()


def test_json_lines_as_the_command_prints_them(tmp_path: Path) -> None:
    (tmp_path / "z.lines").write_text(TRACE, encoding="utf-8")
    steps, end = _followed()
    want = [jsonout.line(monitor_step_json(st, False)) for st in steps] + [jsonout.line(monitor_end_json(end))]
    code, out = dsctl("monitor", ROBOT / "robot.golog", tmp_path / "z.lines", "--json")
    assert code == 1 and out.splitlines() == want
    assert "failure" in want[2] and '"status":"impossible"' in want[-1]


def test_text_as_the_command_prints_it(tmp_path: Path) -> None:
    (tmp_path / "z.lines").write_text(TRACE, encoding="utf-8")
    steps, end = _followed()
    buf = io.StringIO()
    console = make_console(False, 100)
    console.file = buf
    for st in steps:
        monitor_step(console, st)
    monitor_end(console, end)
    code, out = dsctl("--width", "100", "monitor", ROBOT / "robot.golog", tmp_path / "z.lines")
    assert code == 1 and out == buf.getvalue()
    assert "impossible" in out and "impossible after 2 actions" in out
