"""``verify-mapping --repair`` (issue 22, item 1): the broken corpus's mappings repaired from their
witnesses, each repair verified again from the file written; the search is deterministic, never
edits a theory, and says why when it finds no repair."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from dsctl.analysis.repair import output_text, repair_mapping
from dsctl.analysis.verify import verify_mapping
from dsctl.lang import rewrite as R
from dsctl.lang import syntax as S
from dsctl.lang.loader import Loader
from dsctl.lang.parse import parse_file, parse_text
from dsctl.lang.printer import format_file
from tests.conftest import BROKEN, DOMAINS, dsctl

# each mapping whose defect lies in the mapping (domains/broken/README.md), and the edit that repairs it
REPAIRED = {
    "robot-big-step.map": (False, "replace move(-2) by move(-1)"),
    "robot-near-threshold.map": (False, "≤ → < in y ≤ 2 in the loop guard"),
    "robot-sonar-only.map": (False, "insert move(1) before sonar()"),
    "robot-wait-without-sensing.map": (False, "insert sonar() before if Know(∃y (Loc(y) ∧ y > 2)) then move(-1) fi"),
    "delivery-feel-only.map": (False, "insert grasp(o) before feel(o)"),
    "delivery-grasp-blind.map": (False, "insert feel(o) after every grasp(o)"),
    "delivery-in-held.map": (True, "drop Holding(o) ∧ ∃p (Pos(p) ∧ room(p) = r) from ObjIn(o, r) ∨ Holding(o)"),
    # a precondition the high level states (wrongly or not): the refinement guarded by it, read through m
    "robot-goto-once.map": (False, "guard with ?(Know(∃x1 (x = x1 ∧ ¬(x1 = near ∧ ∃x (Loc(x) ∧ x ≤ 2)"),
    "delivery-drop-office-only.map": (
        False,
        "guard with ?(Know(∃o3 (o = o3 ∧ Holding(o3) ∧ ∃p (Pos(p) ∧ room(p) = office))))",
    ),
}


def _theories() -> dict[str, str]:
    out = {}
    for p in sorted(DOMAINS.rglob("*.bat")):
        out[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


@pytest.mark.parametrize("name", sorted(REPAIRED))
def test_repaired_mapping_verifies_sound_and_complete(name: str, tmp_path: Path) -> None:
    fluent, what = REPAIRED[name]
    r = repair_mapping(BROKEN / name, fluent_edits=fluent)
    assert not r.original.ok  # it was broken
    assert r.complete and r.verification is not None and r.verification.ok
    assert [e.what[: len(what)] for e in r.edits] == [what]
    assert "\n-" in r.diff(name) or "\n+" in r.diff(name)
    # the file written, read back from elsewhere (its theories named relative to it), verifies
    out = tmp_path / "sub" / "fixed.map"
    out.parent.mkdir()
    out.write_text(output_text(r, out), encoding="utf-8")
    v = verify_mapping(Loader().mapping(out))
    assert v.ok and v.sound and v.complete and not v.bounded


def test_the_in_held_fluent_needs_fluent_edits() -> None:
    """Without --allow-fluent-edits the fluent's formula is not touched, and pick's refinement alone
    cannot be repaired: the answer says so and points at the option."""
    r = repair_mapping(BROKEN / "delivery-in-held.map")
    assert not r.complete and all(not e.family == "fluent" for e in r.edits)
    assert r.targets == ["m(pick)"]
    from dsctl.output.repair import reasons

    assert any("--allow-fluent-edits" in w for w in reasons(r))


def test_repair_is_deterministic() -> None:
    a = repair_mapping(BROKEN / "robot-wait-without-sensing.map")
    b = repair_mapping(BROKEN / "robot-wait-without-sensing.map")
    assert a.diff("x") == b.diff("x") and a.tried == b.tried and a.verified == b.verified


def test_a_theory_defect_is_explained_not_repaired() -> None:
    """The initial pair does not depend on the refinements: no action edit is even tried, and the
    answer names the high-level initial state."""
    r = repair_mapping(BROKEN / "robot-initially-near.map")
    assert not r.complete and r.tried == 0 and not r.edits
    from dsctl.output.repair import reasons

    (why,) = reasons(r)
    assert why.startswith("initial state") and "high-level theory's initial state" in why


def test_the_budget_is_counted_by_the_clock_given() -> None:
    """A clock that jumps past the budget after the original's verification stops the search before
    any candidate: the answer says the budget ran out."""
    ticks = iter([0.0] + [1000.0] * 10_000)
    r = repair_mapping(BROKEN / "robot-sonar-only.map", max_seconds=10, clock=lambda: next(ticks))
    assert r.out_of_time and r.tried == 0 and not r.complete


def test_cli_writes_the_repair_and_leaves_the_theories_alone(tmp_path: Path) -> None:
    before = _theories()
    mapping_before = (BROKEN / "robot-sonar-only.map").read_bytes()
    out = tmp_path / "fixed.map"
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "-o", out)
    assert code == 0, text
    assert "+      move(1);" in text and "repaired: sound: yes   complete: yes" in text
    assert _theories() == before and (BROKEN / "robot-sonar-only.map").read_bytes() == mapping_before
    assert dsctl("verify-mapping", out)[0] == 0
    # never over an existing file without --force, nor over the input
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "-o", out)
    assert code == 2 and "exists" in text
    code, text = dsctl(
        "verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "-o", BROKEN / "robot-sonar-only.map", "--force"
    )
    assert code == 2 and (BROKEN / "robot-sonar-only.map").read_bytes() == mapping_before


def test_cli_exit_codes_and_json() -> None:
    code, text = dsctl("verify-mapping", BROKEN / "robot-initially-near.map", "--repair", "--json")
    assert code == 1
    d = json.loads(text)
    assert d["schema"] == 1 and d["repair"] == "none" and d["complete"] is False and d["written"] is None
    assert d["reasons"][0]["kind"] == "initial state"
    code, text = dsctl("verify-mapping", BROKEN / "robot-big-step.map", "--repair", "--json")
    d = json.loads(text)
    assert code == 0 and d["repair"] == "repaired" and d["repaired"]["sound"] and d["repaired"]["complete"]
    assert d["size"] == 1 and "\n-      move(-2);\n+      move(-1);\n" in d["diff"]
    code, text = dsctl("verify-mapping", DOMAINS / "robot" / "goto.map", "--repair", "--json")
    assert code == 0 and json.loads(text)["repair"] == "not needed"
    # the budget runs out before the first candidate (the original's verification alone takes longer)
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "--max-seconds", "0.000001")
    assert code == 3 and "--max-seconds" in text
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "--max-seconds", "nan")
    assert code == 2 and "nan is not a number of seconds" in text
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "-o", "x.map")
    assert code == 2 and "go with --repair" in text
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "--all")
    assert code == 2 and "--all do not" in text
    # a mapping with no violation within the bounds is not searched, nor said to be fine
    code, text = dsctl("verify-mapping", DOMAINS / "gripper" / "pick.map", "-t", "0.95", "--repair", "--json")
    assert code == 3 and json.loads(text)["repair"] == "unproved"
    # the bounds go to every verification: one pair is too few to prove the repair
    code, text = dsctl("verify-mapping", BROKEN / "robot-sonar-only.map", "--repair", "--max-pairs", "1", "--json")
    d = json.loads(text)
    assert code == 3 and d["repair"] == "bounded" and d["repaired"]["bound"] == "--max-pairs 1"


# ---------------------------------------------------------------- the rewrites


def test_every_candidate_prints_and_reads_back_as_itself() -> None:
    """The printer's contract holds for the edited trees: each candidate parses back to itself."""
    tree = parse_file(BROKEN / "delivery-grasp-blind.map").tree
    assert isinstance(tree, S.MappingFile)
    low: R.LowActions = [("grasp", [[]]), ("feel", [[]])]
    edits = list(R.single_edits(tree, {"pick"}, {"In"}, low)) + list(R.uniform_edits(tree, {"pick"}, low))
    assert len(edits) > 20
    for e in edits:
        back = parse_text(format_file(e.tree), "map", tree.path).tree
        assert back == e.tree, e.what


def test_expression_edits() -> None:
    e = S.Compare("<=", S.Name("y"), S.Num(2, "2"))
    got = {d: x for d, x in R.expr_variants(e)}
    assert got["≤ → < in y ≤ 2"] == S.Compare("<", S.Name("y"), S.Num(2, "2"))
    assert got["2 → 3"] == S.Compare("<=", S.Name("y"), S.Num(3, "3"))
    assert got["2 → 1"] == S.Compare("<=", S.Name("y"), S.Num(1, "1"))
    both = S.Or((S.Name("a"), S.Name("b")))
    assert [x for _, x in R.expr_variants(both)] == [S.Name("b"), S.Name("a")]


def test_no_partial_repair_hides_violations_by_reaching_fewer_pairs() -> None:
    """goto(r) that only steps right needs more than a small edit. Edits that leave fewer violations
    only because fewer pairs are reached (goto never senses again) or because the refinement now gets
    stuck on another action are no partial repairs: none is shown, and all three groups remain."""
    r = repair_mapping(BROKEN / "delivery-goto-right-only.map")
    assert not r.complete and not r.edits and r.verified > 0
    assert r.reasons() == [("stuck", "goto(hall)"), ("stuck", "goto(office)"), ("stuck", "goto(mailroom)")]


def test_a_belief_threshold_is_raised_to_theta_and_the_repair_is_bounded(tmp_path: Path) -> None:
    """The gripper's pick loops until B(Holding) ≥ .9 where verification asks θ = .95: the repair sets
    the loop's threshold to θ. Beliefs with weights never repeat, so the repaired mapping has no
    violation only within the bounds: it is said to be bounded, not proved, and the exit status is 3."""
    gripper = DOMAINS / "gripper"
    text = (gripper / "pick.map").read_text(encoding="utf-8")
    assert "B(Holding) < 0.95" in text
    text = text.replace("B(Holding) < 0.95", "B(Holding) < 0.9")
    text = text.replace('"gripper-hl.bat"', f'"{(gripper / "gripper-hl.bat").as_posix()}"')
    text = text.replace('"gripper.bat"', f'"{(gripper / "gripper.bat").as_posix()}"')
    broken = tmp_path / "pick.map"
    broken.write_text(text, encoding="utf-8")
    from dsctl.numbers import rational

    r = repair_mapping(broken, threshold=rational(19, 20))
    assert not r.original.ok and r.bounded and not r.complete
    assert [e.what for e in r.edits] == ["0.9 → 0.95 in the loop guard"]
    code, out = dsctl("verify-mapping", broken, "--threshold", "0.95", "--repair", "--json")
    d = json.loads(out)
    assert code == 3 and d["repair"] == "bounded" and d["complete"] is False
    assert d["repaired"]["sound"] is None and d["repaired"]["bounded"] is True


def test_the_verifier_reports_each_violation_to_its_hook() -> None:
    """The hook the search stops a lost candidate by sees every violation, as it is recorded."""
    from dsctl.analysis.verify import Verifier

    seen: list[int] = []
    ver = Verifier(Loader().mapping(BROKEN / "robot-goto-stays.map"))
    ver.on_violation = lambda vf: seen.append(vf.found)
    v = ver.run()
    assert v.found > 1 and seen == list(range(1, v.found + 1))


# the mappings paired with a broken .bat whose violations no edit of the mapping removes (the two
# with a wrong precondition are repaired above, by guarding the refinement with it)
THEORY_DEFECTS = [
    "robot-initially-near.map",
    "robot-goto-stays.map",
    "delivery-initial-parcel.map",
    "delivery-drop-to-office.map",
]


@pytest.mark.parametrize("name", THEORY_DEFECTS)
def test_a_defect_in_the_high_level_theory_is_explained(name: str) -> None:
    """The mappings paired with a broken .bat (domains/broken/README.md) with a wrong initial state or
    effect: no repair, and each violation that remains is explained by what the high-level theory may
    state wrongly."""
    assert (BROKEN / name.replace(".map", ".bat")).is_file()
    from dsctl.output.repair import reasons

    r = repair_mapping(BROKEN / name)
    assert not r.complete and not r.out_of_time and r.reasons()
    assert all("high-level" in w and "may be stated wrongly" in w for w in reasons(r)), reasons(r)


def test_the_precondition_read_through_the_mapping() -> None:
    """Poss(a) with a = A(x̄): an equation with another action is false, one with A equates the
    arguments; fluents become their mapped formulas; bound variables are renamed, so the action's own
    parameter o is not captured by the axiom's ∃o."""
    robot = parse_file(DOMAINS / "robot" / "goto.map").tree
    poss = parse_file(DOMAINS / "robot" / "goto.bat").tree
    assert isinstance(robot, S.MappingFile) and isinstance(poss, S.TheoryFile)
    (ax,) = [i for i in poss.items if isinstance(i, S.PreconditionAxiom)]
    from dsctl.lang.printer import format_expr

    got = R.precondition_through(ax, robot.actions[0], robot.fluents)
    assert got is not None and format_expr(got) == "x = near ∨ x = far"
    mp = parse_file(BROKEN / "delivery-drop-office-only.map").tree
    bat = parse_file(BROKEN / "delivery-drop-office-only.bat").tree
    assert isinstance(mp, S.MappingFile) and isinstance(bat, S.TheoryFile)
    (ax,) = [i for i in bat.items if isinstance(i, S.PreconditionAxiom)]
    by = {a.name: R.precondition_through(ax, a, mp.fluents) for a in mp.actions}
    assert by["drop"] is not None and by["goto"] is not None
    assert format_expr(by["drop"]) == "∃o3 (o = o3 ∧ Holding(o3) ∧ ∃p (Pos(p) ∧ room(p) = office))"
    assert format_expr(by["goto"]) == "∃r1 (r = r1)"
