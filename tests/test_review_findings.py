"""Regression tests for the findings of a semantic review against DESIGN.md (each named after it)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from fractions import Fraction as F
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.cli import main

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "domains" / "robot"
TOGGLE = ROOT / "domains" / "textbook" / "toggle.bat"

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
HL = "fluent Q;\naction A;\naction Bb;\n[a] Q <-> Q;\ninitially Q;\n"
LL = "fluent P;\naction a;\n[a] P <-> P;\ninitially P;\n"


def write(folder: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")


def dsctl_json(*args: str) -> tuple[int, dict]:  # type: ignore[type-arg]
    res = CliRunner().invoke(main, ["--no-color", *args, "--json"], catch_exceptions=False)
    return res.exit_code, json.loads(res.output)


def test_1_choices_are_made_by_the_belief_not_the_true_world(tmp_path: Path) -> None:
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


def test_2_degrees_of_belief_at_a_threshold_agree_in_floats_and_rationals(tmp_path: Path) -> None:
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


def test_3_results_are_the_same_in_every_process() -> None:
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


def test_3_belief_one_is_decided_from_the_support(tmp_path: Path) -> None:
    (tmp_path / "b.golog").write_text(
        f'theory "{ROBOT / "robot.bat"}";\nmove(-1); sonar();\n'
        "if B(∃x (Loc(x) ∧ x ≤ 20)) ≥ 1 then move(1) else move(-1) fi\n"
    )
    _, e = dsctl_json("explain", "trace", "move(-1,-1), sonar(2), move(1,1)", "--program", str(tmp_path / "b.golog"))
    assert e["status"] == "complete"


def test_4_a_refinement_that_runs_for_ever_is_analysed(tmp_path: Path) -> None:
    (tmp_path / "loop.golog").write_text(
        f'mapping "{ROOT / "domains" / "broken" / "robot-sonar-only.map"}";\ngoto(far)\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "loop.golog"), "--enumerate")
    assert code == 0 and an["termination_probability"] == 0 and an["expected_actions"] is None
    assert an["hl_traces"] == [{"trace": [], "probability": 1.0, "status": "never ends"}]


def test_5_degrees_of_belief_in_arguments_need_the_weights(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(TIE)
    (tmp_path / "p.golog").write_text(
        'theory "t.bat";\nproc p(n) if n > 0.6 then stop() fi end\nsense(); p(B(Dist(1)))\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "p.golog"), "--enumerate", "--exact")
    assert code == 0 and an["representation"] == "beliefs" and an["expected_actions"] == "3/2"


def test_6_cut_off_values_come_with_what_they_may_still_become(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "c.bat": "sort N = 0..10;\nfluent C(N);\naction inc;\n"
            "[a] C(x) <-> a = inc & exists y (C(y) & x = y + 1) | a != inc & C(x);\n"
            "Poss(a) <-> a = inc & ~C(10);\ninitially C(0);\n",
            "star.golog": 'theory "c.bat";\ninc()*\n',
        },
    )
    _, an = dsctl_json("run", str(tmp_path / "star.golog"), "--enumerate", "--exact", "--max-actions", "3")
    assert an["bounded"] and an["stuck_probability_at_most"] == "1"
    _, an = dsctl_json("run", str(ROBOT / "robot.golog"), "--enumerate", "--max-states", "50")
    assert an["bounded"] and an["termination_probability_at_most"] == 1.0


def test_7_8_the_reading_of_a_complete_trace_is_complete(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "hl.bat": HL,
            "ll.bat": LL,
            "amb.map": 'high "hl.bat";\nlow "ll.bat";\nfluent Q |-> P;\naction A |-> a(); a()\naction Bb |-> a()\n',
            "nil.map": 'high "hl.bat";\nlow "ll.bat";\nfluent Q |-> P;\naction A |-> a()\naction Bb |-> nil\n',
            "nil.golog": 'mapping "nil.map";\nA(); Bb()\n',
        },
    )
    _, e = dsctl_json("explain", "trace", "a()", "--map", str(tmp_path / "amb.map"))
    assert e["status"] == "complete" and e["hl_trace"] == ["Bb()"]
    _, e = dsctl_json("explain", "trace", "a()", "--program", str(tmp_path / "nil.golog"))
    assert e["hl_trace"] == ["A()", "Bb()"]
    assert e["segments"][-1] == {"hl_action": "Bb()", "start": 1, "end": 1, "complete": True}


def test_9_most_likely_traces_come_in_order_with_choices(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "acts.bat": "fluent P;\naction a; action c; action d; action e; action f;\n[a] P <-> P;\ninitially P;\n",
            "p.golog": 'theory "acts.bat";\n(c(); ((a(); ?(true)) | (a(); ?(true); ?(true)) | a() | '
            "(a(); ?(true); ?(true); ?(true)))) | (d(); (e() | f()))\n",
        },
    )
    _, an = dsctl_json("run", str(tmp_path / "p.golog"), "--enumerate", "--exact", "--top", "3")
    assert [(t["trace"], t["probability"]) for t in an["traces"]] == [
        (["c()", "a()"], "1/2"),
        (["d()", "e()"], "1/4"),
        (["d()", "f()"], "1/4"),
    ]


def test_10_a_silent_loop_runs_for_ever(tmp_path: Path) -> None:
    (tmp_path / "s.golog").write_text(f'theory "{TOGGLE}";\nwhile ¬Know(On) do nil done\n')
    _, an = dsctl_json("run", str(tmp_path / "s.golog"), "--enumerate")
    assert an["termination_probability"] == 0 and an["stuck_probability"] == 0 and an["expected_actions"] is None
    _, r = dsctl_json("run", str(tmp_path / "s.golog"), "--seed", "1")
    assert r["runs"][0]["status"] == "diverged"


def test_11_tail_recursion_is_not_a_depth(tmp_path: Path) -> None:
    (tmp_path / "r.golog").write_text(
        f'theory "{TOGGLE}";\nproc go() look(); if ¬Know(On) then flip(); go() fi end\ngo()\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "r.golog"), "--enumerate", "--exact")
    assert code == 0 and an["expected_actions"] == str(F(29, 9)) and not an["bounded"]


def test_11_deep_recursion_is_a_bound(tmp_path: Path) -> None:
    (tmp_path / "r.golog").write_text(
        f'theory "{TOGGLE}";\nproc go() look(); if ¬Know(On) then flip(); go(); look() fi end\ngo()\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "r.golog"), "--enumerate")
    assert code == 0 and an["bounded"] and an["termination_probability"] > 0.99


def test_12_values_leaving_their_sort_are_errors(tmp_path: Path) -> None:
    (tmp_path / "o.golog").write_text(f'theory "{ROBOT / "robot.bat"}";\nproc p(n: Step) move(n + 3) end\np(0)\n')
    res = CliRunner().invoke(main, ["--no-color", "run", str(tmp_path / "o.golog"), "--seed", "1"])
    assert res.exit_code == 1 and "E734" in res.output and "is 3, which is not in Step" in res.output
    res = CliRunner().invoke(main, ["--no-color", "run", str(ROBOT / "robot.golog"), "--world", "Loc(30)"])
    assert res.exit_code == 1 and "E742" in res.output


def test_13_tiny_exact_masses_are_not_zero() -> None:
    from dsctl.numbers import short

    assert short(F(1, 10**400)) == "≈1e-400"
    assert short(1 - F(1, 10**400)) == "1 - ≈1e-400"


def test_14_a_finished_exploration_with_weights_is_not_bounded(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "hl.bat": "fluent L;\naction on;\n[a] L <-> a = on | L;\ninitially ~L;\n",
            "m.map": f'high "hl.bat";\nlow "{TOGGLE}";\nfluent L |-> On;\n'
            "action on |-> look(); while B(On) < 0.95 do flip(); look() done\n",
        },
    )
    code, v = dsctl_json("verify-mapping", str(tmp_path / "m.map"))
    assert code == 0 and v["sound"] is True and v["complete"] is True and not v["bounded"]


def test_15_an_explanation_says_when_the_next_action_is_impossible(tmp_path: Path) -> None:
    (tmp_path / "i.golog").write_text(f'theory "{ROBOT / "robot.bat"}";\nmove(2); sonar()\n')
    _, e = dsctl_json("explain", "trace", "", "--program", str(tmp_path / "i.golog"))
    assert e["status"] == "incomplete" and any("stuck" in n for n in e["notes"])
