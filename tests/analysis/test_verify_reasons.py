"""verify-mapping's violations carry their reasons as data (dsctl.analysis.verify.results): the
high-level state, the true low-level world, the action a refinement tries, the loop it goes round, the
atoms with their beliefs, weights and margins below θ. Each reason is checked here against an
independent computation on the theories (the high-level model replayed along the witness, the
low-level model's preconditions, the weights summed by hand), and its words against the reason.
"""

from __future__ import annotations

import functools
from fractions import Fraction
from pathlib import Path

from dsctl import core as C
from dsctl.analysis.verify import (
    EffectNotIsomorphic,
    LoopsSilently,
    NeverEnds,
    NotIsomorphic,
    PossFalse,
    Stuck,
    Verification,
    Violation,
    verify_mapping,
)
from dsctl.api import load_mapping
from dsctl.output import violations as words
from dsctl.semantics.model import Model
from dsctl.semantics.world import World
from tests.conftest import BROKEN, dsctl_json, write


@functools.cache
def verify(path: Path) -> Verification:
    return verify_mapping(load_mapping(path))


def first(v: Verification, kind: str) -> Violation:
    return next(x for x in v.violations if x.kind == kind)


def hl_state_after(path: Path, trace: list[C.GroundAction]) -> World:
    """The high-level state after ``trace``, replayed on a model of the high-level theory of its own."""
    m = load_mapping(path)
    high = Model(m.high)
    (s, _), *rest = high.initial_belief()
    assert not rest  # the high level is deterministic with one initial state
    for a in trace:
        assert high.poss(a, s)
        s = high.do(a, s)
    return s


def same_world(a: World, b: World) -> bool:
    """Worlds of different models are different objects: compare their true atoms."""
    return a.atom_list() == b.atom_list()


def test_initial_state_reason_is_the_initial_pair() -> None:
    """robot-initially-near: the high level starts At(near), the robot at Loc(3): the reason names the
    high-level initial state and the atom, with the one possible world against it."""
    v = verify(BROKEN / "robot-initially-near.map")
    x = first(v, "initial state")
    assert isinstance(x.reason, NotIsomorphic) and x.hl_action is None and x.hl_trace == []
    assert same_world(x.reason.state, hl_state_after(BROKEN / "robot-initially-near.map", []))
    (mm,) = x.mismatches
    assert (mm.atom, mm.high, mm.holds_in, mm.worlds) == ("At(near)", True, 0, 1)
    assert [w.atom_list() for w in mm.against] == [["Loc(3)"]]
    assert mm.belief is None and mm.weights is None and mm.margin is None  # support only: no numbers
    assert words.message(x) == (
        "At(near) holds at the high level, but the agent does not know m(At(near)): "
        "it holds in 0 of the 1 possible worlds; it is false in {Loc(3)}"
    )


def test_precondition_reason_names_the_high_level_state() -> None:
    """robot-goto-once: m(goto(near)) terminates where the high level forbids goto(near). The state of
    the reason is the one the high-level trace leads to, and Poss is false there."""
    path = BROKEN / "robot-goto-once.map"
    x = first(verify(path), "precondition")
    r = x.reason
    assert isinstance(r, PossFalse) and r.action == x.hl_action == x.hl_trace[-1]
    before = hl_state_after(path, x.hl_trace[:-1])
    assert same_world(r.state, before)
    assert not Model(load_mapping(path).high).poss(r.action, before)
    assert r.world.atom_list() and words.message(x).endswith(f"is false at the high level in {words.hl_state(r.state)}")


def test_effect_reason_is_the_state_after_the_action() -> None:
    """delivery-drop-to-office: the reason's high-level state is do(A, s_h) replayed independently; each
    atom it names disagrees, in the true world at the end of m(A), with that state."""
    path = BROKEN / "delivery-drop-to-office.map"
    x = first(verify(path), "effect")
    r = x.reason
    assert isinstance(r, EffectNotIsomorphic) and r.action == x.hl_trace[-1]
    assert same_world(r.after, hl_state_after(path, x.hl_trace))
    assert r.mismatches and all(r.world in mm.against for mm in r.mismatches)
    assert "In(letter, mailroom)" in {mm.atom for mm in r.mismatches}
    for mm in r.mismatches:
        assert mm.holds_in + (len(mm.against) if mm.high else -len(mm.against)) == (mm.worlds if mm.high else 0)
    assert words.details(x) == [words.mismatch_text(mm, 1) for mm in r.mismatches]


def test_stuck_reason_names_the_action_tried_and_the_true_world() -> None:
    """delivery-goto-right-only: in cell 5 the refinement tries move(1) into the wall. No instance of it
    is possible in the reason's true world (by the low-level theory's own preconditions)."""
    path = BROKEN / "delivery-goto-right-only.map"
    x = first(verify(path), "stuck")
    r = x.reason
    assert isinstance(r, Stuck) and r.attempt is not None and r.blocked is None
    assert r.attempt.pretty() == "move(1)" and "Pos(5)" in r.world.atom_list()
    low = Model(load_mapping(path).low)
    w = low.world(r.world.atoms)
    instances = low.instances(low.theory.actions[r.attempt.name], r.attempt.args)  # nature's arguments added
    assert len(instances) > 1 and not any(low.poss(g, w) for g in instances)
    assert words.message(x) == f"m({r.action.pretty()}) gets stuck: move(1) is not possible in the true world {r.world}"


def test_loop_reason_lists_the_actions_it_goes_round() -> None:
    """delivery-feel-only: after a slipped grasp the refinement only feels: the loop is feel(letter,
    empty) again and again, and it closes (the run comes back where it was)."""
    x = first(verify(BROKEN / "delivery-feel-only.map"), "non-termination")
    r = x.reason
    assert isinstance(r, NeverEnds) and r.closes and r.loop
    assert {a.pretty() for a in r.loop} == {"feel(letter, empty)"}
    assert x.ll_trace[-1].pretty() == "grasp(letter, slip)"
    assert words.details(x) == [
        "it can go on: feel(letter, empty), feel(letter, empty), … (and never knows enough to stop)"
    ]


def test_silent_loop_reason() -> None:
    """robot-wait-without-sensing: the refinement waits in a loop that does no action."""
    x = first(verify(BROKEN / "robot-wait-without-sensing.map"), "non-termination")
    r = x.reason
    assert isinstance(r, LoopsSilently) and r.action.pretty() == "goto(near)"
    assert r.cause == "the program loops for ever without doing any action"
    assert words.details(x) == []


# A low-level P that is true with .7 (no action changes it), mapped to a high-level Q that holds.
LOW = """
fluent P;
action go();
□[a] P ≡ P;
□Poss(a) ≡ ⊤;
□l(a, u) ≡ u = 1;
initially { .7: P, .3: ¬P };
"""
HIGH = """
fluent Q;
action a();
□[b] Q ≡ Q;
□Poss(b) ≡ ⊤;
□l(b, u) ≡ u = 1;
initially Q;
"""
MAP = 'high "hl.bat";\nlow "low.bat";\nfluent Q ↦ P;\naction a ↦ go()\n'


def test_threshold_reason_has_the_belief_its_weights_and_the_margin(tmp_path: Path) -> None:
    """At θ = 9/10 the initial pair is not θ-isomorphic: B(m(Q)) = B(P) = 7/10. The atom carries the
    belief, the world against it ({}, where P is false) with its weight 3/10 = 1 - 7/10, and the margin
    7/10 - 9/10 = -1/5, exactly."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": MAP})
    v = verify_mapping(load_mapping(tmp_path / "m.map"), threshold=Fraction(9, 10), exact=True)
    x = first(v, "initial state")
    assert isinstance(x.reason, NotIsomorphic) and x.reason.state.atom_list() == ["Q"]
    assert x.threshold == Fraction(9, 10) and not x.know
    (mm,) = x.mismatches
    assert (mm.atom, mm.high, mm.holds_in, mm.worlds) == ("Q", True, 1, 2)
    assert mm.belief == mm.agree == Fraction(7, 10) and mm.margin == Fraction(-1, 5)
    assert [w.atom_list() for w in mm.against] == [[]] and mm.weights == (Fraction(3, 10),)
    # exact numbers as fractions, a weight as a probability
    assert words.message(x) == (
        "Q holds at the high level, but B(m(Q)) < 9/10: B(m(Q)) = 7/10; it is false in {} (.300)"
    )


def test_margin_above_threshold_is_the_verdicts(tmp_path: Path) -> None:
    """At θ = 3/5 the same pair is θ-isomorphic: no violation, and the verdict's margin is
    B(P) - θ = 7/10 - 3/5 = 1/10; with θ = 1 (Know) the agent does not know P, and no number is
    kept (the support decides)."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": MAP})
    v = verify_mapping(load_mapping(tmp_path / "m.map"), threshold=Fraction(3, 5), exact=True)
    assert v.ok and not v.violations and v.margin == Fraction(1, 10)
    v1 = verify_mapping(load_mapping(tmp_path / "m.map"), exact=True)
    (mm,) = first(v1, "initial state").mismatches
    assert mm.belief is None and mm.margin is None and mm.holds_in == 1 and mm.worlds == 2


# ---------------------------------------------------------------- the JSON form of the reasons


def test_json_reason_of_a_stuck_refinement() -> None:
    """--json writes the reason's fields beside the message, which is the same sentence as before."""
    code, d = dsctl_json("verify-mapping", BROKEN / "delivery-goto-right-only.map")
    assert code == 1
    v = next(x for x in d["violations"] if x["kind"] == "stuck")
    r = v["reason"]
    assert r["type"] == "stuck" and r["action"] == v["hl_action"] and r["attempt"] == "move(1)" and r["blocked"] is None
    assert "Pos(5)" in r["world"] and v["atoms"] == [] and v["details"] == []
    world = "{" + ", ".join(a.replace(",", ", ") for a in r["world"]) + "}"
    assert v["message"] == f"m(goto(hall)) gets stuck: move(1) is not possible in the true world {world}"


def test_json_reason_of_a_belief_below_threshold(tmp_path: Path) -> None:
    """The atoms of a θ violation in JSON: B(m(Q)), the side that should hold, the margin, and the
    weight of each world against, as exact numbers with --exact."""
    write(tmp_path, {"low.bat": LOW, "hl.bat": HIGH, "m.map": MAP})
    code, d = dsctl_json("verify-mapping", tmp_path / "m.map", "--threshold", "0.9", "--exact")
    assert code == 1
    v = next(x for x in d["violations"] if x["kind"] == "initial state")
    assert v["reason"] == {"type": "not isomorphic", "hl_state": ["Q"]}
    (a,) = v["atoms"]
    assert (a["belief"], a["agree"], a["margin"]) == ("7/10", "7/10", "-1/5")
    assert a["against"] == [[]] and a["against_weights"] == ["3/10"]
    assert v["message"].startswith("Q holds at the high level, but B(m(Q)) < 9/10")


def test_json_reasons_of_the_other_kinds() -> None:
    """Each kind's reason names its type and the worlds and states that make it."""
    _, d = dsctl_json("verify-mapping", BROKEN / "robot-goto-once.map")
    r = next(x for x in d["violations"] if x["kind"] == "precondition")["reason"]
    assert r["type"] == "not possible" and r["hl_state"] and r["world"]
    _, d = dsctl_json("verify-mapping", BROKEN / "robot-wait-without-sensing.map")
    r = d["violations"][0]["reason"]
    assert r == {
        "action": "goto(near)",
        "type": "loops without acting",
        "cause": "the program loops for ever without doing any action",
        "world": r["world"],
    }
    _, d = dsctl_json("verify-mapping", BROKEN / "robot-sonar-only.map")
    r = next(x for x in d["violations"] if x["kind"] == "non-termination")["reason"]
    assert r["type"] == "never ends" and r["loop_closes"] is True and set(r["loop"]) == {"sonar(2)"}
