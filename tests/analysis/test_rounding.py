"""No claim that depends on rounding (issue 17, items 2 and 4): float exploration takes two beliefs
for one only when they are equal in exact arithmetic, so float and exact chains have the same states;
where floats alone would close a chain (a belief-threshold loop whose beliefs converge) it is cut at
epsilon and says so; verify-mapping calls nothing proved that rests on beliefs merged by rounding.
The float/exact verdict classes are compared on every bundled mapping and on a one-shot pick whose
refinement closes in floats only."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from dsctl import api
from dsctl.analysis.chain import explore
from dsctl.analysis.frontier import BestFirst
from dsctl.output.stream import stream_drn
from tests.conftest import BROKEN, DELIVERY, DOMAINS, ROBOT, TEXTBOOK, dsctl, write

GRIPPER = DOMAINS / "gripper"
RETRY = GRIPPER / "retry.golog"

# the reproduction of the issue: a high level where pick is possible once, its refinement the retry loop
ONCE_HL = """fluent Holding;
action pick();
□[a] Holding ≡ a = pick() ∨ Holding;
□Poss(a) ≡ a = pick() ∧ ¬Holding;
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially ¬Holding;
"""
ONCE_MAP = f"""high "once-hl.bat";
low "{GRIPPER / "gripper.bat"}";
fluent Holding ↦ Holding;
action pick ↦
  ?(B(¬Holding) ≥ 0.95); grasp(); sense();
  while B(Holding) < 0.95 do grasp(); sense() done
"""


def once_map(tmp_path: Path) -> Path:
    write(tmp_path, {"once-hl.bat": ONCE_HL, "once.map": ONCE_MAP})
    return tmp_path / "once.map"


# ---------------------------------------------------------------- the chains


def test_float_and_exact_chains_have_the_same_states_where_floats_converge() -> None:
    """Far enough down the retry loop its float beliefs meet (even bit for bit) where the exact ones
    never do: the float chain keeps them apart, state for state as the exact one, and cuts at ε."""
    prog = api.load_program(str(RETRY))
    fl = explore(api.engine(prog), order=BestFirst(1e-60))
    ex = explore(api.engine(prog, exact=True), order=BestFirst(1e-60))
    assert fl.n_states == ex.n_states and fl.n_transitions == ex.n_transitions
    assert fl.bound_hit == ex.bound_hit == "--epsilon 1e-60" and fl.frontier
    assert fl.split > 0 and fl.rounded == 0  # floats that agreed to 12 digits, kept apart
    assert [len(t) for t in fl.trans] == [len(t) for t in ex.trans]


def test_certified_merges_keep_a_closed_chain_closed(tmp_path: Path) -> None:
    """Beliefs that are equal in exact arithmetic are still one state: a loop back to a belief with
    two worlds closes, in floats as exactly (the merge is proved by replaying it in rationals)."""
    write(
        tmp_path,
        {
            "t.bat": "sort R = {on, off};\nfluent P;\nfluent Q;\naction x();\naction look(nature r: R);\n"
            "□[a] P ≡ P;\n□[a] Q ≡ a = x() ∧ ¬Q ∨ Q ∧ a ≠ x();\n"
            "□l(a, u) ≡ a = x() ∧ u = 1 ∨ a = look(on) ∧ u = .5 ∨ a = look(off) ∧ u = .5;\n"
            "initially { .7: P ∧ ¬Q, .3: ¬P ∧ ¬Q };\n",
            "t.golog": 'theory "t.bat";\nwhile B(P) > 0.6 do x(); look() done\n',
        },
    )
    prog = api.load_program(str(tmp_path / "t.golog"))
    fl = explore(api.engine(prog), max_states=1000)
    ex = explore(api.engine(prog, exact=True), max_states=1000)
    assert fl.bound_hit is None and not fl.frontier and fl.n_states == ex.n_states
    assert fl.certified > 0 and fl.split == 0 and fl.rounded == 0


# ---------------------------------------------------------------- export and run


def test_float_export_of_a_belief_threshold_loop_is_cut_at_epsilon(tmp_path: Path) -> None:
    """It used to write a closed 262-state chain of retry.golog (sonar3.golog: 18484 states)."""
    for prog in (RETRY, TEXTBOOK / "sonar3.golog"):
        out = tmp_path / (prog.stem + ".drn")
        code, err = dsctl("export", prog, "--format", "drn", "-o", out)
        text = out.read_text()
        assert code == 0 and "--epsilon 1e-10" in err and "unexplored" in err
        assert "// the runs reaching the unexplored states have probability below --epsilon 1e-10" in text
        labels = [line for line in text.splitlines() if line.startswith("state ") and "unexplored" in line]
        assert labels, "the cut states are labelled unexplored"
    # the same states as the exact export
    code, _ = dsctl("export", RETRY, "--format", "drn", "--exact", "-o", tmp_path / "x.drn")
    assert code == 0
    head = [line for line in (tmp_path / "x.drn").read_text().splitlines() if "program states" in line]
    assert head and head[0].split(",")[0] in (tmp_path / "retry.drn").read_text()


def test_export_epsilon_is_an_option_and_a_closed_chain_is_written_whole(tmp_path: Path) -> None:
    code, err = dsctl("export", RETRY, "--format", "prism", "--epsilon", "1e-4", "-o", tmp_path / "r.prism")
    assert code == 0 and "--epsilon 0.0001" in err
    code, err = dsctl("export", TEXTBOOK / "toggle.golog", "--format", "drn", "-o", tmp_path / "t.drn")
    assert code == 0 and "note" not in err and "unexplored states" not in (tmp_path / "t.drn").read_text()


def test_stream_export_is_cut_at_epsilon_too() -> None:
    prog = api.load_program(str(RETRY))
    buf = io.StringIO()
    res = stream_drn(api.engine(prog), buf, epsilon=1e-10)
    text = buf.getvalue()
    assert res.bound_hit == "--epsilon 1e-10" and res.frontier > 0 and res.unexplored is not None
    assert res.unexplored < 1e-10
    assert "(proven below --epsilon 1e-10): this is not the whole chain" in text
    n_cut = sum(1 for line in text.splitlines() if line.startswith("state ") and " unexplored" in line)
    assert n_cut == res.frontier
    # the same chain as the exact stream
    ex = stream_drn(api.engine(prog, exact=True), io.StringIO(), epsilon=1e-10)
    assert (ex.states, ex.transitions, ex.frontier) == (res.states, res.transitions, res.frontier)


def test_a_float_interval_whose_ends_round_alike_shows_its_width() -> None:
    """1 - 2.3e-26 is 1 in floats: the termination probability was shown as a plain 1."""
    code, out = dsctl("run", RETRY, "--enumerate", "--epsilon", "1e-18")
    assert code == 0
    line = next(x for x in out.splitlines() if x.startswith("termination probability"))
    assert "proven to within" in line or "at least" in line, line


# ---------------------------------------------------------------- the API


def test_api_entries_that_explore_take_epsilon() -> None:
    prog = api.load_program(str(RETRY))
    chain = api.explore(api.engine(prog, exact=True), epsilon=1e-6)
    assert chain.bound_hit == "--epsilon 1e-06" and chain.frontier
    an = api.analyse(api.engine(prog, exact=True), epsilon=1e-6)
    assert an.epsilon == 1e-6 and 0 < an.unexplored < 1e-6
    # the default, as in docs/cli.md: finishes on a belief-threshold loop
    an = api.analyse(api.engine(prog, exact=True))
    assert an.epsilon == api.EPSILON == 1e-10 and an.unexplored < 1e-10


# ---------------------------------------------------------------- verify-mapping


def test_a_refinement_closed_by_rounding_proves_nothing(tmp_path: Path) -> None:
    """The reproduction: float said sound and complete (exit 0) where --exact can only bound (exit 3)."""
    m = once_map(tmp_path)
    code, out = dsctl("verify-mapping", m, "--threshold", "0.95")
    assert code == 3, out  # bounded: by --epsilon (each refinement explored most probable first)
    # without ε each refinement is explored to its end: in floats it closes only by rounding
    v = api.verify_mapping(api.load_mapping(str(m)), threshold=0.95, epsilon=None)
    assert v.bounded and v.sound is None and v.complete is None
    assert any("merges of float beliefs equal only to 12 digits; --exact decides" in b for b in v.bounds)


def verdict_class(v: api.Verification) -> str:
    if v.sound is False or v.complete is False:
        return "violation"
    return "bounded" if v.bounded else "proved"


MAPPINGS = sorted((*BROKEN.glob("*.map"), *DELIVERY.glob("*.map"), *ROBOT.glob("*.map"), *GRIPPER.glob("*.map")))


@pytest.mark.parametrize(
    "path,threshold",
    [(p, 1) for p in MAPPINGS] + [(GRIPPER / "pick.map", 0.95)],
    ids=lambda x: x.name if isinstance(x, Path) else str(x),
)
def test_float_and_exact_verdicts_are_of_one_class(path: Path, threshold: float) -> None:
    """Every bundled mapping at the thresholds its README uses (the gripper: 1 and 0.95); the state
    budget keeps the exact runs of the gripper short (both come back bounded or with a violation)."""
    kw = {"threshold": threshold, "max_total_states": 5000}
    fl = api.verify_mapping(api.load_mapping(str(path)), **kw)  # type: ignore[arg-type]
    ex = api.verify_mapping(api.load_mapping(str(path)), exact=True, **kw)  # type: ignore[arg-type]
    assert verdict_class(fl) == verdict_class(ex)


def test_float_and_exact_verdicts_are_of_one_class_on_the_reproduction(tmp_path: Path) -> None:
    mapping = api.load_mapping(str(once_map(tmp_path)))
    fl = api.verify_mapping(mapping, threshold=0.95)
    ex = api.verify_mapping(mapping, threshold=0.95, exact=True, max_total_states=5000)
    assert verdict_class(fl) == verdict_class(ex) == "bounded"


def test_a_chain_closed_by_rounding_says_so_in_every_renderer() -> None:
    """Explored from float beliefs given to it (as verify-mapping's refinements are), a chain takes
    beliefs that agree to 12 digits for one and counts it; the analysis says its values are not exact."""
    import json

    from rich.console import Console

    from dsctl.output.jsonout.analysis import analysis_json
    from dsctl.output.render.analysis import analysis as render

    prog = api.load_program(str(RETRY))
    eng = api.engine(prog)
    starts = [(eng.machine.initial(), w, eng.initial_belief(), p) for w, p in eng.initial_worlds()]
    chain = explore(eng, starts=starts, max_states=5000)
    assert chain.rounded > 0 and chain.bound_hit is None  # closed, by rounding
    an = api.analyse(chain)
    assert an.rounded == chain.rounded
    assert json.loads(json.dumps(analysis_json(an)))["rounding_merges"] == chain.rounded
    con = Console(record=True, width=200)
    render(con, an, "retry.golog")
    assert "closed by rounding" in con.export_text()
    from dsctl.output.html.analysis import analysis_report

    assert "closed by rounding" in analysis_report(an, "retry.golog")
    # from the initial belief the same program is cut at epsilon instead, with nothing merged by rounding
    assert api.explore(eng).rounded == 0
