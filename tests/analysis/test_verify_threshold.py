"""verify-mapping with a belief threshold θ, the abstraction error, bounded best-first exploration, and
regression tests for the verdict defects (a)-(e) of DESIGN.md 1.4's implementation.

The gripper (domains/gripper/) is the running example: a grasp fails with .2 and the holding sensor is
right with .9, so the agent never knows whether it holds the object; `pick` is refined as
grasp(); sense(); while B(Holding) < 0.95 do grasp(); sense() done.
"""

from __future__ import annotations

import json
from fractions import Fraction as F
from pathlib import Path

import pytest

from tests.conftest import BROKEN, DOMAINS, ROBOT, dsctl, write

GRIPPER = DOMAINS / "gripper"


def verify_json(*args: str) -> tuple[int, dict]:
    code, out = dsctl("verify-mapping", "--json", *args)
    return code, json.loads(out)


def error_of(data: dict, action: str) -> dict:
    return next(a for a in data["actions"] if a["action"] == action)


# A low-level theory with an uncertain P (.7 / .3) that no action changes, and Q set by x() and y().
LOW = """
fluent P;
fluent Q;
action go();
action x();
action y();
action flip();
□[a] P ≡ P;
□[a] Q ≡ a = x() ∨ a = y() ∨ a = flip() ∧ ¬Q ∨ Q ∧ a ≠ flip();
□Poss(a) ≡ a = go() ∧ P ∨ a ≠ go();
□l(a, u) ≡ u = 1;
initially { .7: P ∧ ¬Q, .3: ¬P ∧ ¬Q };
"""
# A high-level theory where a() makes Q true.
HIGH = """
fluent Q;
action a();
□[b] Q ≡ b = a() ∨ Q;
□Poss(b) ≡ ⊤;
□l(b, u) ≡ u = 1;
initially ¬Q;
"""


def mapping(body: str, high: str = "hl.bat", low: str = "low.bat") -> str:
    return f'high "{high}";\nlow "{low}";\nfluent Q ↦ Q;\naction a ↦ {body}\n'


# ---------------------------------------------------------------- the gripper at θ = 0.95


def test_gripper_is_no_abstraction_under_know() -> None:
    """The sensor never lets the agent know it holds the object: under Know (θ = 1) pick is unsound."""
    code, d = verify_json(str(GRIPPER / "pick.map"))
    assert code == 1
    assert d["threshold"] == 1 and d["sound"] is False
    assert {"effect", "isomorphism"} <= {v["kind"] for v in d["violations"]}
    iso = next(v for v in d["violations"] if v["kind"] == "isomorphism")
    assert iso["atoms"][0]["atom"] == "Holding" and iso["atoms"][0]["high"] is True
    assert 0.95 < iso["atoms"][0]["belief"] < 1
    assert iso["atoms"][0]["against"] == [[]]  # the world where the gripper is empty


def test_gripper_verifies_bounded_at_095() -> None:
    """At θ = 0.95 no violation is found in the pairs explored; the beliefs never repeat (every pick ends
    in a new belief), so the answer is bounded, with exit status 3, and says how far it got."""
    code, d = verify_json(str(GRIPPER / "pick.map"), "--threshold", "0.95", "--max-pairs", "300")
    assert code == 3
    assert d["threshold"] == 0.95
    assert (d["sound"], d["complete"], d["bounded"]) == (None, None, True)
    assert d["bound"] == "--max-pairs 300" and d["pairs"] == 300
    assert d["violations"] == [] and d["errors"] == []
    assert d["depth"] >= 5 and d["pairs_not_explored"] > 0
    assert 0 < d["margin"] < 0.05  # every belief seen is above 0.95, some only just


def exact_pick_error() -> tuple[F, F]:
    """The abstraction error of a single pick from the initial state, derived with exact rationals and
    Bayes' rule by hand (not with dsctl): the probability that the loop ends believing Holding to at
    least 0.95 while the gripper is empty. Returns (the error of the runs that ended within 80 rounds,
    the probability of the runs still going)."""
    theta = F(95, 100)
    grasp_ok, right = F(4, 5), F(9, 10)

    def bayes(p: F, yes: bool) -> F:
        q = p + (1 - p) * grasp_ok  # B(Holding) after grasp: a slip keeps the gripper as it was
        like_h, like_e = (right, 1 - right) if yes else (1 - right, right)
        return q * like_h / (q * like_h + (1 - q) * like_e)

    going = {(False, F(0)): F(1)}  # (actually holding, B(Holding)) -> probability
    wrong = F(0)
    for _ in range(80):
        nxt: dict[tuple[bool, F], F] = {}
        for (held, p), mass in going.items():
            for held2, pg in ((True, grasp_ok), (False, 1 - grasp_ok)) if not held else ((True, F(1)),):
                for yes in (True, False):
                    pr = (right if yes else 1 - right) if held2 else (1 - right if yes else right)
                    b = bayes(p, yes)
                    m = mass * pg * pr
                    if b >= theta:  # the loop ends
                        assert held2 or yes  # (only a 'yes' ever ends it, below)
                        wrong += m if not held2 else 0
                    else:
                        nxt[(held2, b)] = nxt.get((held2, b), F(0)) + m
        going = nxt
    return wrong, sum(going.values(), F(0))


def test_gripper_pick_error_derived_independently() -> None:
    """The loop ends at the first 'yes' (after any 'no' B(Holding) < .5, after any 'yes' > .97). Empty
    at the first 'yes': every round the grasp slips (.2) and the sensor says 'no' (.9) until a round
    where it slips and says 'yes' (.1): sum over n of .18^n * .02 = .02 / .82 = 1/41."""
    wrong, rest = exact_pick_error()
    assert wrong <= F(1, 41) <= wrong + rest and rest < F(1, 10**50)
    # dsctl, floats: from the initial pair only (--max-depth 1)
    code, d = verify_json(str(GRIPPER / "pick.map"), "-t", "0.95", "--max-depth", "1")
    assert code == 3 and d["violations"] == []
    e = error_of(d, "pick()")
    assert e["error_at"] == [] and e["error"] == pytest.approx(1 / 41, rel=1e-9)
    assert error_of(d, "drop()")["error"] == 0
    # dsctl, exact: the chain of beliefs is infinite, so a bound cuts it; what it proves is an interval
    code, d = verify_json(
        str(GRIPPER / "pick.map"), "-t", "19/20", "--max-depth", "1", "--exact", "--max-states", "300"
    )
    e = error_of(d, "pick()")
    lo, gap = F(e["error"]), F(e["error_unexplored"])
    assert lo <= F(1, 41) <= lo + gap and gap < F(1, 10**6)


def test_gripper_smallest_margin_derived_by_hand() -> None:
    """The smallest margin comes from a second pick: after grasp(ok), sense(yes) the agent believes
    Holding to 36/37; grasping again gives 184/185, and a 'no' then leaves 184/193 ≥ 0.95, which ends
    the loop just above the threshold: 184/193 - 19/20 = 13/3860. (That a smaller one never turns up
    in the pairs explored is what dsctl reports, not derived here.)"""

    def bayes(p: F, yes: bool) -> F:
        q = p + (1 - p) * F(4, 5)
        h, e = (F(9, 10), F(1, 10)) if yes else (F(1, 10), F(9, 10))
        return q * h / (q * h + (1 - q) * e)

    first = bayes(F(0), True)
    second = bayes(first, False)
    assert (first, second) == (F(36, 37), F(184, 193)) and second >= F(19, 20)
    assert second - F(19, 20) == F(13, 3860)
    code, d = verify_json(str(GRIPPER / "pick.map"), "-t", "0.95", "--max-pairs", "50")
    assert d["margin"] == pytest.approx(float(F(13, 3860)), rel=1e-9)


def test_gripper_error_over_all_pairs_is_at_least_the_first_picks_and_within_what_theta_implies() -> None:
    """Where every end belief passes θ, the agent's belief is the posterior of the true world, so the
    chance that the one atom Holding is wrong at the end is at most 1 - θ (DESIGN.md 1.4)."""
    code, d = verify_json(str(GRIPPER / "pick.map"), "-t", "0.95", "--max-pairs", "100")
    assert d["violations"] == []
    assert 1 / 41 - 1e-12 <= error_of(d, "pick()")["error"] <= 1 - 0.95


def test_lower_threshold_is_weaker_with_the_margin_shifted_by_the_difference() -> None:
    """θ-isomorphism is monotone in θ: the pairs explored are the same (their order does not depend on
    θ), so the smallest margin above θ grows by exactly what θ is lowered; above the smallest belief
    seen (0.95 + margin) the mapping fails."""
    args = (str(GRIPPER / "pick.map"), "--max-pairs", "150")
    _, at95 = verify_json(*args, "-t", "0.95")
    _, at90 = verify_json(*args, "-t", "0.9")
    assert at95["violations"] == at90["violations"] == [] and at95["pairs"] == at90["pairs"]
    assert at90["margin"] == pytest.approx(at95["margin"] + 0.05, abs=1e-12)
    code, above = verify_json(*args, "-t", str(0.95 + at95["margin"] + 1e-6))
    assert code == 1 and {v["kind"] for v in above["violations"]} >= {"effect", "isomorphism"}


def test_error_is_zero_by_construction_under_know() -> None:
    code, d = verify_json(str(ROBOT / "goto.map"))
    assert code == 0
    assert sorted(a["action"] for a in d["actions"]) == ["goto(far)", "goto(near)"]
    assert all(a["error"] == 0 and a["error_by_construction"] for a in d["actions"])


@pytest.mark.parametrize("theta", ["0.5", "0", "1.01", "x", "1/0", "inf", "nan", "1e-999999999", "9" * 100])
def test_threshold_outside_half_to_one_is_a_usage_error(theta: str) -> None:
    code, out = dsctl("verify-mapping", str(GRIPPER / "pick.map"), "--threshold", theta)
    assert code == 2 and "threshold" in out.lower()


def test_threshold_shown_in_the_output() -> None:
    code, out = dsctl("--width", "200", "verify-mapping", str(GRIPPER / "pick.map"), "-t", "0.95", "--max-pairs", "20")
    assert code == 3
    assert "θ = 0.95" in out and "bounded (--max-pairs 20, --epsilon 1e-10)" in out and "abstraction error" in out


# ---------------------------------------------------------------- grouped violations


def test_violations_grouped_by_kind_and_action_with_the_shortest_witness() -> None:
    code, d = verify_json(str(GRIPPER / "pick.map"))
    keys = [(v["kind"], v["hl_action"]) for v in d["violations"]]
    assert len(keys) == len(set(keys))
    iso = next(v for v in d["violations"] if v["kind"] == "isomorphism")
    assert iso["occurrences"] > 10
    assert iso["ll_trace"] == ["grasp(ok)", "sense(yes)"]  # the shortest
    assert "all_violations" not in d


def test_all_lists_every_violation() -> None:
    code, grouped = verify_json(str(GRIPPER / "pick.map"))
    code2, d = verify_json(str(GRIPPER / "pick.map"), "--all")
    assert code == code2 == 1
    assert len(d["all_violations"]) == sum(v["occurrences"] for v in grouped["violations"]) == d["violations_found"]
    code, out = dsctl("verify-mapping", str(GRIPPER / "pick.map"))
    assert out.count("\n[") == len(grouped["violations"]) and "--all lists every one" in out
    code, out = dsctl("verify-mapping", str(GRIPPER / "pick.map"), "--all")
    assert out.count("\n[") == len(d["all_violations"])


# ---------------------------------------------------------------- the defects (a)-(e)


def test_stuck_checked_from_every_possible_world_not_only_the_likeliest(tmp_path: Path) -> None:
    """(a) m(a) = go(); (x() | y()) does not choose at its first step, and go() is impossible in the less
    likely world ¬P (.3): from there it gets stuck, so the mapping is not complete."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": mapping("go(); (x() | y())")})
    code, d = verify_json(str(tmp_path / "m.map"))
    assert code == 1
    assert (d["sound"], d["complete"]) == (True, False)
    stuck = next(v for v in d["violations"] if v["kind"] == "stuck")
    assert "go() is not possible" in stuck["message"]


def test_weights_kept_after_a_refinements_last_choice(tmp_path: Path) -> None:
    """(b) m(a) = (x() | y()) chooses; after it the belief must keep its weights, since the next m(a)
    chooses again by them (it used to fail with E743 and a hint to an option verify-mapping lacks)."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": mapping("(x() | y())")})
    code, d = verify_json(str(tmp_path / "m.map"))
    assert d["errors"] == []
    assert code == 0 and (d["sound"], d["complete"], d["bounded"]) == (True, True, False)


def test_nondeterministic_high_level_theory_is_rejected(tmp_path: Path) -> None:
    """(c) a high-level likelihood of .5 is noise: rejected (exit 2), as check rejects it, not verified."""
    write(
        tmp_path,
        {"low.bat": LOW, "hl.bat": HIGH.replace("u = 1;", "u = .5;"), "m.map": mapping("x()")},
    )
    assert dsctl("check", str(tmp_path / "m.map"))[0] == 1
    code, d = verify_json(str(tmp_path / "m.map"))
    assert code == 2
    assert d["sound"] is None and d["complete"] is None
    assert d["errors"] and d["errors"][0]["code"] == "E744"
    assert "must be deterministic" in d["errors"][0]["message"] and "1/2, not 1" in d["errors"][0]["message"]


def test_initial_pair_not_counted_again_when_it_recurs(tmp_path: Path) -> None:
    """(d) a() toggles Q: the pairs are (¬Q, b0) and (Q, b1); after a() a() the initial pair recurs and
    must be recognised (it used to be counted as a third pair)."""
    low1 = LOW.replace("initially { .7: P ∧ ¬Q, .3: ¬P ∧ ¬Q };", "initially ¬P ∧ ¬Q;")
    toggle = HIGH.replace("□[b] Q ≡ b = a() ∨ Q;", "□[b] Q ≡ b = a() ∧ ¬Q ∨ Q ∧ b ≠ a();")
    for body in ("flip()", "(flip() | flip(); flip(); flip())"):
        write(tmp_path, {"low.bat": low1, "hl.bat": toggle, "m.map": mapping(body)})
        code, d = verify_json(str(tmp_path / "m.map"))
        assert code == 0 and d["pairs"] == 2, body


def test_input_error_json_on_stdout_and_exit_2(tmp_path: Path) -> None:
    """(e) with --json an input error is still a JSON object on stdout, and input errors have their own
    exit status (2), apart from 'not an abstraction' (1)."""
    (tmp_path / "m.map").write_text('high "nowhere.bat"\n', encoding="utf-8")
    code, d = verify_json(str(tmp_path / "m.map"))
    assert code == 2 and d["sound"] is None and d["errors"]
    code, d = verify_json(str(tmp_path / "missing.map"))
    assert code == 2 and d["errors"][0]["code"] == "E002"
    code, out = dsctl("verify-mapping", str(tmp_path / "m.map"))
    assert code == 2 and "error" in out
    assert verify_json(str(BROKEN / "robot-sonar-only.map"))[0] == 1


def test_progress_is_reported_while_exploring() -> None:
    """Exploration reports where it is (a terminal shows it): at once, then at most every 0.2 s."""
    from dsctl.analysis.verify import Progress, verify_mapping
    from dsctl.lang.loader import Loader

    seen: list[Progress] = []
    v = verify_mapping(Loader().mapping(GRIPPER / "pick.map"), threshold=F(95, 100), max_pairs=50, progress=seen.append)
    assert seen and seen[0].pairs >= 1
    assert all(p.margin is None or 0 <= p.margin for p in seen)
    assert [p.explored for p in seen] == sorted(p.explored for p in seen) and seen[-1].explored <= v.expanded
