"""dsctl abstract (issue 22, item 2): the high-level theory derived from a low-level theory and a
mapping regenerates the written theory's behaviour on the bundled mappings, and differs from a broken
one by exactly its defect.

The reference each derivation is compared with is independent of it: the written high-level
theory's own reachable states and transitions, computed from its axioms by the model (the derivation
reads only its declarations), and verify-mapping run with the derived theory in its place.
"""

from __future__ import annotations

import functools
import json
import random
from pathlib import Path

import pytest

from dsctl import api
from dsctl.analysis.abstract import Abstraction, abstract, behaviour, learn
from dsctl.numbers import Rational, rational, rational_of_text
from dsctl.semantics.model import Model
from dsctl.semantics.world import Atom
from tests.conftest import BROKEN, DELIVERY, DOMAINS, ROBOT, dsctl, write

GRIPPER = DOMAINS / "gripper"


@functools.cache
def derived(path: Path, threshold: str = "1", exact: bool = False) -> Abstraction:
    return abstract(path, threshold=rational_of_text(threshold), exact=exact)


def transitions(ab: Abstraction) -> dict[tuple[tuple[str, ...], str], tuple[str, ...] | None]:
    """What the derivation observed: (state, action) to the state written (None: impossible)."""
    out = {}
    for c in ab.cells:
        before = tuple(ab.states[c.state].atom_list())
        out[(before, c.action.pretty())] = (
            tuple(ab.states[c.effect].atom_list()) if c.poss and c.effect is not None else None
        )
    return out


def test_goto_regenerates_the_written_theory() -> None:
    ab = derived(ROBOT / "goto.map")
    assert not ab.check_errors and not ab.issues and not ab.bounds
    assert ab.representation == "support"
    # by hand (the paper's robot): initially at neither place, goto(l) always possible and ends At(l)
    assert ab.states[0].atom_list() == []
    want = {}
    for s in ((), ("At(near)",), ("At(far)",)):
        for place in ("near", "far"):
            want[(s, f"goto({place})")] = (f"At({place})",)
    assert transitions(ab) == want
    # the same reachable behaviour as goto.bat, computed from its own axioms
    assert ab.comparison is not None and ab.comparison.equivalent, ab.comparison
    assert (ab.comparison.written_states, ab.comparison.written_transitions) == (3, 6)
    # and the mapping is a sound and complete abstraction of the derived theory, proved
    v = ab.verification
    assert v is not None and v.sound is True and v.complete is True and not v.bounded


def test_goto_derived_text_checks_and_reads_as_the_paper(tmp_path: Path) -> None:
    ab = derived(ROBOT / "goto.map")
    assert "□[a] At(p) ≡ a = goto(p) ∨ ¬∃p2 (a = goto(p2)) ∧ At(p);" in ab.text
    assert "□Poss(a) ≡ ∃p (a = goto(p));" in ab.text
    assert "initially ∀p (¬At(p));" in ab.text
    f = tmp_path / "goto-derived.bat"
    f.write_text(ab.text, encoding="utf-8")
    assert [d for d in api.check(f) if d.is_error] == []
    # its behaviour, from the checked file, is goto.bat's
    assert behaviour(Model(api.load_theory(f))) == behaviour(Model(api.load_theory(ROBOT / "goto.bat")))


def test_delivery_regenerates_the_written_theory() -> None:
    ab = derived(DELIVERY / "deliver.map")
    assert not ab.check_errors and not ab.issues and not ab.bounds
    assert ab.comparison is not None
    assert ab.comparison.equivalent, ab.comparison.differences[:3]
    assert ab.comparison.derived_states == 45
    v = ab.verification
    assert v is not None and v.sound is True and v.complete is True and not v.bounded
    # the effects are found as schemas over the arguments, not state by state
    assert "∃o2 (a = drop(o2) ∧ (o ≠ o2 ∧ In(o, r) ∨ o = o2 ∧ At(r)))" in ab.text


def test_gripper_under_a_threshold_is_bounded_and_says_so() -> None:
    ab = derived(GRIPPER / "pick.map", "0.95")
    assert ab.representation == "beliefs" and ab.bounded and not ab.exact
    assert any(b.startswith("--max-pairs") for b in ab.bounds)
    assert "Bounded (" in ab.text  # the file says it too
    assert ab.comparison is not None and ab.comparison.equivalent, ab.comparison
    v = ab.verification
    assert v is not None and v.sound is not False and v.complete is not False and v.bounded


def _diffs(ab: Abstraction) -> set[tuple[str, str | None, str | None, str | None]]:
    assert ab.comparison is not None
    return {(d.kind, d.action, d.written, d.derived) for d in ab.comparison.differences}


def test_broken_precondition_is_the_difference() -> None:
    # robot-goto-once.bat forbids goto(l) when At(l); the refinement does it
    ab = derived(BROKEN / "robot-goto-once.map")
    assert _diffs(ab) == {
        ("transition", "goto(near)", "impossible", "{At(near)}"),
        ("transition", "goto(far)", "impossible", "{At(far)}"),
    }
    assert ab.verification is not None and ab.verification.sound and ab.verification.complete


def test_broken_initial_state_is_the_difference() -> None:
    ab = derived(BROKEN / "robot-initially-near.map")
    assert ("initial state", None, "{At(near)}", "{}") in _diffs(ab)


def test_broken_refinement_that_never_ends_makes_the_action_impossible() -> None:
    # goto(far) senses but never moves: no run terminates, so Poss(goto(far)) is derived false
    ab = derived(BROKEN / "robot-sonar-only.map")
    d = {x for x in _diffs(ab) if x[0] == "transition"}
    assert d == {("transition", "goto(far)", "{At(far)}", "impossible")}
    assert "□Poss(a) ≡ a = goto(near);" in ab.text
    assert ab.verification is not None and ab.verification.sound and ab.verification.complete


def test_broken_effect_is_the_difference() -> None:
    # the high-level drop(o) puts o into the office; the refinement leaves it where the robot is
    ab = derived(BROKEN / "delivery-drop-to-office.map")
    d = [x for x in _diffs(ab) if x[0] == "transition"]
    assert d and all(x[1] is not None and x[1].startswith("drop(") for x in d)
    assert all("office" in (x[2] or "") for x in d)


def test_undetermined_and_not_deterministic_are_reported_with_probabilities(tmp_path: Path) -> None:
    # At(near) mapped to x < 2 while goto(near) stops once x ≤ 2 is known: the end may be at 2
    ab = derived(BROKEN / "robot-near-threshold.map", exact=True)
    assert {"undetermined", "not deterministic"} <= {i.kind for i in ab.issues}
    assert ab.states[0].atom_list() == [] and not ab.states[0].undetermined
    goto_near = next(g for g in ab.actions if g.pretty() == "goto(near)")
    c = ab.cell(0, goto_near)
    assert c is not None and not c.deterministic
    assert "Not deterministic: goto(near)" in ab.text
    # from the initial belief: At(near) known with the probability that run --enumerate gives for the
    # query Know(m(At(near))) after the refined program goto(near) (a second engine), and otherwise
    # undetermined: the two add up to 1 exactly
    write(tmp_path, {"near.golog": f"mapping {json.dumps(str(BROKEN / 'robot-near-threshold.map'))};\n\ngoto(near)\n"})
    prog = api.load_program(tmp_path / "near.golog")
    chain = api.explore(api.Engine(prog, exact=True))
    known = api.analyse(chain, queries=(api.parse_query("Know(∃x (Loc(x) ∧ x < 2))", prog.mapping.low),))  # type: ignore[union-attr]
    p_near = known.queries[0].probability
    # the state {} is reached again with the robot known at 2, from where goto(near) only senses and
    # ends in {} (At(near) known false): each outcome's interval over the two beliefs starts at 0
    assert c.beliefs == 2
    near = next(o for o in c.outcome_list() if o.state is not None and ab.states[o.state].atom_list() == ["At(near)"])
    assert (near.low, near.high) == (0, p_near) and p_near == rational(22521, 80360)
    undet = next(o for o in c.outcome_list() if o.state is not None and ab.states[o.state].undetermined)
    assert isinstance(p_near, Rational)
    assert (undet.low, undet.high) == (0, 1 - p_near)
    known_far = next(o for o in c.outcome_list() if o.state == 0)
    assert (known_far.low, known_far.high) == (0, 1)
    v = ab.verification
    assert v is not None and v.sound is False  # no deterministic theory fits: the mapping is defective


def test_outcome_probabilities_by_hand() -> None:
    # pick(o) grasps once (holds with 7/10, slips with 3/10), then only feels until it knows it holds
    # o: after a slip it feels for ever. From the initial state: Holding(letter) with 7/10, diverges 3/10
    ab = derived(BROKEN / "delivery-feel-only.map", exact=True)
    pick = next(g for g in ab.actions if g.pretty() == "pick(letter)")
    c = ab.cell(0, pick)
    assert c is not None and c.poss and c.complete is False
    got = {
        (o.kind, tuple(ab.states[o.state].atom_list()) if o.state is not None else None): (o.low, o.high)
        for o in c.outcome_list()
    }
    held = ("At(mailroom)", "Holding(letter)", "In(parcel, hall)")
    assert got == {
        ("state", held): (rational(7, 10), rational(7, 10)),
        ("diverges", None): (rational(3, 10), rational(3, 10)),
    }
    assert any(i.kind == "not almost surely" and i.state == 0 and i.action == pick for i in ab.issues)
    # written as possible with the terminating runs' effect; the mapping is then incomplete there
    assert ab.verification is not None and ab.verification.complete is False and ab.verification.sound is True


def test_learn_separates_every_sample() -> None:
    rng = random.Random(7)
    atoms: list[Atom] = [("F", (i,)) for i in range(6)]
    for _ in range(200):
        states = list({frozenset(a for a in atoms if rng.random() < 0.5) for _ in range(rng.randint(1, 20))})
        rng.shuffle(states)
        k = rng.randint(0, len(states))
        pos, neg = states[:k], states[k:]
        for keep_first in (False, True):
            dnf = learn(pos, neg, atoms, keep_first)
            for s in pos:
                assert any(all((a in s) == v for a, v in t) for t in dnf)
            for s in neg:
                assert not any(all((a in s) == v for a, v in t) for t in dnf)


def test_declarations_only_are_enough(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "decl.bat": "sort Place = {near, far};\nfluent At(Place);\naction goto(l: Place);\n",
            "decl.map": (ROBOT / "goto.map")
            .read_text(encoding="utf-8")
            .replace('"goto.bat"', '"decl.bat"')
            .replace('"robot.bat"', json.dumps(str(ROBOT / "robot.bat"))),
        },
    )
    ab = abstract(tmp_path / "decl.map")
    assert ab.comparison is None and not ab.issues
    assert behaviour(Model(api.load_theory(ROBOT / "goto.bat")))[1].keys() == {
        frozenset(ab.states[c.effect].atoms) for c in ab.cells if c.effect is not None
    } | {frozenset()}
    assert ab.verification is not None and ab.verification.sound and ab.verification.complete


# ---------------------------------------------------------------- the command


def test_cli_writes_the_theory_and_exits_by_the_verdict(tmp_path: Path) -> None:
    out = tmp_path / "g.bat"
    code, text = dsctl("abstract", ROBOT / "goto.map", "-o", out)
    assert code == 0, text
    assert "same reachable behaviour as" in text
    assert out.read_text(encoding="utf-8") == derived(ROBOT / "goto.map").text
    code, text = dsctl("abstract", ROBOT / "goto.map", "-o", out)
    assert code == 2 and "E007" in text  # exists, no --force
    code, text = dsctl("abstract", BROKEN / "robot-sonar-only.map", "--no-verify")
    assert code == 1 and "□Poss(a) ≡ a = goto(near);" in text


@pytest.mark.parametrize("target", ["robot.bat", "goto.bat", "goto.map"])
def test_cli_never_writes_over_an_input(target: str) -> None:
    before = (ROBOT / target).read_bytes()
    code, text = dsctl("abstract", ROBOT / "goto.map", "-o", ROBOT / target, "--force")
    assert code == 2 and "E007" in text
    assert (ROBOT / target).read_bytes() == before


def test_cli_json() -> None:
    code, out = dsctl("abstract", ROBOT / "goto.map", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["schema"] == 1 and data["exact"] is True and data["bounded"] is False
    assert data["comparison"]["equivalent"] is True
    assert data["verification"]["sound"] is True and data["verification"]["complete"] is True
    assert data["theory"] == derived(ROBOT / "goto.map").text
    assert len(data["transitions"]) == 6 and all(t["deterministic"] for t in data["transitions"])
    code, out = dsctl("abstract", BROKEN / "robot-near-threshold.map", "--json", "--no-verify")
    data = json.loads(out)
    assert code == 1 and not data["exact"]
    assert {i["kind"] for i in data["issues"]} >= {"undetermined", "not deterministic"}


def test_functional_fluents_numbers_and_an_impossible_instance(tmp_path: Path) -> None:
    # a high-level functional fluent over an integer sort; set(2) is never possible at the low level
    write(
        tmp_path,
        {
            "hl.bat": "sort Level = 0..2;\nfluent level: Level;\nfluent Lit;\naction press(k: Level);\naction toggle;\n",
            "low.bat": (
                "sort Level = 0..2;\nfluent L(Level);\nfluent On;\naction set(k: Level);\naction flip;\n"
                "□[a] L(x) ≡ a = set(x) ∨ ¬∃y (a = set(y)) ∧ L(x);\n"
                "□[a] On ≡ a = flip ∧ ¬On ∨ a ≠ flip ∧ On;\n"
                "□Poss(a) ≡ ∃k (a = set(k) ∧ k ≠ 2) ∨ a = flip;\n"
                "initially L(0) ∧ ¬On;\n"
            ),
            "m.map": (
                'high "hl.bat";\nlow "low.bat";\nfluent level(v) ↦ L(v);\nfluent Lit ↦ On;\n'
                "action press(k) ↦ set(k)\naction toggle ↦ flip\n"
            ),
        },
    )
    ab = abstract(tmp_path / "m.map")
    assert not ab.check_errors and not ab.issues and not ab.bounds
    assert ab.states[0].atom_list() == ["level = 0"]
    assert "initially level = 0 ∧ ¬Lit;" in ab.text
    assert "□Poss(a) ≡ a = press(0) ∨ a = press(1) ∨ a = toggle();" in ab.text
    assert len(ab.states) == 4 and all(not c.poss for c in ab.cells if c.action.pretty() == "press(2)")
    assert ab.verification is not None and ab.verification.sound and ab.verification.complete


def test_a_probability_below_one_never_reads_as_one() -> None:
    from dsctl.analysis.abstract import probability_text

    assert probability_text(1 - 1.127e-16) == ">.9999"
    assert probability_text(1e-300) not in ("0", "1") and probability_text(0.0) == "0"
    assert probability_text(1.0) == "1" and probability_text(rational(7, 10)) == "7/10"
    # the hold mapping under θ = 0.9: pick ends in {Holding} on every run explored, the rest unexplored
    ab = derived(GRIPPER / "hold.map", "0.9")
    assert ab.bounded and ab.comparison is not None and ab.comparison.equivalent
    pick = next(c for c in ab.cells if c.state == 0 and c.action.pretty() == "pick()")
    held = next(o for o in pick.outcome_list() if o.kind == "state")
    unexplored = next(o for o in pick.outcome_list() if o.kind == "unexplored")
    assert 0 < unexplored.high < 1e-10 and held.high < 1
    from dsctl.analysis.abstract import outcome_text

    assert "with probability >.9999" in outcome_text(ab, held)


@pytest.mark.parametrize("path", sorted(BROKEN.glob("*.map")), ids=lambda p: p.name)
def test_every_broken_mapping_shows_its_defect(path: Path) -> None:
    # each broken mapping differs from its written theory, or its refinements do what no
    # deterministic theory says (reported); where nothing is reported, the mapping is a sound and
    # complete abstraction of the derived theory, proved
    ab = derived(path)
    assert not ab.check_errors and not ab.bounds
    assert ab.comparison is not None
    assert not ab.comparison.equivalent or ab.issues
    v = ab.verification
    assert v is not None and not v.bounded
    if not ab.issues:
        assert v.sound is True and v.complete is True, [x.kind for x in v.violations]
    else:
        assert v.sound is False or v.complete is False


def test_cli_input_errors_are_located(tmp_path: Path) -> None:
    write(tmp_path, {"m.map": 'high "nothere.bat";\nlow "nothere-either.bat";\n'})
    code, text = dsctl("abstract", tmp_path / "m.map")
    assert code == 2
    assert "m.map:1:1: error[E004]: cannot find 'nothere.bat'" in text
    assert "m.map:2:1: error[E004]: cannot find 'nothere-either.bat'" in text
    code, text = dsctl("abstract", ROBOT / "goto.bat")
    assert code == 2 and "E006" in text and "not a mapping" in text


def test_cli_dash_is_standard_output() -> None:
    code, out = dsctl("abstract", ROBOT / "goto.map", "-o", "-", "--no-verify")
    assert code == 0 and out.startswith("// The high-level theory derived by dsctl abstract from goto.map")
    assert "□Poss(a) ≡ ∃p (a = goto(p));" in out


def test_a_file_name_cannot_reach_the_terminal_as_control_codes(tmp_path: Path) -> None:
    name = "goto\x1b]0;pwned\x07\nx.map"
    text = (ROBOT / "goto.map").read_text(encoding="utf-8").replace('"', "'")
    text = text.replace("'goto.bat'", json.dumps(str(ROBOT / "goto.bat"))).replace(
        "'robot.bat'", json.dumps(str(ROBOT / "robot.bat"))
    )
    (tmp_path / name).write_text(text, encoding="utf-8")
    ab = abstract(tmp_path / name, verify=False)
    assert "\x1b" not in ab.text and "\x07" not in ab.text
    assert all(line.startswith("//") or not line.startswith("x.map") for line in ab.text.splitlines())
    assert [d for d in api.check(_saved(tmp_path, ab.text)) if d.is_error] == []


def _saved(folder: Path, text: str) -> Path:
    f = folder / "derived.bat"
    f.write_text(text, encoding="utf-8")
    return f


MIX_LOW = """sort G = {set, clear, keep};
fluent Holding;
action mix(nature g: G);
□[a] Holding ≡ a = mix(set) ∨ Holding ∧ a ≠ mix(clear);
□Poss(a) ≡ ⊤;
□l(a, u) ≡ a = mix(set) ∧ u = .5 ∨ a = mix(clear) ∧ u = .05 ∨ a = mix(keep) ∧ u = .45;
□oi(a, a') ≡ ∃g, h (a = mix(g) ∧ a' = mix(h)) ∨ a = a';
initially { 0.95: Holding, 0.05: ¬Holding };
"""
MIX_HIGH = """fluent Holding;
action look();
□[a] Holding ≡ Holding;
□Poss(a) ≡ ⊤;
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially Holding;
"""


def test_float_beliefs_taken_for_one_by_rounding_derive_nothing_exactly(tmp_path: Path) -> None:
    """B(Holding) falls towards 10/11 and never reaches it: the float beliefs meet to 12 digits where
    the exact ones never do, so floats must not say 'derived exactly' (exact says bounded)."""
    (tmp_path / "low.bat").write_text(MIX_LOW, encoding="utf-8")
    (tmp_path / "hl.bat").write_text(MIX_HIGH, encoding="utf-8")
    m = tmp_path / "m.map"
    m.write_text('high "hl.bat";\nlow "low.bat";\nfluent Holding ↦ Holding;\naction look ↦ mix()\n', encoding="utf-8")
    floats = abstract(m, threshold=rational(9, 10))
    assert floats.bounded and not floats.exact
    assert any("merges of float beliefs equal only to 12 digits" in b for b in floats.bounds)
    exact = abstract(m, threshold=rational(9, 10), exact=True, max_pairs=100)
    assert exact.bounded and not exact.exact
