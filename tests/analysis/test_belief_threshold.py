"""Programs whose beliefs never repeat (the noisy gripper's retry loop): best-first exploration with
a stopping rule and proven bounds, outcome queries, the misread probability, explanations that judge
noise against the actual world, and the numbers of domains/gripper/README.md derived by hand."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl import api
from dsctl.analysis.chain import explore
from dsctl.analysis.frontier import BestFirst, BreadthFirst
from dsctl.analysis.queries import parse_query
from dsctl.analysis.statistics import analyse
from dsctl.cli import main
from dsctl.numbers import Rational
from tests.conftest import ROOT

GRIP = ROOT / "domains" / "gripper"


def cli(*args: str) -> tuple[int, str]:
    r = CliRunner().invoke(main, list(args))
    return r.exit_code, r.output


def cli_json(*args: str) -> dict:
    code, out = cli(*args, "--json")
    assert code == 0, out
    return json.loads(out)


# ---------------------------------------------------------------- the numbers derived by hand


def hand_expected_actions() -> Fraction:
    """The retry program stops at the first 'yes' (any yes lifts the belief over 0.95; see the
    README). Per round (grasp, sense) from an empty gripper: a 'yes' ends it with .8*.9 + .2*.1, a
    'no' leaves it holding (.8*.1) or empty (.2*.9); from a holding gripper a 'no' comes with .1."""
    e_holding = 1 / (1 - Fraction(1, 10))  # rounds until the first yes: 10/9
    e_empty = (1 + Fraction(8, 100) * e_holding) / (1 - Fraction(18, 100))
    return 2 * e_empty


def test_hand_derivation_gives_the_readme_number() -> None:
    assert hand_expected_actions() == Fraction(980, 369)


def test_belief_after_a_grasp_and_a_positive_reading_is_36_over_37() -> None:
    prog = api.load_program(GRIP / "retry.golog")
    model = api.Model(prog.theory)
    b = api.Belief.initial(model, exact=True)
    b = b.progress(model, model.ground_named("grasp", ("ok",)))  # the agent sees only 'a grasp'
    assert {tuple(w.atom_list()): p for w, p in b.rows()} == {("Holding",): Fraction(4, 5), (): Fraction(1, 5)}
    b = b.progress(model, model.ground_named("sense", ("yes",)))
    holding = next(p for w, p in b.rows() if w.atom_list() == ["Holding"])
    assert holding == Fraction(36, 37)
    # after a 'no' the belief falls to 4/13; a second grasp and 'yes' give 56/57
    b = api.Belief.initial(model, exact=True)
    for a in (("grasp", ("ok",)), ("sense", ("no",))):
        b = b.progress(model, model.ground_named(*a))
    assert next(p for w, p in b.rows() if w.atom_list() == ["Holding"]) == Fraction(4, 13)
    for a in (("grasp", ("slip",)), ("sense", ("yes",))):
        b = b.progress(model, model.ground_named(*a))
    assert next(p for w, p in b.rows() if w.atom_list() == ["Holding"]) == Fraction(56, 57)


# ---------------------------------------------------------------- bounds, exact and float


@pytest.mark.parametrize("exact", [True, False])
def test_the_retry_program_answers_with_proven_bounds_around_the_exact_values(exact: bool) -> None:
    flags = ["--exact"] if exact else []
    d = cli_json("run", str(GRIP / "retry.golog"), "--enumerate", *flags, "--query", "Holding")
    num = Fraction if exact else float
    u = num(d["unexplored_probability"])
    assert d["bound"] == "--epsilon 1e-10" and 0 < u < 1e-10
    assert d["expected_actions"] is None  # not closed: only the lower bound is proven
    low = num(d["expected_actions_at_least"])
    assert low <= Fraction(980, 369) + (0 if exact else Fraction(1, 10**12))
    assert Fraction(980, 369) - Fraction(low) < Fraction(1, 10**12)  # the bound is tight
    t = num(d["termination_probability"])
    assert t <= 1 <= num(d["termination_probability_at_most"])
    assert 1 - t <= u * (1 + 1e-9)
    (q,) = d["queries"]
    assert q["about"] == "world"
    assert num(q["probability"]) <= Fraction(40, 41) + (0 if exact else Fraction(1, 10**12))
    assert Fraction(40, 41) <= Fraction(num(q["probability_at_most"])) + (0 if exact else Fraction(1, 10**12))
    assert d["states"] < 1000  # the gripper answers quickly: few states to the stopping rule


def test_a_smaller_epsilon_explores_more_and_tightens_the_bounds() -> None:
    prog = api.load_program(GRIP / "retry.golog")
    results = []
    for eps in (1e-3, 1e-6, 1e-12):
        chain = explore(api.Engine(prog, exact=True), order=BestFirst(eps))
        an = analyse(chain, top=0)
        assert isinstance(an.unexplored, Rational) and an.unexplored < eps
        results.append(an)
    lows = [an.expected_at_least for an in results]
    assert all(isinstance(x, Rational) for x in lows)
    exact_lows = [x for x in lows if isinstance(x, Rational)]
    assert exact_lows == sorted(exact_lows) and all(x <= Fraction(980, 369) for x in exact_lows)
    assert [an.states for an in results] == sorted(an.states for an in results)


def test_closed_chains_give_the_same_numbers_best_first_and_breadth_first() -> None:
    # the paper's robot and the other closed chains: the stopping rule never cuts them short
    for path in ("robot/robot.golog", "robot/goto.golog", "textbook/toggle.golog", "delivery/deliver.golog"):
        prog = api.load_program(ROOT / "domains" / path)
        a = analyse(explore(api.Engine(prog), order=BreadthFirst()), top=3)
        b = analyse(explore(api.Engine(prog), order=BestFirst(1e-10)), top=3)
        assert not a.bound_hit and not b.bound_hit, path
        assert a.states == b.states
        assert a.termination == pytest.approx(b.termination, abs=1e-12)
        assert a.expected_actions == pytest.approx(b.expected_actions, rel=1e-12)
        assert b.expected_at_least == b.expected_actions
        assert [t.trace for t in a.traces] == [t.trace for t in b.traces]  # ties cut the same way
    prog = api.load_program(ROOT / "domains" / "robot" / "robot.golog")
    assert round(analyse(explore(api.Engine(prog), order=BestFirst(1e-10))).expected_actions, 4) == 17.9007  # type: ignore[arg-type]


def test_the_bound_from_a_cut_off_breadth_first_chain_contains_the_best_first_one() -> None:
    # two different explorations of the same infinite chain: both intervals hold the exact values
    prog = api.load_program(GRIP / "retry.golog")
    bfs = analyse(explore(api.Engine(prog, exact=True), max_states=60), top=0)
    assert bfs.bound_hit == "--max-states 60"
    assert isinstance(bfs.termination, Rational) and isinstance(bfs.unexplored, Rational)
    lo, hi = bfs.termination, bfs.termination + bfs.unexplored
    assert lo <= 1 <= hi
    assert isinstance(bfs.expected_at_least, Rational) and bfs.expected_at_least <= Fraction(980, 369)


def test_choices_in_the_loop_give_intervals_over_the_strategies(tmp_path: Path) -> None:
    # a choice in the loop: the agent may also drop the object and start again
    (tmp_path / "choose.golog").write_text(
        f'theory "{GRIP / "gripper.bat"}";\n'
        "grasp(); sense();\n"
        "while B(Holding) < 0.95 do (grasp(); sense() | drop(); grasp(); sense()) done\n",
        encoding="utf-8",
    )
    d = cli_json("run", str(tmp_path / "choose.golog"), "--enumerate", "--exact")
    t = d["termination_probability"]
    assert isinstance(t, dict)
    assert Fraction(t["min"]) > Fraction(1, 2)  # not 'at least 0, at most 1'
    assert Fraction(d["termination_probability_at_most"]) == 1
    low = d["expected_actions_at_least"]
    assert Fraction(low["min"]) <= Fraction(low["max"])


# ---------------------------------------------------------------- queries and the misread probability


def test_queries_about_the_world_and_the_belief() -> None:
    d = cli_json(
        "run",
        str(GRIP / "retry.golog"),
        "--enumerate",
        "--exact",
        "--query",
        "Holding",
        "--query",
        "B(Holding) >= 0.95",
        "--query",
        "Know(Holding)",
        "--query",
        "¬Holding",
    )
    qs = {q["query"]: q for q in d["queries"]}
    u = Fraction(d["unexplored_probability"])
    for text, exact in (("Holding", Fraction(40, 41)), ("B(Holding) >= 0.95", 1), ("Know(Holding)", 0)):
        lo, hi = Fraction(qs[text]["probability"]), Fraction(qs[text]["probability_at_most"])
        assert lo <= exact <= hi and hi - lo <= u, text
    assert qs["B(Holding) >= 0.95"]["about"] == "belief"
    # the run ends holding or not: the two add up to the termination probability
    both = Fraction(qs["Holding"]["probability"]) + Fraction(qs["¬Holding"]["probability"])
    assert both == Fraction(d["termination_probability"])


def test_query_errors() -> None:
    code, out = cli("run", str(GRIP / "retry.golog"), "--query", "Holding")
    assert code == 2 and "--enumerate" in out
    code, out = cli("run", str(GRIP / "retry.golog"), "--enumerate", "--query", "Holdin")
    assert code == 2 and "Holding" in out  # the nearest name
    th = api.load_program(GRIP / "retry.golog").theory
    with pytest.raises(api.InputError, match="mixes"):
        parse_query("Holding ∧ B(Holding) > 0.5", th)


def test_misread_probability_of_the_high_level_program() -> None:
    d = cli_json("run", str(GRIP / "pick.golog"), "--enumerate", "--exact")
    lo, hi = Fraction(d["misread_probability"]), Fraction(d["misread_probability_at_most"])
    # z_h says Holding after pick(); it misreads exactly when the run ends with an empty gripper
    assert lo <= Fraction(1, 41) <= hi
    assert hi - lo <= Fraction(d["unexplored_probability"])
    # a second engine: verify-mapping's abstraction error of pick() from the initial pair is the same event
    code, out = cli("verify-mapping", str(GRIP / "pick.map"), "--threshold", "0.95", "--max-pairs", "50", "--json")
    v = json.loads(out)
    (pick,) = [a for a in v["actions"] if a["action"] == "pick()"]
    f = cli_json("run", str(GRIP / "pick.golog"), "--enumerate")
    assert f["misread_probability"] <= pick["error"] + 1e-12 <= f["misread_probability_at_most"] + 2e-12
    robot = cli_json("run", str(ROOT / "domains" / "robot" / "goto.golog"), "--enumerate")
    assert robot["misread_probability"] == 0  # Know-based refinements never misread


# ---------------------------------------------------------------- progress and Ctrl-C


def test_ctrl_c_gives_the_partial_result_and_exit_130(monkeypatch: pytest.MonkeyPatch) -> None:
    calls = [0]
    real = BestFirst.pop

    def pop(self: BestFirst) -> int | None:
        calls[0] += 1
        if calls[0] > 20:
            raise KeyboardInterrupt
        return real(self)

    monkeypatch.setattr(BestFirst, "pop", pop)
    code, out = cli("run", str(GRIP / "retry.golog"), "--enumerate", "--exact")
    assert code == 130
    assert "partial result (interrupted)" in out and "at least" in out
    assert "[bold" not in out and "[/]" not in out  # styled, never printed as markup text
    calls[0] = 0
    r = CliRunner().invoke(main, ["run", str(GRIP / "retry.golog"), "--enumerate", "--json"])
    assert r.exit_code == 130
    d = json.loads(r.output)
    assert d["partial"] is True and d["bound"] == "interrupted" and d["unexplored_probability"] > 0


def test_progress_reports_states_depth_and_unexplored_probability() -> None:
    seen: list[tuple[int, int, float]] = []
    prog = api.load_program(ROOT / "domains" / "textbook" / "loc.golog")
    explore(api.Engine(prog), max_states=1500, progress=lambda n, d, u: seen.append((n, d, u)), order=BestFirst(1e-9))
    assert seen and all(n > 0 and d > 0 and 0 <= u <= 1 for n, d, u in seen)
    assert [n for n, _, _ in seen] == sorted(n for n, _, _ in seen)


# ---------------------------------------------------------------- explain against the actual world


def test_explain_flags_the_false_positive_and_the_misread() -> None:
    d = cli_json(
        "explain", "trace", str(GRIP / "z_false_positive.trace"), "--program", str(GRIP / "pick.golog"), "--exact"
    )
    assert d["status"] == "complete" and d["actual_world_known"] is True
    noise = [st["noise"] for st in d["steps"]]
    assert noise[0].startswith("went off (in the actual world")  # a slip, though the agent cannot see it
    assert noise[1].startswith("unlikely in the actual world")  # the false positive
    (seg,) = d["segments"]
    assert seg["belief"] == {"Holding": "36/37"} and seg["actual_agrees"] is False
    (m,) = d["misread"]
    assert m["atom"] == "Holding" and m["z_h"] is True and m["actual"] is False and m["step"] == 1
    assert m["belief"] == "36/37" and m["cause_step"] == 1 and "false positive" in m["cause"]
    code, out = cli(
        "--width",
        "120",
        "explain",
        "trace",
        str(GRIP / "z_false_positive.trace"),
        "--program",
        str(GRIP / "pick.golog"),
    )
    flat = " ".join(out.split())
    assert (
        "misread: z_h reads Holding after step 1 (at the end of pick()), believed 0.973, but actually ¬Holding" in flat
    )
    assert "the reading at step 1 (sense(yes)) was a false positive" in flat


def test_explain_of_a_true_reading_has_no_misread_and_marks_the_false_negative_as_noise() -> None:
    d = cli_json("explain", "trace", str(GRIP / "z_retry.trace"), "--program", str(GRIP / "pick.golog"), "--exact")
    assert d["misread"] == [] and d["segments"][0]["actual_agrees"] is True
    assert d["segments"][0]["belief"] == {"Holding": "56/57"}
    assert [st["noise"] is not None for st in d["steps"]] == [False, True, False, False]
    d = cli_json("explain", "trace", str(GRIP / "z_held.trace"), "--program", str(GRIP / "pick.golog"))
    assert d["misread"] == [] and all(st["noise"] is None for st in d["steps"])


def test_explain_says_when_the_trace_does_not_determine_the_actual_world() -> None:
    d = cli_json("explain", "trace", "sense(2), sense(3)", "--program", str(ROOT / "domains/textbook/sonar3.golog"))
    assert d["actual_world_known"] is False
    assert any("does not determine the actual world" in n for n in d["notes"])


# ---------------------------------------------------------------- check: initial weights


def test_check_warns_when_initial_weights_do_not_sum_to_one(tmp_path: Path) -> None:
    bat = tmp_path / "w.bat"
    bat.write_text(
        "fluent Holding;\naction drop();\n[a] Holding <-> Holding & a != drop();\nPoss(a) <-> true;\n"
        "l(a, u) <-> u = 1;\ninitially {0.7: Holding, 0.4: ~Holding};\n",
        encoding="utf-8",
    )
    diags = api.check(bat)
    (w,) = [d for d in diags if d.code == "W310"]
    assert not w.is_error and "sum to 1.1, not 1" in w.message
    assert "0.7 as 7/11, 0.4 as 4/11" in w.notes[0]
    code, out = cli("check", str(bat))
    assert code == 0 and "W310" in out
    bat.write_text(bat.read_text(encoding="utf-8").replace("0.4", "0.3"), encoding="utf-8")
    assert not [d for d in api.check(bat) if d.code == "W310"]
    # uniform alternatives carry no written weights: no warning
    assert not [d for d in api.check(ROOT / "domains" / "textbook" / "sonar3.bat") if d.code == "W310"]
