"""Choices and conditions decided by the agent's belief as DESIGN.md defines it: by belief, not the
true world; thresholds alike in floats and rationals; belief one from the support; values in their sorts."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.cli import main
from tests.conftest import ROBOT, TEXTBOOK, dsctl_json, write

TOGGLE = TEXTBOOK / "toggle.bat"

OMNI = """fluent P;
fluent Done;
action a1;
action a2;
[a] P <-> P;
[a] Done <-> a = a1 | a = a2 | Done;
Poss(a) <-> a = a1 & P & ~Done | a = a2 & ~P & ~Done;
initially uniform { P, ~P & ~Done };
"""
FLIP = """sort Outcome = {yes, no};
fluent On;
action flip(nature ok: Outcome);
action a1;
action a2;
[a] On <-> a = flip(yes) & ~On | ~(a = flip(yes)) & On;
Poss(a) <-> exists o (a = flip(o)) | a = a1 & On | a = a2 & ~On;
l(a, u) <-> a = flip(yes) & u = .9 | a = flip(no) & u = .1 | a = a1 & u = 1 | a = a2 & u = 1;
oi(a, a') <-> exists x, y (a = flip(x) & a' = flip(y)) | a = a';
initially ~On;
"""
TIE = """sort D = 1..2;
sort R = 1..2;
fluent Dist(D);
action sense(nature r: R);
action stop;
[a] Dist(x) <-> Dist(x);
l(a, u) <-> exists d, r (a = sense(r) & Dist(d) & (d = r & u = .7 | d != r & u = .3)) | a = stop & u = 1;
initially uniform { Dist(d) for d in 1..2 };
"""


def test_choices_are_made_by_the_belief_not_the_true_world(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "omni.bat": OMNI,
            "omni.golog": 'theory "omni.bat";\n(a1 | a2)\n',
            "flip.bat": FLIP,
            "flip.golog": 'theory "flip.bat";\nflip(); (a1() | a2())\n',
            "hl.bat": "fluent D;\naction A;\n[a] D <-> a = A | D;\nPoss(a) <-> a = A & ~D;\ninitially ~D;\n",
            "omni.map": 'high "hl.bat";\nlow "omni.bat";\nfluent D |-> Done;\naction A |-> (a1 | a2)\n',
        },
    )
    # the agent does not know P: whatever it picks, it terminates with 1/2
    _, an = dsctl_json("run", str(tmp_path / "omni.golog"), "--enumerate", "--exact")
    assert an["termination_probability"] == {"min": "1/2", "max": "1/2"}
    _, an = dsctl_json("run", str(tmp_path / "flip.golog"), "--enumerate", "--exact")
    assert an["termination_probability"] == {"min": "1/10", "max": "9/10"}
    code, v = dsctl_json("verify-mapping", str(tmp_path / "omni.map"))
    assert code == 1 and v["complete"] is False and "stuck" in {x["kind"] for x in v["violations"]}


def test_degrees_of_belief_at_a_threshold_agree_in_floats_and_rationals(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "tie.bat": TIE,
            "tie.golog": 'theory "tie.bat";\nsense();\nif B(Dist(1)) >= 0.7 then stop() fi\n',
            "tie2.golog": 'theory "tie.bat";\nsense();\nif B(Dist(1) : 0.7) then stop() fi\n',
        },
    )
    for prog in ("tie.golog", "tie2.golog"):
        _, flt = dsctl_json("run", str(tmp_path / prog), "--enumerate")
        _, ex = dsctl_json("run", str(tmp_path / prog), "--enumerate", "--exact")
        assert ex["expected_actions"] == "3/2"
        assert flt["expected_actions"] == pytest.approx(1.5)
    _, e = dsctl_json("explain", "trace", "sense(1), stop()", "--program", str(tmp_path / "tie.golog"))
    assert e["status"] == "complete"


def test_belief_one_is_decided_from_the_support(tmp_path: Path) -> None:
    (tmp_path / "b.golog").write_text(
        f'theory "{ROBOT / "robot.bat"}";\nmove(-1); sonar();\n'
        "if B(∃x (Loc(x) ∧ x ≤ 20)) ≥ 1 then move(1) else move(-1) fi\n"
    )
    _, e = dsctl_json("explain", "trace", "move(-1,-1), sonar(2), move(1,1)", "--program", str(tmp_path / "b.golog"))
    assert e["status"] == "complete"


def test_degrees_of_belief_in_arguments_need_the_weights(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(TIE)
    (tmp_path / "p.golog").write_text(
        'theory "t.bat";\nproc p(n) if n > 0.6 then stop() fi end\nsense(); p(B(Dist(1)))\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "p.golog"), "--enumerate", "--exact")
    assert code == 0 and an["representation"] == "beliefs" and an["expected_actions"] == "3/2"


def test_values_leaving_their_sort_are_errors(tmp_path: Path) -> None:
    (tmp_path / "o.golog").write_text(f'theory "{ROBOT / "robot.bat"}";\nproc p(n: Step) move(n + 3) end\np(0)\n')
    res = CliRunner().invoke(main, ["--no-color", "run", str(tmp_path / "o.golog"), "--seed", "1"])
    assert res.exit_code == 1 and "E734" in res.output and "is 3, which is not in Step" in res.output
    res = CliRunner().invoke(main, ["--no-color", "run", str(ROBOT / "robot.golog"), "--world", "Loc(30)"])
    assert res.exit_code == 1 and "E742" in res.output


def test_results_are_the_same_in_every_process() -> None:
    env = dict(os.environ, PYTHONHASHSEED="random")
    outs = set()
    for _ in range(3):
        proc = subprocess.run(
            [sys.executable, "-m", "dsctl", "run", str(ROBOT / "robot.golog"), "--seed", "7", "--json"],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        outs.add(proc.stdout)
    assert len(outs) == 1
