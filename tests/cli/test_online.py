"""Online runs: the program against an executor speaking JSON lines; the shipped simulator end to
end; and every way an executor can fail, each naming the step, with the trace so far kept."""

from __future__ import annotations

import json
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from dsctl import api
from dsctl.cli import main
from dsctl.online import Executor, run_online, value_from_json
from dsctl.semantics.engine import Engine

ROOT = Path(__file__).resolve().parents[2]
SIM = f"{sys.executable} -m dsctl.sim domains/robot/robot.bat"


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)


def online(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, ["--no-color", "run", *args], catch_exceptions=False)
    return res.exit_code, res.output


def script(tmp_path: Path, body: str) -> str:
    p = tmp_path / "executor.py"
    p.write_text("import json, sys\n" + body)
    return f"{sys.executable} {p}"


@pytest.mark.parametrize("seed", [1, 3])
def test_the_paper_program_against_the_simulator_explains_as_complete(tmp_path: Path, seed: int) -> None:
    out = tmp_path / "run.trace"
    code, text = online("domains/robot/goto.golog", "--online", "--executor", f"{SIM} --seed {seed}",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 0, text
    assert "terminated after" in text and "z_h = ⟨goto(near), goto(far)⟩" in text
    prog = api.load_program("domains/robot/goto.golog")
    ex = api.explain(str(out), prog)
    assert ex.status == "complete"
    assert [a.pretty() for a in ex.hl_trace] == ["goto(near)", "goto(far)"]


def test_the_belief_is_progressed_exactly_by_the_answers(tmp_path: Path) -> None:
    # an executor that answers a fixed script: the paper's trace (1), finished
    answers = [3, 0, 3, -1, 2, -1, 1, 1, 1, 3, 1, 2, 1, 4, 0, 4, 1, 6, 2, 7]
    exe = script(tmp_path, f"ans = {answers}\nfor line in sys.stdin:\n    m = json.loads(line)\n"
                 "    if 'end' in m: break\n    print(json.dumps({'nature': [ans.pop(0)]}), flush=True)\n")  # fmt: skip
    prog = api.load_program("domains/robot/goto.golog")
    engine = Engine(prog, exact=True, representation="beliefs")
    ex = Executor(exe, 10)
    try:
        r = run_online(engine, ex)
    finally:
        ex.close({"end": "done"})
    assert r.status == "terminated" and len(r.steps) == 20
    # the same trace explained offline gives the same beliefs, exactly
    expl = api.explain(", ".join(str(a) for a in r.trace), prog, exact=True)
    assert expl.status == "complete"

    def rows(steps: list[Any]) -> list[dict[str, object]]:
        return [{str(w): p for w, p in s.belief.rows()} for s in steps]

    assert rows(expl.steps) == rows(r.steps)
    assert rows(r.steps)[1] == {"{Loc(2)}": Fraction(3, 5), "{Loc(1)}": Fraction(1, 5), "{Loc(3)}": Fraction(1, 5)}


@pytest.mark.parametrize(
    "body, message",
    [
        ("for line in sys.stdin:\n    print('this is not json', flush=True)\n", "is not JSON"),
        ("import time\nfor line in sys.stdin:\n    time.sleep(30)\n", "no answer within 0.5 s"),
        ("sys.stdin.readline()\nsys.exit(3)\n", "exited with status 3"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [50]}), flush=True)\n", "not a value of Step"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [2]}), flush=True)\n", "the theory makes impossible"),
        ("for line in sys.stdin:\n    print(json.dumps({'error': 'motor off'}), flush=True)\n", "motor off"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [1, 2]}), flush=True)\n", "the answer gives 2"),
    ],
)
def test_executor_failures_name_the_step_and_keep_the_trace(tmp_path: Path, body: str, message: str) -> None:
    # the first answer is right (sonar reads 3 at Loc(3)), then the executor misbehaves
    exe = script(tmp_path, "line = sys.stdin.readline()\nprint(json.dumps({'nature': [3]}), flush=True)\n" + body)
    out = tmp_path / "so-far.trace"
    code, text = online("domains/robot/robot.golog", "--online", "--executor", exe, "--timeout", "0.5",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 1, text
    assert "failed after 1 action" in text
    assert "step 1 (move(-1))" in text and message in text
    assert "⟨sonar(3)⟩" in out.read_text()
    ex = api.explain(str(out), api.load_program("domains/robot/robot.golog"))
    assert ex.status == "incomplete"


def test_json_lines(tmp_path: Path) -> None:
    code, text = online("domains/robot/robot.golog", "--online", "--executor", f"{SIM} --seed 2", "--json")
    assert code == 0
    lines = [json.loads(x) for x in text.splitlines()]
    assert lines[-1]["status"] == "terminated" and lines[-1]["steps"] == len(lines) - 1
    assert lines[0]["step"] == 0 and lines[0]["action"].startswith("sonar(")
    assert abs(sum(float(b["probability"]) for b in lines[0]["belief"]) - 1) < 1e-9


def test_usage_errors() -> None:
    assert online("domains/robot/robot.golog", "--online")[0] == 2
    assert online("domains/robot/robot.golog", "--executor", "x")[0] == 2
    assert online("domains/robot/robot.golog", "--trace-out", "x.trace")[0] == 2
    code, text = online("domains/robot/robot.golog", "--online", "--executor", "/no/such/executor")
    assert code == 2 and "cannot start the executor" in text


def test_values_from_json() -> None:
    srt = api.load_theory("domains/robot/robot.bat").sorts["Reading"]
    assert value_from_json(3, srt) == 3 and value_from_json("3", srt) == 3
    for bad in (True, 99, "1" * 5000, [1], None, "x"):
        with pytest.raises(ValueError):
            value_from_json(bad, srt)
