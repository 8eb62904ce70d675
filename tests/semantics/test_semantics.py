"""Belief, knowledge and probabilities checked against hand derivations (exact rationals)."""

from __future__ import annotations

import random
from fractions import Fraction as F
from pathlib import Path
from typing import Any, cast

import pytest

from dsctl.analysis.chain import explore
from dsctl.analysis.sampling import sample_run
from dsctl.analysis.statistics import analyse
from dsctl.diagnostics import ModelError
from dsctl.lang.loader import Loader
from dsctl.semantics.belief import Belief, View
from dsctl.semantics.engine import Engine
from dsctl.semantics.model import Model
from tests.conftest import ROBOT, TEXTBOOK, num


def weights(b: Belief) -> dict[str, object]:
    return {", ".join(w.atom_list()): p for w, p in b.rows()}


@pytest.fixture(scope="module")
def robot() -> Model:
    return Model(Loader().theory(ROBOT / "robot.bat"))


def test_robot_belief_after_sonar_and_noisy_move(robot: Model) -> None:
    g = robot.ground_named
    b = Belief.initial(robot, exact=True)
    assert weights(b) == {"Loc(3)": F(1)}
    b = b.progress(robot, g("sonar", (3,)))
    assert weights(b) == {"Loc(3)": F(1)}
    # move(-1) went as intended with 0.6, one off with 0.2 each; the agent cannot see which
    b = b.progress(robot, g("move", (-1, 0)))
    assert weights(b) == {"Loc(2)": F(3, 5), "Loc(1)": F(1, 5), "Loc(3)": F(1, 5)}
    # sonar(3): 3/5 * 1/10 for Loc(2), 1/5 * 8/10 for Loc(3), 0 for Loc(1): the paper-style 3/11
    b = b.progress(robot, g("sonar", (3,)))
    assert weights(b) == {"Loc(3)": F(8, 11), "Loc(2)": F(3, 11)}
    assert {", ".join(w.atom_list()) for w in b.support} == {"Loc(2)", "Loc(3)"}


def test_robot_nature_and_effects(robot: Model) -> None:
    w = robot.initial_belief()[0][0]
    move = robot.theory.actions["move"]
    nat = {str(g): p for g, p in robot.nature(move, (1,), w)}
    assert nat == {"move(1,0)": F(1, 5), "move(1,1)": F(3, 5), "move(1,2)": F(1, 5)}
    assert robot.do(robot.ground_named("move", (1, 2)), w).atom_list() == ["Loc(5)"]
    # sensing does not move the robot (the corrected axiom)
    assert robot.do(robot.ground_named("sonar", (7,)), w).atom_list() == ["Loc(3)"]
    # move(2) is not possible, so the agent's move(2) has no instance at all
    assert robot.nature(move, (2,), w) == ()
    oi = robot.oi_class(robot.ground_named("move", (-1, 0)))
    assert sorted(str(a) for a in oi) == [f"move(-1,{y})" for y in (-1, -2, 0, 1, 2)]


def test_three_way_sonar_posterior() -> None:
    m = Model(Loader().theory(TEXTBOOK / "sonar3.bat"))
    b = Belief.initial(m, exact=True)
    assert weights(b) == {"Dist(1)": F(1, 3), "Dist(2)": F(1, 3), "Dist(3)": F(1, 3)}
    after2 = b.progress(m, m.ground_named("sense", (2,)))
    assert weights(after2) == {"Dist(2)": F(4, 5), "Dist(1)": F(1, 10), "Dist(3)": F(1, 10)}
    after0 = b.progress(m, m.ground_named("sense", (0,)))
    assert weights(after0) == {"Dist(1)": F(1)}
    after1 = b.progress(m, m.ground_named("sense", (1,)))  # 0.8 for d=1, 0.1 for d=2, 0 for d=3
    assert weights(after1) == {"Dist(1)": F(8, 9), "Dist(2)": F(1, 9)}


def test_know_is_decided_from_the_support_not_the_weights() -> None:
    """Four hundred readings of 2 push the float weight of Dist(1) below the smallest double; the
    agent must still not know Dist(2), since Dist(1) stays possible."""
    loader = Loader()
    prog = loader.program(TEXTBOOK / "sonar3.golog")
    m = Model(prog.theory)
    b = Belief.initial(m, exact=False)
    a = m.ground_named("sense", (2,))
    for _ in range(400):
        b = b.progress(m, a)
    w1 = next(w for w in b.support if w.atom_list() == ["Dist(1)"])
    assert b.weights is not None and b.weights[w1] == 0.0  # underflowed
    assert len(b.support) == 3
    know = cast(Any, prog.main).parts[1].cond.arg.parts[1]  # Know(Dist(2)) in  ¬(Know(Dist(1)) ∨ Know(Dist(2)) ∨ ...)
    assert View(m, b).holds(know, {}) is False


def test_noisy_toggle_exactly() -> None:
    prog = Loader().program(TEXTBOOK / "toggle.golog")
    an = analyse(explore(Engine(prog, exact=True)))
    assert an.representation == "support"
    assert an.termination == 1 and an.stuck == 0
    assert an.expected_actions == F(29, 9)  # 1 + 2 * (1/0.9)
    for k in range(1, 6):  # P(k rounds) = 0.1^(k-1) * 0.9, 1 + 2k actions
        assert an.length_distribution[1 + 2 * k] == F(1, 10) ** (k - 1) * F(9, 10)
    assert [str(a) for a in an.traces[0].trace] == ["look(off)", "flip(yes)", "look(on)"]
    assert an.traces[0].probability == F(9, 10)


def test_robot_program_exact_and_float_agree() -> None:
    prog = Loader().program(ROBOT / "robot.golog")
    exact = analyse(explore(Engine(prog, exact=True)), top=3)
    flt = analyse(explore(Engine(prog, exact=False)), top=3)
    assert exact.termination == 1 and exact.stuck == 0
    assert exact.expected_actions == F(84551781961, 4723367936)
    assert abs(float(num(exact.expected_actions)) - num(flt.expected_actions)) < 1e-9
    for n, p in flt.length_distribution.items():
        assert abs(float(exact.length_distribution[n]) - p) < 1e-12
    # equally likely traces may come in another order: compare the probabilities, and the most likely
    assert [float(t.probability) for t in exact.traces] == pytest.approx([t.probability for t in flt.traces])
    assert exact.traces[0].trace == flt.traces[0].trace


def test_support_abstraction_agrees_with_exact_beliefs() -> None:
    """Where both apply, the support chain and the chain of weighted beliefs give the same numbers:
    the belief chain is infinite here, so it is cut at a depth, and must agree within the mass it
    leaves unexplored."""
    prog = Loader().program(ROBOT / "robot.golog")
    sup = analyse(explore(Engine(prog, representation="support")))
    depth = 13
    bel = analyse(explore(Engine(prog, representation="beliefs"), max_actions=depth), max_length=depth + 2)
    assert bel.representation == "beliefs" and bel.bound_hit == f"--max-actions {depth}"
    gap = num(bel.unexplored)  # runs that reach the depth and would act again
    assert 0 < gap <= 1 - sum(p for n, p in sup.length_distribution.items() if n <= depth) + 1e-12
    assert num(bel.termination) <= num(sup.termination) <= num(bel.termination) + gap + 1e-12
    for n in range(0, depth + 1):
        assert abs(float(sup.length_distribution.get(n, 0)) - float(bel.length_distribution.get(n, 0))) < 1e-12
    toggle = Loader().program(TEXTBOOK / "toggle.golog")
    a = analyse(explore(Engine(toggle, exact=True, representation="support")))
    b = analyse(explore(Engine(toggle, exact=True, representation="beliefs")))
    assert (a.termination, a.expected_actions) == (b.termination, b.expected_actions)


def test_sampled_frequencies_agree_with_exact_probabilities() -> None:
    prog = Loader().program(ROBOT / "robot.golog")
    engine = Engine(prog)
    an = analyse(explore(engine))
    rng = random.Random(20261212)
    n = 3000
    lengths = [len(sample_run(engine, rng, keep_beliefs=False).steps) for _ in range(n)]
    mean = sum(lengths) / n
    expected = num(an.expected_actions)
    var = sum((x - expected) ** 2 for x in lengths) / n
    assert abs(mean - expected) < 5 * (var / n) ** 0.5
    for length, p in an.length_distribution.items():
        if p > 0.05:
            freq = lengths.count(length) / n
            assert abs(freq - p) < 5 * (p * (1 - p) / n) ** 0.5, length


def test_refined_program_statistics_add_up() -> None:
    prog = Loader().program(ROBOT / "goto.golog")
    an = analyse(explore(Engine(prog, exact=True)))
    assert [(list(map(str, t)), p, how) for t, p, how in an.hl_traces] == [
        (["goto(near)", "goto(far)"], 1, "terminated")
    ]
    stats = {h.action: h for h in an.hl_stats}
    assert set(stats) == {"goto(near)", "goto(far)"}
    assert all(h.executions == 1 for h in stats.values())
    assert num(stats["goto(near)"].expected_actions) + num(stats["goto(far)"].expected_actions) == an.expected_actions
    # goto(near) from 3 metres: sonar, then one move and a reading at least
    assert min(stats["goto(near)"].distribution) == 3


def test_a_stuck_run_and_its_probability(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(
        "sort Door = {open, shut};\nfluent D(Door);\naction push(nature r: Door);\naction go;\n"
        "[a] D(x) <-> exists r (a = push(r) & x = r) | ~exists r (a = push(r)) & D(x);\n"
        "Poss(a) <-> exists r (a = push(r)) | a = go & D(open);\n"
        "l(a, u) <-> a = push(open) & u = .25 | a = push(shut) & u = .75 | a = go & u = 1;\n"
        "oi(a, a') <-> a = a';\ninitially D(shut);\n"
    )
    (tmp_path / "t.golog").write_text('theory "t.bat";\npush(); go()\n')
    prog = Loader().program(tmp_path / "t.golog")
    an = analyse(explore(Engine(prog, exact=True)))
    assert an.termination == F(1, 4) and an.stuck == F(3, 4)
    assert an.expected_actions == F(1) + F(1, 4)  # push always, go only when open
    assert {t.status for t in an.traces} == {"terminated", "stuck"}


def test_likelihoods_that_do_not_sum_to_one_name_action_and_world(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(
        "sort R = 0..1;\nfluent F;\naction sense(nature r: R);\n[a] F <-> F;\n"
        "l(sense(r)) = if r = 0 then .5 else .4;\ninitially F;\n"
    )
    (tmp_path / "t.golog").write_text('theory "t.bat";\nsense()\n')
    engine = Engine(Loader().program(tmp_path / "t.golog"))
    with pytest.raises(ModelError) as exc:
        sample_run(engine, random.Random(1))
    d = exc.value.diagnostics[0]
    assert d.code == "E715" and "sense()" in d.message and "{F}" in d.message and "sum to 0.9" in d.message


def test_a_value_leaving_its_sort_names_the_step(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(
        "sort N = 0..2;\nfluent C(N);\naction inc;\n"
        "[a] C(x) <-> exists y (a = inc & C(y) & x = y + 1) | ~(a = inc) & C(x);\ninitially C(0);\n"
    )
    (tmp_path / "t.golog").write_text('theory "t.bat";\ninc(); inc(); inc()\n')
    engine = Engine(Loader().program(tmp_path / "t.golog"))
    with pytest.raises(ModelError) as exc:
        sample_run(engine, random.Random(1))
    d = exc.value.diagnostics[0]
    assert d.code == "E713" and "C(3)" in d.message and "N (0..2)" in d.message
    assert any("step 2" in c for c in d.context)


def test_an_observation_the_belief_cannot_explain_is_an_error_with_its_step() -> None:
    prog = Loader().program(ROBOT / "robot.golog")
    engine = Engine(prog)
    w = engine.parse_world("Loc(9)")  # not a world the agent considers possible
    with pytest.raises(ModelError) as exc:
        sample_run(engine, random.Random(1), world=w)
    d = exc.value.diagnostics[0]
    assert d.code == "E720" and any("step 0" in c for c in d.context)


def test_choices_give_minimum_and_maximum(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(
        "sort C = {h, t};\nfluent Won;\naction coin(nature c: C);\naction stop;\n"
        "[a] Won <-> a = coin(h) | Won & ~exists c (a = coin(c));\n"
        "l(a, u) <-> exists c (a = coin(c)) & u = .5 | a = stop & u = 1;\ninitially ~Won;\n"
    )
    # the agent may toss once or twice; tossing is pointless after a win, but allowed
    (tmp_path / "t.golog").write_text('theory "t.bat";\ncoin(); (coin() | stop()); ?(Know(Won))\n')
    an = analyse(explore(Engine(Loader().program(tmp_path / "t.golog"), exact=True)))
    assert an.has_choices
    # best: stop after heads, toss again after tails (1/2 + 1/4); worst: the opposite (1/4)
    assert (an.termination.min, an.termination.max) == (F(1, 4), F(3, 4))  # type: ignore[union-attr]
    assert (an.expected_actions.min, an.expected_actions.max) == (2, 2)  # type: ignore[union-attr]


def test_functional_fluent_beliefs_match_the_relational_robot() -> None:
    rel = Model(Loader().theory(ROBOT / "robot.bat"))
    fun = Model(Loader().theory(TEXTBOOK / "loc.bat"))
    trace = [("sonar", (3,)), ("move", (-1, 0)), ("sonar", (3,)), ("move", (-1, -1)), ("sonar", (2,))]
    b1, b2 = Belief.initial(rel, exact=True), Belief.initial(fun, exact=True)
    for name, args in trace:
        b1 = b1.progress(rel, rel.ground_named(name, args))
        b2 = b2.progress(fun, fun.ground_named(name, args))
        assert {w.atom_list()[0][4:-1]: p for w, p in b1.rows()} == {w.atom_list()[0][4:]: p for w, p in b2.rows()}
    assert fun.initial_belief()[0][0].atom_list() == ["loc=3"]


def test_expected_value_and_degree_of_belief_conditions() -> None:
    prog = Loader().program(TEXTBOOK / "loc.golog")
    engine = Engine(prog, exact=True)
    assert engine.rep.name == "beliefs"  # E(...) and B(...) < 0.95 need the weights
    run = sample_run(engine, random.Random(4))
    assert run.status == "terminated"
    last = run.steps[-1].belief
    e = sum(num(p) * int(w.atom_list()[0][4:]) for w, p in last.rows())
    beyond = sum(num(p) for w, p in last.rows() if int(w.atom_list()[0][4:]) > 5)
    assert e >= 6 and beyond >= F(95, 100)
