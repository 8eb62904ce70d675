"""dsctl's exact analysis against Storm (stormpy, an optional GPL test extra: pip install stormpy).

The robot programs of the paper are exported to PRISM and DRN, built and checked by Storm, in floats
(to 1e-9, with Storm's solvers set to that precision) and exactly (Storm's rational engine, compared
for equality); programs with choices give Pmin/Pmax; random MDPs are exported straight from
markov.MDP and compared with markov.reach / markov.expected_reward in every state.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dsctl.numbers import Rational

stormpy = pytest.importorskip("stormpy", exc_type=ImportError)  # also a broken install (missing libraries)

from dsctl.analysis.chain import explore  # noqa: E402
from dsctl.analysis.markov import INF, MDP, Number, expected_reward, reach  # noqa: E402
from dsctl.analysis.statistics import Interval, analyse  # noqa: E402
from dsctl.lang.loader import Loader  # noqa: E402
from dsctl.output.export import mdp_to_drn, mdp_to_prism, to_drn, to_prism  # noqa: E402
from dsctl.semantics.engine import Engine  # noqa: E402
from tests.conftest import ROBOT, TEXTBOOK  # noqa: E402

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

END = '("terminated" | "stuck")'


# ---------------------------------------------------------------- Storm


def float_env():
    """Storm's sound float solvers, to an absolute precision of 1e-12 (the default is 1e-6 relative)."""
    from stormpy import environments

    env = environments.sound()
    solver = env.solver()
    for sub in (solver.min_max(), solver.native()):
        sub.precision = stormpy.Rational(Fraction(1, 10**12))
        sub.relative_termination_criterion = False
    return env


def value(v: object) -> Fraction | float:
    """A Storm number as a Fraction (exact) or float; infinity as float('inf')."""
    if isinstance(v, float):
        return v
    limit = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # exact values of long runs have thousands of digits
    try:
        return Fraction(str(v))
    finally:
        sys.set_int_max_str_digits(limit)


class Storm:
    """A model built by Storm from dsctl's export, and queries on it."""

    def __init__(self, text: str, fmt: str, exact: bool, tmp_path: Path, name: str = "model"):
        f = tmp_path / f"{name}.{'prism' if fmt == 'prism' else 'drn'}"
        f.write_text(text, encoding="utf-8")
        vt = stormpy.Rational if exact else float
        self.exact = exact
        self.program = None
        if fmt == "prism":
            self.program = stormpy.parse_prism_program(str(f))
            self.model = stormpy.build_model[vt](self.program)
        else:
            self.model = stormpy.build_model_from_drn[vt](str(f))
        self.env = None if exact else float_env()
        (self.init,) = self.model.initial_states

    def check(self, prop: str, states: list[int] | None = None) -> list[Fraction | float]:
        """The values of ``prop`` in ``states`` (default: all)."""
        props = (
            stormpy.parse_properties(prop, self.program) if self.program is not None else stormpy.parse_properties(prop)
        )
        res = stormpy.model_checking(self.model, props[0], environment=self.env)
        return [value(res.get_value(s)) for s in (range(self.model.nr_states) if states is None else states)]

    def at_init(self, prop: str) -> Fraction | float:
        return self.check(prop, [self.init])[0]


def same(a: object, b: object, exact: bool, tol: float = 1e-9) -> bool:
    if exact:
        return a == b
    fa, fb = float(a), float(b)  # type: ignore[arg-type]
    if math.isinf(fa) or math.isinf(fb):
        return fa == fb
    return abs(fa - fb) <= tol * max(1.0, abs(fa), abs(fb))


# ---------------------------------------------------------------- dsctl's programs


def chain_of(path: Path, exact: bool, **kw):
    return explore(Engine(Loader().program(path), exact=exact), **kw)


PROGRAMS = ["robot.golog", "goto.golog"]  # goto.golog is refined through goto.map


@pytest.fixture(
    scope="module",
    params=[(p, e) for p in PROGRAMS for e in (False, True)],
    ids=lambda pe: f"{pe[0]}-{'exact' if pe[1] else 'float'}",
)
def robot(request):
    name, exact = request.param
    ch = chain_of(ROBOT / name, exact)
    return ch, analyse(ch, hl=False)


@pytest.mark.parametrize("fmt", ["prism", "drn"])
def test_robot_programs_agree_with_storm(robot, fmt: str, tmp_path: Path) -> None:
    ch, an = robot
    assert ch.deterministic
    text = to_prism(ch) if fmt == "prism" else to_drn(ch)
    storm = Storm(text, fmt, ch.exact, tmp_path)
    assert storm.model.model_type == stormpy.models.ModelType.DTMC
    term = storm.at_init('P=? [F "terminated"]')
    stuck = storm.at_init('P=? [F "stuck"]')
    actions = storm.at_init(f'R{{"actions"}}=? [F {END}]')
    assert same(term, an.termination, ch.exact), (term, an.termination)
    assert same(stuck, an.stuck, ch.exact), (stuck, an.stuck)
    assert same(actions, an.expected_actions, ch.exact), (actions, an.expected_actions)
    if ch.exact:
        assert isinstance(actions, Fraction)


def test_robot_measured_values(robot) -> None:
    """The numbers Storm confirms: robot.golog 84551781961/4723367936 ≈ 17.9007 actions, goto.golog
    (refined) 89275149897/4723367936 ≈ 18.9007, exactly one more."""
    ch, an = robot
    want = {"robot.golog": Fraction(84551781961, 4723367936), "goto.golog": Fraction(89275149897, 4723367936)}
    name = Path(ch.engine.program.path).name
    assert same(an.expected_actions, want[name], ch.exact)
    assert same(an.termination, 1, ch.exact) and same(an.stuck, 0, ch.exact)


def test_unexplored_label(tmp_path: Path) -> None:
    """A bound cuts the exploration: the frontier is the label "unexplored". (The values are analyse()'s,
    computed as it does: analyse itself spends seconds in top_traces when no trace completes.)"""
    ch = chain_of(ROBOT / "robot.golog", True, max_states=60)
    assert ch.frontier
    mdp = ch.mdp()
    want = {
        "unexplored": reach(mdp, set(ch.frontier), "dtmc", True)[0],
        "terminated": reach(mdp, {ch.term}, "dtmc", True)[0],
        "stuck": reach(mdp, {ch.stuck}, "dtmc", True)[0],
    }
    assert want["unexplored"] == 1  # 60 states are not enough for the robot to finish
    for fmt in ("prism", "drn"):
        storm = Storm(to_prism(ch) if fmt == "prism" else to_drn(ch), fmt, True, tmp_path, fmt)
        for label, v in want.items():
            if fmt == "drn" and v == 0:
                continue  # a label without states is not in a DRN model
            assert storm.at_init(f'P=? [F "{label}"]') == v


THEORY = ROBOT / "robot.bat"
CHOICE_PROGRAMS = {
    # a choice of moves, then a test that may fail (stuck)
    "choice": f"""theory "{THEORY}";
sonar();
(move(-1) | move(1)); sonar();
while ¬Know(∃x (Loc(x) ∧ x ≤ 2)) do move(-1); sonar() done;
?(Know(∃x (Loc(x) ∧ x ≥ 1)))
""",
    # move(1) terminates surely; move(-1) may get stuck: Pmax(terminated) = 1 (the first markov.py: 6/25)
    "risky": f"""theory "{THEORY}";
(move(-1); sonar(); ?(Know(∃x (Loc(x) ∧ x ≤ 2)))) | (move(1); sonar())
""",
    # after move(-1) and a low reading the program may stop or get stuck (move(2) is impossible):
    # Pmin(terminated) = 19/25 (the first markov.py: 1, although Pmax(stuck) = 6/25)
    "pmin": f"""theory "{THEORY}";
move(1) | (move(-1); sonar(); if Know(∃x (Loc(x) ∧ x ≤ 2)) then (nil | move(2)) fi)
""",
}


@pytest.mark.parametrize("name", sorted(CHOICE_PROGRAMS))
@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
def test_programs_with_choices_agree_with_storm(name: str, exact: bool, tmp_path: Path) -> None:
    f = tmp_path / f"{name}.golog"
    f.write_text(CHOICE_PROGRAMS[name], encoding="utf-8")
    ch = chain_of(f, exact)
    assert not ch.deterministic
    an = analyse(ch, hl=False)
    for fmt in ("prism", "drn"):
        storm = Storm(to_prism(ch) if fmt == "prism" else to_drn(ch), fmt, exact, tmp_path, fmt)
        assert storm.model.model_type == stormpy.models.ModelType.MDP
        for label, got in (("terminated", an.termination), ("stuck", an.stuck)):
            assert isinstance(got, Interval)
            lo = storm.at_init(f'Pmin=? [F "{label}"]')
            hi = storm.at_init(f'Pmax=? [F "{label}"]')
            assert same(lo, got.min, exact), (fmt, label, "min", lo, got.min)
            assert same(hi, got.max, exact), (fmt, label, "max", hi, got.max)
        ea = an.expected_actions
        assert isinstance(ea, Interval)
        assert same(storm.at_init(f'R{{"actions"}}min=? [F {END}]'), ea.min, exact)
        assert same(storm.at_init(f'R{{"actions"}}max=? [F {END}]'), ea.max, exact)


# ---------------------------------------------------------------- random MDPs


@st.composite
def mdps(draw: st.DrawFn) -> tuple[MDP, set[int]]:
    """2..8 states, each absorbing or with 1..3 choices of 1..3 outcomes (rational probabilities),
    rewards 0 or 1; a non-empty set of absorbing targets."""
    n = draw(st.integers(2, 8))
    targets = draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=3))
    choices: list[list[tuple[list[tuple[int, Number]], int]]] = []
    for s in range(n):
        k = 0 if s in targets else draw(st.integers(0, 3))
        chs: list[tuple[list[tuple[int, Number]], int]] = []
        for _ in range(k):
            m = draw(st.integers(1, 3))
            ws = [draw(st.integers(1, 4)) for _ in range(m)]
            ts = [draw(st.integers(0, n - 1)) for _ in range(m)]
            chs.append(([(t, Fraction(w, sum(ws))) for t, w in zip(ts, ws)], draw(st.integers(0, 1))))
        choices.append(chs)
    return MDP(choices), targets


def to_float(mdp: MDP) -> MDP:
    return MDP([[([(t, float(p)) for t, p in succ], r) for succ, r in chs] for chs in mdp.choices])


# regressions: counterexamples to the first markov.py's Pmin and Pmax (explained in tests/analysis/test_markov.py)
HALF = Fraction(1, 2)
PMIN_COUNTEREXAMPLE = (
    MDP(
        [[], [([(0, Fraction(1))], 0), ([(1, Fraction(1))], 0)], [([(0, Fraction(1))], 0), ([(0, HALF), (1, HALF)], 0)]]
    ),
    {0},
)
PMAX_COUNTEREXAMPLE = (MDP([[], [], [([(0, HALF), (1, HALF)], 0), ([(1, Fraction(1))], 0)]]), {1})


def storm_models(mdp: MDP, targets: set[int], exact: bool, tmp_path: Path, init: int = 0) -> list[Storm]:
    """Storm's models of ``mdp`` from DRN and from PRISM; labels "goal" (the targets) and "end" (every
    absorbing state: the targets and the others, like dsctl's terminated and stuck)."""
    labels = {"goal": targets, "end": {s for s, c in enumerate(mdp.choices) if not c}}
    m = mdp if exact else to_float(mdp)
    return [
        Storm(mdp_to_drn(m, labels, init), "drn", exact, tmp_path, "drn"),
        Storm(mdp_to_prism(m, labels, init), "prism", exact, tmp_path, "prism"),
    ]


def compare(mdp: MDP, targets: set[int], exact: bool, tmp_path: Path, what: str) -> None:
    """markov's P (or R until an absorbing state) against Storm's: every state from DRN (which keeps
    the state numbers), the initial state from PRISM."""
    m = mdp if exact else to_float(mdp)
    absorbing = {s for s, c in enumerate(mdp.choices) if not c}
    no_rewards = not any(r for chs in mdp.choices for _, r in chs)
    for storm in storm_models(mdp, targets, exact, tmp_path):
        if what == "R" and no_rewards and storm.program is None:
            continue  # Storm's DRN parser keeps no zero rewards, and refuses an empty reward model
        for mode in ("max",) if mdp.deterministic else ("min", "max"):
            op = "" if mdp.deterministic else mode
            if what == "P":
                ours = reach(m, targets, mode, exact)
                theirs = storm.check(f'P{op}=? [F "goal"]')
            else:
                ours = expected_reward(m, absorbing, mode, exact)
                theirs = storm.check(f'R{{"actions"}}{op}=? [F "end"]')
            pairs = [(s, s) for s in range(mdp.n)] if storm.program is None else [(0, storm.init)]
            for s, t in pairs:
                assert same(ours[s], theirs[t], exact), (storm.program is None, f"{what}{mode}", s, ours[s], theirs[t])
            if exact:
                assert all(isinstance(v, Rational) or v == INF for v in ours)


@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
@pytest.mark.parametrize("what", ["P", "R"])
@SETTINGS
@given(case=mdps())
@example(case=PMIN_COUNTEREXAMPLE)
@example(case=PMAX_COUNTEREXAMPLE)
def test_random_mdps_agree_with_storm(what: str, exact: bool, case: tuple[MDP, set[int]], tmp_path_factory) -> None:
    """Pmin/Pmax of the targets and Rmin/Rmax until absorption, markov against Storm."""
    mdp, targets = case
    compare(mdp, targets, exact, tmp_path_factory.mktemp("mdp"), what)


@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
@SETTINGS
@given(case=mdps())
def test_random_chains_agree_with_storm(exact: bool, case: tuple[MDP, set[int]], tmp_path_factory) -> None:
    """The chains (first choices only): P and R in every state."""
    mdp, targets = case
    chain = MDP([chs[:1] for chs in mdp.choices])
    compare(chain, targets, exact, tmp_path_factory.mktemp("chain"), "P")
    compare(chain, targets, exact, tmp_path_factory.mktemp("chain"), "R")


@pytest.mark.parametrize("which", ["min", "max"])
def test_storm_confirms_the_counterexamples(which: str, tmp_path: Path) -> None:
    """Storm's values for the two counterexamples of markov.py: Pmin(2) = 1/2, Pmax(2) = 1."""
    mdp, targets = PMIN_COUNTEREXAMPLE if which == "min" else PMAX_COUNTEREXAMPLE
    want = HALF if which == "min" else Fraction(1)
    for exact in (True, False):
        for storm in storm_models(mdp, targets, exact, tmp_path, init=2):
            assert storm.at_init(f'P{which}=? [F "goal"]') == want


# ---------------------------------------------------------------- run --enumerate --solver storm


def _solver_cases(tmp_path: Path) -> list[tuple[str, Path, dict[str, int]]]:
    cases: list[tuple[str, Path, dict[str, int]]] = [
        ("robot", ROBOT / "robot.golog", {}),
        ("goto", ROBOT / "goto.golog", {}),
    ]
    cases.append(("robot-cut", ROBOT / "robot.golog", {"max_states": 60}))
    cases.append(("toggle", TEXTBOOK / "toggle.golog", {}))
    for name, text in CHOICE_PROGRAMS.items():
        f = tmp_path / f"{name}.golog"
        f.write_text(text, encoding="utf-8")
        cases.append((name, f, {}))
    return cases


@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
def test_solver_storm_agrees_with_dsctl(exact: bool, tmp_path: Path) -> None:
    """The chain handed to Storm in memory gives dsctl's own values: probabilities (min and max with
    choices), the unexplored probability of a cut chain, the expected number of actions."""
    from dsctl.analysis.storm import solve_with_storm

    for name, path, kw in _solver_cases(tmp_path):
        ch = chain_of(path, exact, **kw)
        an = analyse(ch, top=0, hl=False)
        st_an = solve_with_storm(ch, an)
        assert st_an.solver == "storm"
        for field in ("termination", "stuck", "unexplored", "expected_actions"):
            a, b = getattr(an, field), getattr(st_an, field)
            if isinstance(a, Interval):
                assert isinstance(b, Interval), (name, field)
                assert same(a.min, b.min, exact) and same(a.max, b.max, exact), (name, field, a, b)
            elif a is None:
                assert b is None, (name, field, b)
            else:
                assert same(a, b, exact), (name, field, a, b)
                if exact:
                    assert isinstance(b, Rational)


def test_solver_storm_through_the_cli() -> None:
    """The same output and JSON, Storm's values in place of dsctl's (identical here to 4 digits)."""
    import json

    from click.testing import CliRunner

    from dsctl.cli import main

    args = ["run", str(ROBOT / "robot.golog"), "--enumerate", "--top", "1", "--exact", "--json"]
    own = json.loads(CliRunner().invoke(main, args).output)
    storm = json.loads(CliRunner().invoke(main, [*args, "--solver", "storm"]).output)
    assert storm.pop("solver") == "storm"
    assert storm.pop("notes") == [
        "the termination, stuck and unexplored probabilities and the expected number of actions are Storm's; "
        "the queries, the misread probability and the bounds are dsctl's (--solver storm)"
    ]
    assert storm == own
    text = CliRunner().invoke(main, [*args[:-1], "--solver", "storm"]).output
    assert "expected number of actions  ≈17.9007" in text and "are Storm's" in text


# ---------------------------------------------------------------- export --stream


@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
def test_streamed_drn_agrees_with_dsctl(exact: bool, tmp_path: Path) -> None:
    """Storm parses the DRN written while exploring and agrees with dsctl on the termination
    probability and the expected actions; the atom labels answer a property of the user's own,
    P(F Loc(0)), as markov.reach does on the states whose true world has Loc(0)."""
    import io

    from dsctl.output.stream import stream_drn

    for name in ("robot.golog", "goto.golog"):
        path = ROBOT / name
        buf = io.StringIO()
        stream_drn(Engine(Loader().program(path), exact=exact), buf)
        storm = Storm(buf.getvalue(), "drn", exact, tmp_path, name)
        ch = chain_of(path, exact)
        an = analyse(ch, top=0, hl=False)
        assert same(storm.at_init('P=? [F "terminated"]'), an.termination, exact)
        assert same(storm.at_init(f'R{{"actions"}}=? [F {END}]'), an.expected_actions, exact)
        at0 = {s for s, st in enumerate(ch.states) if st is not None and "Loc(0)" in st[1].atom_list()}
        assert at0
        want = reach(ch.mdp(), at0, "dtmc", exact)[0]
        assert same(storm.at_init('P=? [F "Loc_0"]'), want, exact)
        # the agent's condition: the first loop's condition holds until it knows it is close
        assert same(storm.at_init('P=? [F !"cond2"]'), 1, exact)


# ---------------------------------------------------------------- the final world (issue 17, item 7)


@pytest.mark.parametrize("fmt", ["prism", "drn", "stream"])
@pytest.mark.parametrize("exact", [False, True], ids=["float", "exact"])
def test_storm_asks_about_the_final_world_as_dsctl_query_does(fmt: str, exact: bool, tmp_path: Path) -> None:
    """An exported chain keeps the final world: P=? [F "terminated" & "Holding"] on retry.golog is the
    probability of ``--query Holding`` (40/41 to within the ε the export is cut at), and for the
    robot P=? [F "terminated" & "Loc_6"] that of ``--query 'Loc(6)'``."""
    import io

    from dsctl.analysis.frontier import BestFirst, BreadthFirst
    from dsctl.analysis.queries import parse_query
    from dsctl.output.stream import stream_drn

    gripper = ROBOT.parent / "gripper" / "retry.golog"
    for path, atom, label in ((gripper, "Holding", "Holding"), (ROBOT / "robot.golog", "Loc(6)", "Loc_6")):
        eng = Engine(Loader().program(path), exact=exact)
        chain = explore(eng, order=BreadthFirst(1e-10))
        if fmt == "stream":
            buf = io.StringIO()
            stream_drn(Engine(Loader().program(path), exact=exact), buf, epsilon=1e-10)
            text = buf.getvalue()
        else:
            text = to_prism(chain) if fmt == "prism" else to_drn(chain)
        storm = Storm(text, "prism" if fmt == "prism" else "drn", exact, tmp_path, name=path.stem)
        got = storm.at_init(f'P=? [F "terminated" & "{label}"]')
        # dsctl's own answer, from its own (best-first) exploration
        q = parse_query(atom, eng.machine.theory)
        full = explore(Engine(Loader().program(path), exact=exact), order=BestFirst(1e-12))
        (res,) = analyse(full, queries=(q,)).queries
        lo, hi = float(res.probability), float(res.at_most)  # type: ignore[arg-type]
        assert lo - 1e-9 <= float(got) <= hi + 1e-10 + 1e-9, (path.name, got, lo, hi)
        if path == gripper:
            assert abs(float(got) - 40 / 41) < 1e-9
        # and the runs that terminate in another world are not counted
        other = storm.at_init('P=? [F "terminated"]')
        assert float(got) < float(other)
