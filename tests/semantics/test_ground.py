"""The grounded model and compiled conditions against the reference evaluator: over random noisy
domains and programs, both engines give identical chains (states, worlds, beliefs with their exact
or float weights, transitions with their probabilities, in the same order), identical analyses, and
the grounding does less work."""

from __future__ import annotations

import tempfile
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.analysis.chain import Chain, explore
from dsctl.analysis.statistics import analyse
from dsctl.diagnostics import ModelError
from dsctl.lang.loader import Loader
from dsctl.semantics.engine import Engine
from dsctl.semantics.ground import GroundModel
from dsctl.semantics.rewrite import cases, positive_cases, simplify

ROOT = Path(__file__).resolve().parents[2]


def _frac(draw: st.DrawFn, lo: int, hi: int) -> Fraction:
    return Fraction(draw(st.integers(lo, hi)), 20)


@st.composite
def theories(draw: st.DrawFn) -> str:
    """A noisy corridor: moves that slip, a sensor that reads one off, optionally a blind sensor
    (one oi class for every reading), and an uncertain initial position."""
    n = draw(st.integers(2, 6))
    c = _frac(draw, 4, 20)  # the sensor is right with c, one off with (1 - c) / 2 each way
    d = (1 - c) / 2
    p = _frac(draw, 1, 20)  # a move succeeds with p and slips (stays) with 1 - p
    blind = draw(st.booleans())
    starts = sorted(draw(st.sets(st.integers(0, n), min_size=1, max_size=3)))
    weighted = draw(st.booleans()) and len(starts) > 1
    oi_sense = "| exists z, z2 (a = sense(z) & a' = sense(z2))" if blind else ""
    if weighted:
        init = "initially {" + ", ".join(f"{k + 1}: Loc({s})" for k, s in enumerate(starts)) + "};"
    else:
        init = "initially uniform { " + ", ".join(f"Loc({s})" for s in starts) + " };"
    return f"""sort Pos = 0..{n};
sort Step = -1..1;
sort Reading = -1..{n + 1};
fluent Loc(Pos);
action move(x: Step, nature y: Step);
action sense(nature z: Reading);
def T(u, v) := if u = v then {c} elif abs(u - v) = 1 then {d} else 0;
[a] Loc(x) <-> exists y, z (a = move(y, z) & exists l (Loc(l) & x = max(0, min({n}, l + z))))
             | ~exists y, z (a = move(y, z)) & Loc(x);
Poss(a) <-> exists x, y (a = move(x, y) & x != 0) | exists z (a = sense(z));
l(a, u) <-> exists l, z (a = sense(z) & Loc(l) & u = T(l, z))
          | exists x, y (a = move(x, y) & u = if y = x then {p} elif y = 0 then {1 - p} else 0);
oi(a, a') <-> exists x, y, z (a = move(x, y) & a' = move(x, z)) | a = a' {oi_sense};
{init}
"""


def _cond(draw: st.DrawFn) -> str:
    k = draw(st.integers(0, 5))
    kind = draw(st.sampled_from(["know", "know", "bel", "exp"]))
    if kind == "know":
        return f"Know(exists x (Loc(x) & x >= {k}))"
    if kind == "bel":
        return f"B(exists x (Loc(x) & x >= {k})) >= {draw(st.sampled_from(['0.5', '0.9', '1']))}"
    return f"B(Loc({k})) > 0"


def _prog(draw: st.DrawFn, depth: int) -> str:
    kinds = ["sense", "move", "seq"] + (["if", "while", "choice"] if depth > 0 else [])
    kind = draw(st.sampled_from(kinds))
    if kind == "sense":
        return "sense()"
    if kind == "move":
        return f"move({draw(st.sampled_from(['1', '-1']))})"
    if kind == "seq":
        return f"{_prog(draw, depth - 1)}; {_prog(draw, depth - 1)}"
    if kind == "if":
        return f"if {_cond(draw)} then {_prog(draw, depth - 1)} else {_prog(draw, depth - 1)} fi"
    if kind == "choice":
        return f"({_prog(draw, depth - 1)} | {_prog(draw, depth - 1)})"
    return f"while ~{_cond(draw)} do move(1); sense() done"


@st.composite
def domains(draw: st.DrawFn) -> tuple[str, str]:
    return draw(theories()), "sense(); " + _prog(draw, draw(st.integers(1, 3)))


def _load(bat: str, golog: str, folder: Path) -> object:
    (folder / "t.bat").write_text(bat, encoding="utf-8")
    (folder / "t.golog").write_text(f'theory "t.bat";\n{golog}\n', encoding="utf-8")
    return Loader().program(folder / "t.golog")


def _shape(chain: Chain) -> list[object]:
    """Everything a chain says, with worlds written as their atoms."""
    out: list[object] = []
    for st_, ts in zip(chain.states, chain.trans):
        if st_ is None:
            out.append(None)
        else:
            cfg, w, b = st_
            weights = None if b.weights is None else sorted((str(x), p) for x, p in b.weights.items())
            out.append((cfg, str(w), sorted(str(x) for x in b.support), weights))
        out.append([(tr.option.describe(), [(t, p, str(a)) for t, p, a in tr.outcomes]) for tr in ts])
    out.append((sorted(chain.frontier), chain.stuck_reasons, chain.depth))
    return out


def _chains(bat: str, golog: str, exact: bool) -> tuple[object, object]:
    with tempfile.TemporaryDirectory() as d:
        prog = _load(bat, golog, Path(d))
        got: list[object] = []
        for reference in (True, False):
            try:
                eng = Engine(prog, exact=exact, reference=reference)  # type: ignore[arg-type]
                ch = explore(eng, max_actions=12, max_states=3000)
                an = analyse(ch, top=3)
                got.append(
                    (
                        _shape(ch),
                        (an.termination, an.stuck, an.expected_actions, an.length_distribution),
                        [(str(t.trace), t.probability, t.status) for t in an.traces],
                    )
                )
            except ModelError as exc:
                got.append(("error", [str(x) for x in exc.diagnostics]))
    return got[0], got[1]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(domains(), st.booleans())
def test_grounded_engine_gives_the_reference_chain(dom: tuple[str, str], exact: bool) -> None:
    ref, new = _chains(dom[0], dom[1], exact)
    assert new == ref


@pytest.mark.parametrize(
    "program",
    [
        "domains/robot/robot.golog",
        "domains/robot/goto.golog",
        pytest.param("domains/textbook/loc.golog", marks=pytest.mark.slow),  # the suite's longest
    ],
)
def test_grounded_engine_on_the_domains(program: str) -> None:
    prog = Loader().program(ROOT / program)
    shapes = []
    for reference in (True, False):
        eng = Engine(prog, exact=True, reference=reference)
        shapes.append(_shape(explore(eng)))
    assert shapes[0] == shapes[1]


def test_nature_is_solved_not_enumerated() -> None:
    """The sonar has 33 readings; in a world three of them have positive likelihood. The grounded
    model finds those by solving the likelihood axiom: it evaluates the likelihood of a handful of
    instances per world, where the reference evaluates all 33."""
    prog = Loader().program(ROOT / "domains/robot/robot.golog")
    eng = Engine(prog, exact=True)
    m = eng.model
    assert isinstance(m, GroundModel)
    explore(eng)
    worlds = {w for (_, _, w) in m._nature}
    assert m.solved > 0 and m.fallbacks == 0
    sonar = m.theory.actions["sonar"]
    n_readings = len(sonar.params[0].sort.values)
    assert n_readings >= 30
    # likelihoods evaluated: at most 5 per world and action (the candidates), not one per reading
    per = len(m._lik) / (len(worlds) * len(m.theory.actions))
    assert per <= 5, per


def test_positive_cases_drop_zero_branches() -> None:
    """Θ(u, v, c, d) := if u = v then c elif abs(u - v) = 1 then d else 0 has three cases; for the
    likelihood axiom only the two of positive value are kept."""
    from dsctl import core as C

    prog = Loader().program(ROOT / "domains/robot/robot.golog")
    th = prog.theory
    (theta,) = th.defs.values()
    assert theta.body is not None
    cs = cases(theta.body)
    assert cs is not None and len(cs) == 3
    assert [isinstance(t, C.Const) and t.value == 0 for _, t in cs] == [False, False, True]
    ax = th.likelihood
    assert ax is not None and ax.value_var is not None
    body = simplify(positive_cases(ax.body, ax.value_var))

    def values_of_u(e: C.Expr) -> list[C.Expr]:
        here = []
        if isinstance(e, C.Cmp) and e.op == "=" and isinstance(e.left, C.Var) and e.left.var is ax.value_var:
            here.append(e.right)
        return here + [x for c in C.children(e) for x in values_of_u(c)]

    rhs = values_of_u(body)
    assert rhs and not any(isinstance(t, C.Const) and t.value == 0 for t in rhs)
    assert not any(isinstance(t, (C.IfTerm, C.DefCall)) for t in rhs)


def _corridor(n: int, folder: Path) -> object:
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import families

    return Loader().program(families.corridor(n, folder))


def test_exploration_work_is_linear_in_the_states() -> None:
    """Counting work, not time: the axioms evaluated (preconditions, likelihoods, successor
    states, formula tables) per explored state stay bounded as the corridor grows eightfold."""
    per_state = []
    for n in (10, 80):
        with tempfile.TemporaryDirectory() as d:
            eng = Engine(_corridor(n, Path(d)))  # type: ignore[arg-type]
            ch = explore(eng)
            m = eng.model
            assert eng.tables is not None
            work = len(m._poss) + len(m._lik) + len(m._do) + eng.tables.evaluations
            per_state.append(work / (ch.n_states + ch.n_transitions))
    assert per_state[1] <= 1.5 * per_state[0], per_state


def test_no_sort_of_readings_is_enumerated() -> None:
    """The grid's sensor reads a pair of coordinates: (k + 6)^2 readings, of which a world makes at
    most nine possible. The grounded model finds them and their oi classes without building every
    instance or every ground action (the reference does both), and gives the reference's chain."""
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import families

    with tempfile.TemporaryDirectory() as d:
        prog = Loader().program(families.grid(6, Path(d)))
        eng = Engine(prog, exact=True)
        m = eng.model
        assert isinstance(m, GroundModel)
        chain = explore(eng)
        assert m._all is None, "every ground action was built"
        assert not any(name == "sense" for name, _ in m._inst), "the sensor's instances were enumerated"
        assert m.solved > 0 and m.fallbacks == 0
        reference = explore(Engine(prog, exact=True, reference=True))
        assert _shape(chain) == _shape(reference)
