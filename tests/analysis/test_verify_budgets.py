"""verify-mapping's budgets and scheduling (issue 17, item 5): each refinement with weights is explored
most probable state first up to --epsilon, as run --enumerate is; the checks are spread so that every
ground high-level action is checked from a pair where Poss holds before any is checked again; and the
abstraction error is split into the part a refinement introduces and the part it inherits.

domains/gripper/hold.map is the small two-action θ-mapping: drop is possible at the high level only
after pick, and pick's loop never settles (every negative reading gives a new belief).
"""

from __future__ import annotations

import json
from fractions import Fraction as F
from pathlib import Path

import pytest

from dsctl import api
from dsctl.analysis.verify import error as E
from dsctl.analysis.verify.pairs import Verifier, verify_mapping
from tests.conftest import DOMAINS, dsctl, write

GRIPPER = DOMAINS / "gripper"
HOLD = GRIPPER / "hold.map"


def error_of(v, name: str):
    return next(e for e in v.action_errors if e.action.name == name)


# ---------------------------------------------------------------- every action gets its error


@pytest.mark.parametrize("exact", [False, True], ids=["floats", "exact"])
def test_every_action_of_the_two_action_mapping_gets_its_error_with_default_budgets(exact: bool) -> None:
    """With the default budgets both pick() and drop() get a number; drop's comes from a pair after a
    pick (its precondition holds nowhere before). The work is counted, not timed: the whole exploration
    stays far inside the default --max-total-states (50,000) and --max-pairs (2,000)."""
    v = verify_mapping(api.load_mapping(HOLD), threshold=F(9, 10), exact=exact)
    pick, drop = error_of(v, "pick"), error_of(v, "drop")
    assert pick.error is not None and drop.error is not None
    assert pick.hl_trace == [] and [a.name for a in drop.hl_trace] == ["pick"]
    assert v.ll_states < 5_000 and v.pairs < 200
    # pick's loop is cut at --epsilon: its error is a lower bound, within the unexplored probability
    assert pick.bounded and pick.unexplored is not None and 0 < pick.unexplored < 1e-10
    assert F(pick.error) <= F(1, 41) <= F(pick.error) + F(pick.unexplored) + F(1, 10**12) * (not exact)
    # drop() is one deterministic action: nothing is cut, and it empties the gripper whatever was true
    assert not drop.bounded and drop.error == 0 and drop.unexplored is None
    # ε cut the refinements: not a proof
    assert v.bounded and (v.sound, v.complete) == (None, None) and "--epsilon 1e-10" in v.bounds


@pytest.mark.parametrize("exact", [False, True], ids=["floats", "exact"])
def test_gripper_threshold_085_checks_drop_with_the_default_budgets(exact: bool) -> None:
    """The finding: `verify-mapping pick.map --threshold 0.85 --exact` spent the whole budget in the first
    pick (explored breadth-first), and drop() was left with one state and 'error 0 (+ ≤ 1 unexplored)'."""
    v = verify_mapping(api.load_mapping(GRIPPER / "pick.map"), threshold=F(85, 100), exact=exact)
    drop = error_of(v, "drop")
    assert drop.error == 0 and drop.unexplored is None and not drop.bounded
    assert error_of(v, "pick").error is not None
    assert v.expanded > 100  # the budget reaches many pairs, not one


def test_a_refinement_that_never_settles_leaves_a_share_for_the_other_actions() -> None:
    """Without --epsilon (explored breadth-first to a bound) pick's loop from the initial pair would take
    every state of --max-total-states; the first check of each action where Poss holds has its share,
    so drop() is still checked, from a pair after a pick, with the states left."""
    v = Verifier(api.load_mapping(HOLD), threshold=F(9, 10), exact=True, max_total_states=3_000, epsilon=None)
    r = v.run()
    drop = error_of(r, "drop")
    assert drop.error == 0 and [a.name for a in drop.hl_trace] == ["pick"]
    assert "--max-total-states 3000" in r.bounds and r.ll_states <= 3_000 + 10


def test_first_checks_where_poss_holds_come_before_any_second_check(monkeypatch) -> None:
    """The order of the checks: pick() from the initial pair (where Poss holds), then drop() from the
    most likely pair after a pick (its first where Poss holds), before drop() from the initial pair
    (where Poss is false: only soundness is checked) and before pick() from any other pair."""
    order: list[tuple[str, int]] = []
    v = Verifier(api.load_mapping(HOLD), threshold=F(9, 10), max_pairs=30)
    step = v.refinements.step

    def counted(pair, g, *args, **kwargs):
        order.append((g.name, len(pair.hl_trace)))
        return step(pair, g, *args, **kwargs)

    monkeypatch.setattr(v.refinements, "step", counted)
    v.run()
    assert order[:3] == [("pick", 0), ("drop", 1), ("drop", 0)]
    assert len(order) > 20


# ---------------------------------------------------------------- introduced and inherited, by hand

# P is uncertain (.9 true); act() keeps P with .95 and toggles it with .05, and the agent cannot tell
# which; set() makes P true. At the high level a() leaves P as it is and fix() makes it true.
LOW = """
sort R = {keep, toggle};
fluent P;
action act(nature r: R);
action set();
□[a] P ≡ a = set() ∨ a = act(keep) ∧ P ∨ a = act(toggle) ∧ ¬P;
□Poss(a) ≡ ⊤;
□l(a, u) ≡ a = act(keep) ∧ u = .95 ∨ a = act(toggle) ∧ u = .05 ∨ a = set() ∧ u = 1;
□oi(a, a') ≡ ∃r, q (a = act(r) ∧ a' = act(q)) ∨ a = a';
initially { .9: P, .1: ¬P };
"""
HIGH = """
fluent P;
action a();
action fix();
□[b] P ≡ b = fix() ∨ P;
□Poss(b) ≡ ⊤;
□l(b, u) ≡ u = 1;
initially P;
"""
MAP = 'high "hl.bat";\nlow "low.bat";\nfluent P ↦ P;\naction a ↦ act()\naction fix ↦ set()\n'


def test_introduced_and_inherited_derived_by_hand(tmp_path: Path) -> None:
    """From the initial pair (s_h |= P, b = .9 P / .1 ¬P), a() = act():
      - the true world has P (.9) and act toggles it (.05): the run ends wrong, the start agreed with
        s_h: introduced = .9 · .05 = 9/200;
      - the true world has ¬P (.1), already against s_h, and act keeps it (.95): inherited
        = .1 · .95 = 19/200 (with .05 act toggles it back: that run ends right and counts in neither);
      - the error is their sum, 28/200 = 7/50, the probability that the run ends with ¬P.
    fix() = set() makes P true from either world: the inherited disagreement is corrected, all 0.
    B(P) after a() is .9 · .95 + .1 · .05 = .86 ≥ .8, so the pair after is θ-isomorphic."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": MAP})
    intro, inh = F(9, 10) * F(5, 100), F(1, 10) * F(95, 100)
    assert (intro, inh, intro + inh) == (F(9, 200), F(19, 200), F(7, 50))
    code, out = dsctl("verify-mapping", "--json", tmp_path / "m.map", "-t", "0.8", "--exact", "--max-depth", "1")
    d = json.loads(out)
    assert code == 3 and d["violations"] == [] and d["bounds"] == ["--max-depth 1"]
    a = next(x for x in d["actions"] if x["action"] == "a()")
    assert (a["error"], a["error_introduced"], a["error_inherited"]) == ("7/50", "9/200", "19/200")
    assert a["error_bounded"] is False and a["error_unexplored"] is None and a["error_at"] == []
    fix = next(x for x in d["actions"] if x["action"] == "fix()")
    assert (fix["error"], fix["error_introduced"], fix["error_inherited"]) == ("0", "0", "0")
    # floats: the same numbers, and the parts add up to the total
    code, out = dsctl("verify-mapping", "--json", tmp_path / "m.map", "-t", "0.8", "--max-depth", "1")
    a = next(x for x in json.loads(out)["actions"] if x["action"] == "a()")
    assert a["error"] == a["error_introduced"] + a["error_inherited"]
    assert a["error_introduced"] == pytest.approx(0.045, abs=1e-15)
    assert a["error_inherited"] == pytest.approx(0.095, abs=1e-15)


def test_parts_add_up_to_the_error_at_every_pair() -> None:
    """PairError.total is introduced + inherited, exactly, in rationals and floats."""
    for x, y in ((F(1, 3), F(1, 7)), (0.1, 0.2)):
        e = E.PairError(x, y, None)
        assert e.total == x + y and not e.bounded
    assert E.PairError(F(0), F(0), F(1, 10**9)).bounded


def test_a_cut_refinement_is_not_zero_by_construction() -> None:
    """Under Know the error is 0 by construction for the runs followed; where --max-states cut a
    refinement the runs not followed are not known, so the 0 is only a lower bound, and not a proof."""
    code, out = dsctl("verify-mapping", "--json", DOMAINS / "robot" / "goto.map", "--max-states", "30")
    d = json.loads(out)
    assert code == 3 and d["representation"] == "support" and d["epsilon"] is None
    assert d["bounds"] == ["--max-states 30"]
    assert all(a["error_bounded"] and not a["error_by_construction"] for a in d["actions"])
    code, out = dsctl("verify-mapping", "--json", DOMAINS / "robot" / "goto.map")
    d = json.loads(out)
    assert code == 0 and d["bounds"] == []
    assert all(not a["error_bounded"] and a["error_by_construction"] for a in d["actions"])


# ---------------------------------------------------------------- what the output says


def test_text_says_at_least_and_the_bounds(tmp_path: Path) -> None:
    code, out = dsctl("--width", "200", "verify-mapping", HOLD, "-t", "0.9")
    assert code == 3
    assert "bounded (--epsilon 1e-10)" in out
    assert "at least 0.02439" in out and "introduced" in out and "inherited" in out
    assert "proved" not in out


def test_json_keys_and_epsilon_option() -> None:
    code, out = dsctl("verify-mapping", "--json", HOLD, "-t", "0.9", "--epsilon", "1e-6")
    d = json.loads(out)
    assert code == 3 and d["epsilon"] == 1e-6 and "--epsilon 1e-06" in d["bounds"] and d["bounded"] is True
    pick = next(x for x in d["actions"] if x["action"] == "pick()")
    assert pick["error_bounded"] is True and 0 < pick["error_unexplored"] < 1e-6
    assert pick["error"] == pytest.approx(pick["error_introduced"] + pick["error_inherited"], abs=0)
    # a larger ε explores less
    _, fine = dsctl("verify-mapping", "--json", HOLD, "-t", "0.9")
    assert json.loads(fine)["ll_states"] > d["ll_states"]


@pytest.mark.parametrize("eps", ["0", "-1", "2", "x"])
def test_epsilon_out_of_range_is_a_usage_error(eps: str) -> None:
    code, _ = dsctl("verify-mapping", HOLD, "--epsilon", eps)
    assert code == 2


def test_html_shows_the_errors_and_bounds(tmp_path: Path) -> None:
    out = tmp_path / "r.html"
    code, _ = dsctl("verify-mapping", HOLD, "-t", "0.9", "--html", out)
    page = out.read_text(encoding="utf-8")
    assert code == 3 and "--epsilon 1e-10" in page and "at least 0.02439" in page and "inherited" in page
