"""Exact exploration at its edges: refinements and loops that run for ever, cut-off values with what
they may still become, recursion depth, tiny exact masses, and the order of the most likely traces."""

from __future__ import annotations

from fractions import Fraction as F
from pathlib import Path

from tests.conftest import BROKEN, ROBOT, TEXTBOOK, dsctl_json, write

TOGGLE = TEXTBOOK / "toggle.bat"


def test_a_refinement_that_runs_for_ever_is_analysed(tmp_path: Path) -> None:
    (tmp_path / "loop.golog").write_text(f'mapping "{BROKEN / "robot-sonar-only.map"}";\ngoto(far)\n')
    code, an = dsctl_json("run", str(tmp_path / "loop.golog"), "--enumerate")
    assert code == 0 and an["termination_probability"] == 0 and an["expected_actions"] is None
    assert an["hl_traces"] == [{"trace": [], "probability": 1.0, "status": "diverged"}]
    assert an["diverged_probability"] == 1.0


def test_cut_off_values_come_with_what_they_may_still_become(tmp_path: Path) -> None:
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


def test_most_likely_traces_come_in_order_with_choices(tmp_path: Path) -> None:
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


def test_a_silent_loop_runs_for_ever(tmp_path: Path) -> None:
    (tmp_path / "s.golog").write_text(f'theory "{TOGGLE}";\nwhile ¬Know(On) do nil done\n')
    _, an = dsctl_json("run", str(tmp_path / "s.golog"), "--enumerate")
    assert an["termination_probability"] == 0 and an["stuck_probability"] == 0 and an["expected_actions"] is None
    assert an["diverged_probability"] == 1 and [t["status"] for t in an["traces"]] == ["diverged"]
    _, r = dsctl_json("run", str(tmp_path / "s.golog"), "--seed", "1")
    assert r["runs"][0]["status"] == "diverged"


def test_tail_recursion_is_not_a_depth(tmp_path: Path) -> None:
    (tmp_path / "r.golog").write_text(
        f'theory "{TOGGLE}";\nproc go() look(); if ¬Know(On) then flip(); go() fi end\ngo()\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "r.golog"), "--enumerate", "--exact")
    assert code == 0 and an["expected_actions"] == str(F(29, 9)) and not an["bounded"]


def test_deep_recursion_is_a_bound(tmp_path: Path) -> None:
    (tmp_path / "r.golog").write_text(
        f'theory "{TOGGLE}";\nproc go() look(); if ¬Know(On) then flip(); go(); look() fi end\ngo()\n'
    )
    code, an = dsctl_json("run", str(tmp_path / "r.golog"), "--enumerate")
    assert code == 0 and an["bounded"] and an["termination_probability"] > 0.99


def test_tiny_exact_masses_are_not_zero() -> None:
    from dsctl.numbers import short

    assert short(F(1, 10**400)) == "≈1e-400"
    assert short(1 - F(1, 10**400)) == "1 - ≈1e-400"


def test_a_finished_exploration_with_weights_is_not_bounded(tmp_path: Path) -> None:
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


def test_diverged_is_an_interval_where_exploration_stopped() -> None:
    """A cut chain's unexplored runs may diverge too: the diverged probability is the interval
    [explored, explored + unexplored] in the text and the JSON, never a bare 0 beside an unexplored 1."""
    import json

    from tests.conftest import DOMAINS, dsctl

    GRIPPER = DOMAINS / "gripper"

    code, out = dsctl("run", GRIPPER / "retry.golog", "--enumerate", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["bounded"] and d["diverged_probability"] == 0
    assert d["diverged_probability_at_most"] == d["unexplored_probability"] > 0
    code, text = dsctl("run", GRIPPER / "retry.golog", "--enumerate")
    row = next(line for line in text.splitlines() if line.startswith("diverged probability"))
    assert "at most" in row
