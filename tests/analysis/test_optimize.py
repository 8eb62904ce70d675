"""dsctl optimize (issue 22, item 3): rewrites that keep a program terminating surely and a mapping
sound and complete, measured in expected low-level actions; each answer is checked again here by
loading the file it wrote and analysing it independently (exact rationals for the corridor)."""

from __future__ import annotations

import math
import shutil
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from dsctl import api
from dsctl.analysis.optimize import Evaluator, file_rewrites, guard_formulas, optimize, terminates_surely
from dsctl.lang.printer import format_expr
from tests.conftest import DOMAINS, ROBOT, dsctl, dsctl_json

CORRIDOR = DOMAINS / "corridor"


def _copy(folder: Path, *files: Path) -> None:
    for f in files:
        shutil.copy(f, folder / f.name)


def test_goto_mapping_found_is_cheaper_and_verifies(tmp_path: Path) -> None:
    prog = api.load_program(ROBOT / "goto.golog")
    res = optimize(prog, spread=1, max_states=20_000)
    assert res.kind == "mapping" and res.improved
    assert abs(res.original.cost - 18.9007) < 1e-4
    assert res.best.cost <= 14.3
    # the mapping as written, loaded afresh next to the theories it names, verifies and costs as said
    _copy(tmp_path, ROBOT / "goto.bat", ROBOT / "robot.bat", ROBOT / "goto.golog")
    (tmp_path / "goto.map").write_text(res.best.text, encoding="utf-8")
    loader = api.Loader()
    v = api.verify_mapping(loader.mapping(tmp_path / "goto.map"))
    assert v.ok and not v.bounded
    an = api.analyse(api.Engine(loader.program(tmp_path / "goto.golog")))
    assert abs(float(an.expected_actions) - res.best.cost) < 1e-9  # type: ignore[arg-type]
    assert any("act without sonar()" in r for r in res.best.rewrites)


def test_corridor_saving_of_at_least_a_fifth(tmp_path: Path) -> None:
    out = tmp_path / "cheaper.golog"  # in another folder: its theory line names corridor.bat from there
    code, text = dsctl("optimize", CORRIDOR / "corridor.golog", "-o", out, "--no-bound")
    assert code == 0, text
    assert "best found:" in text and "fewer" in text
    original = api.analyse(api.Engine(api.load_program(CORRIDOR / "corridor.golog"), exact=True))
    best = api.analyse(api.Engine(api.Loader().program(out), exact=True))
    assert best.termination == 1 and best.stuck == 0  # exact rationals: terminates with probability 1
    assert best.expected_actions <= original.expected_actions * 4 / 5  # type: ignore[operator]
    assert not (tmp_path / "corridor.bat").exists()


def test_no_cheaper_program_exits_1(tmp_path: Path) -> None:
    # already blind where it can be: nothing to drop or move, and no loop ends with sensing
    (tmp_path / "c.bat").write_text((CORRIDOR / "corridor.bat").read_text(encoding="utf-8"), encoding="utf-8")
    (tmp_path / "p.golog").write_text('theory "c.bat";\nmove(1); move(1)\n', encoding="utf-8")
    code, res = dsctl_json("optimize", tmp_path / "p.golog", "--no-bound")
    assert code == 1
    assert res["improved"] is False and res["best"]["exact"] == res["original"]["exact"] == "2"


def test_json_says_what_the_text_says() -> None:
    code, res = dsctl_json("optimize", CORRIDOR / "corridor.golog", "--no-bound", "--max-candidates", "3")
    assert code == 0
    assert res["schema"] == 1 and res["kind"] == "program" and res["improved"] is True
    assert res["tried"] == 3 and res["stopped"] == "the candidate cap (3)"
    assert res["best"]["cost"] < res["original"]["cost"]
    code, text = dsctl("optimize", CORRIDOR / "corridor.golog", "--no-bound", "--max-candidates", "3")
    for sentence in res["summary"]:
        assert sentence in text


def test_sensing_forever_is_not_kept(tmp_path: Path) -> None:
    # a candidate that never acts again never terminates: the graph check refuses it
    (tmp_path / "c.bat").write_text((CORRIDOR / "corridor.bat").read_text(encoding="utf-8"), encoding="utf-8")
    (tmp_path / "p.golog").write_text(
        'theory "c.bat";\nwhile ¬Know(∃x (Loc(x) ∧ x ≥ 9)) do move(1); sense() done\n', encoding="utf-8"
    )
    ev = Evaluator(api.Loader().program(tmp_path / "p.golog"), 20_000, 1)
    try:
        from dsctl.lang.parse import parse_text

        text = f'theory "{tmp_path / "c.bat"}";\nwhile ¬Know(∃x (Loc(x) ∧ x ≥ 9)) do sense() done\n'
        cost, why, _ = ev.evaluate(parse_text(text, "golog").tree)  # type: ignore[arg-type]
    finally:
        ev.close()
    assert cost is None and why == "may not terminate"


def test_terminates_surely_is_the_graph_property() -> None:
    chain = api.explore(api.Engine(api.load_program(ROBOT / "robot.golog")))
    assert terminates_surely(chain)
    chain.trans[0] = [t for t in chain.trans[0]]  # unchanged: still true
    assert terminates_surely(chain)
    # cut every way to the end: no state reaches it
    for ts in chain.trans:
        for tr in ts:
            tr.outcomes[:] = [(t if t != chain.term else chain.stuck, p, a) for t, p, a in tr.outcomes]
    assert not terminates_surely(chain)


def test_rewrites_in_a_fixed_order() -> None:
    from dsctl.lang.parse import parse_file

    m = api.load_mapping(ROBOT / "goto.map")
    tree = parse_file(ROBOT / "goto.map").tree
    guards = guard_formulas(tree, m.low, spread=1)  # type: ignore[arg-type]
    shown = [format_expr(g) for g in guards]
    assert shown[:4] == ["∃x (Loc(x) ∧ x ≤ 2)", "∃x (Loc(x) ∧ x ≥ 2)", "∃x (Loc(x) ∧ x ≤ 5)", "∃x (Loc(x) ∧ x ≥ 5)"]
    assert len(shown) == 2 * len({1, 2, 3, 4, 5, 6})
    first = [w for _, w in file_rewrites(tree, {"sonar"}, guards)]  # type: ignore[arg-type]
    again = [w for _, w in file_rewrites(tree, {"sonar"}, guards)]  # type: ignore[arg-type]
    assert first == again
    assert first[:3] == [
        "goto: drop sonar()",
        "goto: move sonar() into the branch x = near only",
        "goto: move sonar() into the branch x = far only",
    ]


def test_lower_bound_from_storm() -> None:
    pytest.importorskip("stormpy.pomdp")
    from dsctl.analysis.pomdp import lower_bound

    prog = api.load_program(CORRIDOR / "corridor.golog")
    lb = lower_bound(prog, resolution=2)
    assert lb.value is not None and lb.target == "∃x (Loc(x) ∧ x ≥ 9)"
    # below what the optimised program costs, and above the 9 cells' worth of moves at 1.0 each... at least
    # the distance over the largest step (9 / 2)
    res = optimize(prog, max_states=20_000)
    assert 4.5 <= lb.value <= res.best.cost
    code, text = dsctl("optimize", CORRIDOR / "corridor.golog", "--resolution", "2")
    assert code == 0 and "of the best possible (lower bound" in text


def test_lower_bound_without_storm(monkeypatch: pytest.MonkeyPatch) -> None:
    from dsctl.analysis.pomdp import lower_bound

    monkeypatch.setitem(sys.modules, "stormpy", None)
    lb = lower_bound(api.load_program(CORRIDOR / "corridor.golog"))
    assert lb.value is None and "not installed" in lb.note
    code, text = dsctl("optimize", CORRIDOR / "corridor.golog", "--max-candidates", "2")
    assert code == 0 and "no lower bound: Storm's POMDP module (stormpy.pomdp) is not installed" in text


def test_interrupt_keeps_the_best_so_far() -> None:
    said: list[str] = []

    def progress(line: str) -> None:
        said.append(line)
        if line.startswith("round 1, candidate 2:"):
            raise KeyboardInterrupt

    res = optimize(api.load_program(CORRIDOR / "corridor.golog"), progress=progress)
    assert res.stopped == "an interrupt (Ctrl-C)"
    assert res.tried == 2 and len(res.best.rewrites) == 1 and "act without sense()" in res.best.rewrites[0]
    assert res.best.exact is not None and res.best.exact < res.original.exact  # type: ignore[operator]


def test_a_mapping_that_does_not_verify_is_no_start(tmp_path: Path) -> None:
    broken = (DOMAINS / "broken" / "robot-sonar-only.map").resolve()
    (tmp_path / "p.golog").write_text(f'mapping "{broken}";\ngoto(near)\n', encoding="utf-8")
    code, text = dsctl("optimize", tmp_path / "p.golog", "--no-bound")
    assert code == 2 and "error[E019]" in text, text


@pytest.mark.parametrize("exact", [False, True])
def test_cost_is_what_run_enumerate_reports(exact: bool) -> None:
    # the search's cost (the expected reward alone) against the whole analysis of run --enumerate
    prog = api.load_program(ROBOT / "goto.golog")
    ev = Evaluator(prog, 20_000, 1)
    try:
        cost, _, value = ev.evaluate(ev.tree, exact=exact)
    finally:
        ev.close()
    an = api.analyse(api.Engine(prog, exact=exact))
    if exact:
        assert value == an.expected_actions and cost == float(an.expected_actions)  # type: ignore[arg-type]
    else:  # the same chain, explored in another order: the same sum up to the last bits of a float
        assert math.isclose(value, an.expected_actions, rel_tol=1e-12)  # type: ignore[arg-type]
        assert math.isclose(cost, an.expected_actions, rel_tol=1e-12)  # type: ignore[arg-type]


def test_guards_are_made_as_asked_for_on_a_huge_sort() -> None:
    import itertools

    from dsctl.analysis.optimize import Atom, Guards

    guards = Guards({Atom("Loc", "x", 0, 10**12): {5, 10**12}}, None)  # a sort of 10^12 + 1 values
    shown = [format_expr(g) for g in itertools.islice(guards, 6)]
    assert shown == [
        "∃x (Loc(x) ∧ x ≤ 5)",
        "∃x (Loc(x) ∧ x ≥ 5)",
        "∃x (Loc(x) ∧ x ≤ 1000000000000)",
        "∃x (Loc(x) ∧ x ≥ 1000000000000)",
        "∃x (Loc(x) ∧ x ≤ 4)",
        "∃x (Loc(x) ∧ x ≥ 4)",
    ]


def test_a_chain_of_weighted_beliefs_is_explored_in_rationals(monkeypatch: pytest.MonkeyPatch) -> None:
    # sonar3's loop ends on B(Dist(2)) >= 0.9: in floating point its chain closes (after 18,484
    # states, beliefs merged by rounding), in rationals it never does (run --enumerate explores it up
    # to --epsilon). The search must explore such a program in rationals, never trust the float chain.
    from dsctl.analysis import chain as chain_module

    seen: list[bool] = []
    explore = chain_module.explore

    def spy(engine: api.Engine, **kw: object) -> api.Chain:
        seen.append(engine.exact)
        return explore(engine, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(chain_module, "explore", spy)
    prog = api.load_program(DOMAINS / "textbook" / "sonar3.golog")
    ev = Evaluator(prog, 200, 1)
    try:
        cost, why, _ = ev.evaluate(ev.tree)
    finally:
        ev.close()
    assert seen == [True]
    assert cost is None and why == "did not close its chain within --max-states"
    code, text = dsctl("optimize", DOMAINS / "textbook" / "sonar3.golog", "--no-bound", "--max-states", "200")
    assert code == 2 and "error[E019]" in text and "did not close its chain within --max-states" in text


def test_procedures_are_rewritten_too() -> None:
    res = optimize(api.load_program(DOMAINS / "delivery" / "delivery.golog"), max_candidates=3)
    assert res.improved and res.best.rewrites == ("proc go: drop loc()",)
    assert res.best.exact < res.original.exact  # type: ignore[operator]


def test_output_over_an_input_is_refused_before_any_work() -> None:
    code, text = dsctl("optimize", ROBOT / "goto.golog", "-o", ROBOT / "goto.map", "--force")
    assert code == 2 and "error[E007]" in text and "original:" not in text


def test_map_option_gives_the_mapping_to_rewrite(tmp_path: Path) -> None:
    hl = tmp_path / "hl.golog"
    hl.write_text(f'theory "{(ROBOT / "goto.bat").resolve()}";\ngoto(near); goto(far)\n', encoding="utf-8")
    code, res = dsctl_json("optimize", hl, "--map", ROBOT / "goto.map", "--no-bound", "--max-candidates", "1")
    assert code == 0 and res["kind"] == "mapping" and res["best"]["rewrites"] == ["goto: drop sonar()"]
    assert res["original"]["exact"] is not None and float(Fraction(res["original"]["exact"])) == pytest.approx(
        18.9007, abs=1e-4
    )
    code, text = dsctl("optimize", ROBOT / "robot.golog", "--map", ROBOT / "goto.map", "--no-bound")
    assert code == 2 and "error[E010]" in text


def test_no_pomdp_for_too_many_agent_actions(tmp_path: Path) -> None:
    pytest.importorskip("stormpy.pomdp")
    from dsctl.analysis.pomdp import lower_bound

    text = (CORRIDOR / "corridor.bat").read_text(encoding="utf-8")
    text = text.replace(
        "action move(x: Step, nature y: Step);",
        "sort Big = 0..100000;\naction wait(t: Big);\naction move(x: Step, nature y: Step);",
    )
    (tmp_path / "c.bat").write_text(text, encoding="utf-8")
    (tmp_path / "p.golog").write_text(
        (CORRIDOR / "corridor.golog").read_text(encoding="utf-8").replace("corridor.bat", "c.bat"), encoding="utf-8"
    )
    lb = lower_bound(api.Loader().program(tmp_path / "p.golog"))
    assert lb.value is None and "more than 1,000 ground agent actions" in lb.note
