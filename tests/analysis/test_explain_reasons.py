"""An explanation's reasons are data: the conditions decided with their degrees of belief and the
worlds where they fail (with weights), what the program would do instead, the likelihoods, the
noise and the cause of a misreading, each checked against an independent computation on the
robot's and the gripper's beliefs, and phrased as the terminal and JSON say them."""

from __future__ import annotations

import re
from fractions import Fraction

from dsctl import api
from dsctl.analysis.explain import Alternative, KnowCheck, Likelihood, WorldWeight
from dsctl.output import explain_text as T
from dsctl.semantics.world import World
from tests.conftest import DOMAINS, ROBOT, dsctl, dsctl_json

GRIP = DOMAINS / "gripper"


def loc(w: World) -> int:
    """The robot's distance to the wall in a world of the robot's theory: its one true Loc atom."""
    (atom,) = w.atom_list()
    m = re.fullmatch(r"Loc\((-?\d+)\)", atom)
    assert m is not None, atom
    return int(m.group(1))


def robot(trace: str) -> api.Explanation:
    return api.explain(trace, api.load_program(ROBOT / "robot.golog", loader=api.Loader()), exact=True)


def test_a_step_the_program_does_not_allow_keeps_the_condition_its_belief_and_the_worlds() -> None:
    ex = robot("sonar(3), sonar(3)")
    f = ex.failure
    assert f is not None and (f.index, f.kind, str(f.action)) == (1, "program", "sonar(3)")
    # after reading 3 the robot is sure it is at 3: the loop goes on, so it moves towards the wall
    assert f.instead == [Alternative("action", "move", (-1,))]
    (d,) = f.decisions
    assert (d.condition, d.value) == ("¬Know(∃x (Loc(x) ∧ x ≤ 2))", True)
    (k,) = d.knows
    b = ex.steps[0].belief
    assert b.weights is not None
    near = [w for w in b.worlds() if loc(w) <= 2]  # by hand: where ∃x (Loc(x) ∧ x ≤ 2) holds
    assert k == KnowCheck(
        "∃x (Loc(x) ∧ x ≤ 2)",
        False,
        sum((b.weights[w] for w in near), Fraction(0)),
        tuple(WorldWeight(w, b.weights[w]) for w in b.worlds() if loc(w) > 2),
    )
    assert T.reason(f) == "the program does not allow sonar(3) here: it would do move(-1)"
    assert T.details(f) == ["¬Know(∃x (Loc(x) ∧ x ≤ 2)) is true: Know(∃x (Loc(x) ∧ x ≤ 2)) fails (B = 0): it is false in Loc(3) (1)"]  # fmt: skip


def test_an_incomplete_trace_keeps_what_comes_next_and_why_with_weights_that_add_up() -> None:
    ex = robot(str(ROBOT / "z_l-as-printed.trace"))
    assert ex.status == "incomplete" and ex.failure is None
    assert ex.next_steps == [Alternative("action", "move", (1,))]
    (d,) = ex.why
    (k,) = d.knows
    b = ex.steps[-1].belief
    assert b.weights is not None and not k.holds
    # the worlds where the robot is not yet more than 5 away, with the belief's own weights, and
    # B(phi) is exactly what is left
    assert [x.world for x in k.false_in] == [w for w in b.worlds() if loc(w) <= 5]
    assert all(x.weight == b.weights[x.world] for x in k.false_in)
    assert k.belief is not None and k.belief + sum(x.weight or 0 for x in k.false_in) == 1
    assert k.belief == sum((p for w, p in b.weights.items() if loc(w) > 5), Fraction(0))
    assert T.alternatives(ex.next_steps) == ["move(1)"]
    assert T.decision(d).startswith("¬Know(∃x (Loc(x) ∧ x > 5)) is true: Know(∃x (Loc(x) ∧ x > 5)) fails (B = ")


def test_a_likelihood_failure_keeps_the_worlds_where_the_trace_can_have_happened() -> None:
    ex = robot("sonar(3), move(-1,-1), sonar(0)")
    f = ex.failure
    assert f is not None and (f.index, f.kind) == (2, "likelihood")
    where = ex.steps[-1].worlds
    assert where is not None and f.where == sorted(where.support, key=lambda w: w.sort_key())
    assert [loc(w) for w in f.where] == [2]
    assert f.likelihoods == [Likelihood(f.where[0], True, Fraction(0))]
    assert not f.agent_too and f.considered == []
    assert T.details(f) == ["in Loc(2): l(sonar(0)) = 0"]


def test_an_empty_belief_keeps_the_worlds_the_agent_considered_possible() -> None:
    ex = robot("sonar(7)")
    f = ex.failure
    assert f is not None and (f.index, f.kind) == (0, "belief")
    b0 = ex.initial_belief
    assert b0.weights is not None
    assert f.considered == [WorldWeight(w, b0.weights[w]) for w in b0.worlds()[:6]]
    assert T.details(f) == ["the agent considered possible: Loc(3) (1)"]


def test_a_decision_keeps_the_degree_of_belief_it_compares() -> None:
    ex = api.explain("grasp(ok), sense(no)", api.load_program(GRIP / "retry.golog", loader=api.Loader()), exact=True)
    assert ex.status == "incomplete"
    d = next(d for d in ex.why if d.degrees)
    assert d.value is True and d.knows == ()
    (g,) = d.degrees
    # by hand: B(Holding) = .8·.1 / (.8·.1 + .2·.9) = 4/13 after a grasp and a negative reading
    assert (g.kind, g.formula, g.value) == ("B", "Holding", Fraction(4, 13))
    assert T.decision(d) == "B(Holding) < 0.95 is true: B(Holding) = 4/13"


def test_noise_keeps_the_world_and_nature_s_choices_there() -> None:
    prog = api.load_program(ROBOT / "robot.golog", loader=api.Loader())
    ex = api.explain(str(ROBOT / "z_l.trace"), prog, exact=True)
    model = api.Model(prog.theory)
    actual = ex.initial_belief.support
    noisy = 0
    for st in ex.steps:
        (w,) = actual  # the trace determines the actual world at every step
        act = prog.theory.actions[st.action.name]
        nat = dict(model.nature(act, model.agent_args(st.action), w))
        best = max(nat.values())
        if nat[st.action] == best:
            assert st.noise is None
        else:
            n = st.noise
            assert n is not None and n.actual and n.world == w
            assert n.likeliest_probability == best == nat[n.likeliest] and n.probability == nat[st.action]
            assert n.kind == ("unlikely" if st.action.name == "sonar" else "went off")
            noisy += 1
        assert st.worlds is not None
        actual = st.worlds.support
    assert noisy == 6
    first = next(st.noise for st in ex.steps if st.noise is not None)
    assert T.noise(first) == "went off (in the actual world Loc(3): move(-1, -1): 3/5, this one: 1/5)"


def test_a_misreading_keeps_its_cause() -> None:
    ex = api.explain(
        str(GRIP / "z_false_positive.trace"), api.load_program(GRIP / "pick.golog", loader=api.Loader()), exact=True
    )
    (m,) = ex.misread
    assert (m.atom, m.z_h, m.cause, m.cause_step) == ("Holding", True, "false positive", 1)
    assert m.cause_action == ex.steps[1].action
    noise = ex.steps[1].noise
    assert noise is not None and noise.kind == "unlikely"
    assert T.cause(m) == "the reading at step 1 (sense(yes)) was a false positive"


def test_the_json_has_the_words_and_the_structure_beside_them() -> None:
    code, ex = dsctl_json("explain", "trace", "sonar(3), move(-1,-1), sonar(0)", "--program", ROBOT / "robot.golog")
    f = ex["failure"]
    assert code == 1 and f["reason"].startswith("sonar(0) has likelihood 0 in every world where the trace so far")
    assert f["message"] == f["reason"]
    assert f["details"] == ["in Loc(2): l(sonar(0)) = 0"]
    assert (f["action"], f["where"], f["agent_too"]) == ("sonar(0)", [["Loc(2)"]], False)
    assert f["likelihoods"] == [{"world": ["Loc(2)"], "possible": True, "likelihood": 0}]
    _, ex = dsctl_json("explain", "trace", "sonar(3), sonar(3)", "--program", ROBOT / "robot.golog", "--exact")
    f = ex["failure"]
    assert f["instead"] == [{"kind": "action", "action": "move(-1)", "blocked": []}]
    (d,) = f["decisions"]
    assert d["condition"] == "¬Know(∃x (Loc(x) ∧ x ≤ 2))" and d["value"] is True
    assert d["know"] == [
        {
            "formula": "∃x (Loc(x) ∧ x ≤ 2)",
            "holds": False,
            "belief": "0",
            "false_in": [{"world": ["Loc(3)"], "probability": "1"}],
            "false_in_count": 1,
        }
    ]
    assert d["degrees"] == []
    _, ex = dsctl_json("explain", "trace", "grasp(ok), sense(no)", "--program", GRIP / "retry.golog", "--exact")
    assert ex["next"] == ["grasp()"] and ex["options"] == [{"kind": "action", "action": "grasp()", "blocked": []}]
    assert [d["degrees"] for d in ex["decisions"]] == [[{"kind": "B", "formula": "Holding", "value": "4/13"}]]
    assert ex["why"] == ["B(Holding) < 0.95 is true: B(Holding) = 4/13"]
    _, ex = dsctl_json("explain", "trace", GRIP / "z_false_positive.trace", "--program", GRIP / "pick.golog")
    noise = ex["steps"][1]["noise_reason"]
    assert noise["kind"] == "unlikely" and noise["actual"] is True and noise["likeliest"] == "sense(no)"
    assert ex["steps"][1]["noise"] == T.noise(api.explain(str(GRIP / "z_false_positive.trace"), api.load_program(GRIP / "pick.golog")).steps[1].noise)  # type: ignore[arg-type]  # fmt: skip
    assert ex["misread"][0]["cause_kind"] == "false positive"


def test_the_terminal_says_the_reasons_as_before() -> None:
    _, out = dsctl("explain", "trace", "sonar(3), sonar(3)", "--program", ROBOT / "robot.golog")
    assert "  the program does not allow sonar(3) here: it would do move(-1)\n" in out
    assert "  because ¬Know(∃x (Loc(x) ∧ x ≤ 2)) is true: Know(∃x (Loc(x) ∧ x ≤ 2)) fails (B = 0)" in out
