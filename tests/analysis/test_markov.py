"""markov.reach and markov.expected_reward against brute force, and on chains with closed forms.

Brute force: every memoryless deterministic policy of a small random MDP (rational probabilities),
each policy's Markov chain solved exactly by a dense Gauss-Jordan elimination written here
(independent of markov.py); the minimum/maximum over policies is the optimum, because memoryless
deterministic strategies are optimal for reachability and for total rewards until absorption.
Expected rewards are infinite where absorption is not certain (Storm's convention for R[F ...]).

Hand-derived cases: geometric retry (1/p attempts), a noisy toggle with a choice of a reliable slow
switch, gambler's ruin (fair: i/N and i(N-i) for every strategy; subfair: bold play), and a long
gambler's-ruin chain that takes the sparse float solver.

The export formats (PRISM, DRN, DOT) are checked here too, as text; tests/analysis/test_storm.py checks them
with Storm.
"""

from __future__ import annotations

import itertools
import math
import re
import shutil
import subprocess
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from dsctl.analysis.markov import INF, MDP, Number, expected_reward, max_reach_float, max_reach_small, reach
from dsctl.numbers import RATIONALS
from tests.conftest import ROBOT

SETTINGS = settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
MAX_POLICIES = 64


# ---------------------------------------------------------------- random MDPs


@st.composite
def mdps(draw: st.DrawFn, *, targets_absorbing: bool = True, max_states: int = 8) -> tuple[MDP, set[int]]:
    """A random MDP of 2..max_states states, each with 0 (absorbing) to 3 choices of 1..3 outcomes with
    rational probabilities (some outcomes of probability 0, some successors repeated), rewards 0 or 1,
    at most MAX_POLICIES memoryless policies; and a set of targets (absorbing ones if asked)."""
    n = draw(st.integers(2, max_states))
    targets = draw(st.sets(st.integers(0, n - 1), max_size=3))
    choices: list[list[tuple[list[tuple[int, Number]], int]]] = []
    policies = 1
    for s in range(n):
        if targets_absorbing and s in targets:
            choices.append([])
            continue
        top = max(k for k in (1, 2, 3) if policies * k <= MAX_POLICIES)
        k = draw(st.integers(0, top))
        policies *= max(k, 1)
        chs: list[tuple[list[tuple[int, Number]], int]] = []
        for _ in range(k):
            m = draw(st.integers(1, 3))
            ws = [draw(st.integers(1, 4))] + [draw(st.integers(0, 4)) for _ in range(m - 1)]
            ts = [draw(st.integers(0, n - 1)) for _ in range(m)]
            total = sum(ws)
            chs.append(([(t, Fraction(w, total)) for t, w in zip(ts, ws)], draw(st.integers(0, 1))))
        choices.append(chs)
    return MDP(choices), targets


def to_float(mdp: MDP) -> MDP:
    return MDP([[([(t, float(p)) for t, p in succ], r) for succ, r in chs] for chs in mdp.choices])


def first_choices(mdp: MDP) -> MDP:
    return MDP([chs[:1] for chs in mdp.choices])


# ---------------------------------------------------------------- brute force


def gauss(a: list[list[Fraction]], b: list[Fraction]) -> list[Fraction]:
    """Solve a x = b (a non-singular), dense Gauss-Jordan in rationals."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for c in range(n):
        piv = next(r for r in range(c, n) if m[r][c] != 0)
        m[c], m[piv] = m[piv], m[c]
        inv = 1 / m[c][c]
        m[c] = [v * inv for v in m[c]]
        for r in range(n):
            if r != c and m[r][c] != 0:
                f = m[r][c]
                m[r] = [v - f * w for v, w in zip(m[r], m[c])]
    return [m[i][n] for i in range(n)]


def policy_rows(mdp: MDP, pol: tuple[int, ...]) -> list[dict[int, Fraction]]:
    rows = []
    for s, chs in enumerate(mdp.choices):
        row: dict[int, Fraction] = {}
        if chs:
            for t, p in chs[pol[s]][0]:
                assert isinstance(p, Fraction)  # the brute force is exact
                if p:
                    row[t] = row.get(t, Fraction(0)) + p
        rows.append(row)
    return rows


def backward(rows: list[dict[int, Fraction]], start: set[int], stop: set[int]) -> set[int]:
    """The states with a path into ``start`` that does not pass through ``stop`` before."""
    seen = set(start)
    changed = True
    while changed:
        changed = False
        for s, row in enumerate(rows):
            if s not in seen and s not in stop and any(t in seen for t in row):
                seen.add(s)
                changed = True
    return seen


def bf_reach(mdp: MDP, pol: tuple[int, ...], targets: set[int]) -> list[Fraction]:
    """P(eventually a target) in the chain of ``pol``: a target counts when it is reached."""
    rows = policy_rows(mdp, pol)
    pos = backward(rows, set(targets), set(targets))
    unknown = sorted(pos - set(targets))
    x = [Fraction(0)] * mdp.n
    for t in targets:
        x[t] = Fraction(1)
    if unknown:
        idx = {s: i for i, s in enumerate(unknown)}
        a = [[Fraction(int(i == j)) for j in range(len(unknown))] for i in range(len(unknown))]
        b = [Fraction(0)] * len(unknown)
        for s in unknown:
            for t, p in rows[s].items():
                if t in targets:
                    b[idx[s]] += p
                elif t in idx:
                    a[idx[s]][idx[t]] -= p
        for s, v in zip(unknown, gauss(a, b)):
            x[s] = v
    return x


def bf_reward(mdp: MDP, pol: tuple[int, ...], absorbing: set[int]) -> list[Fraction | float]:
    """Expected reward until ``absorbing`` in the chain of ``pol``; infinite unless absorbed surely."""
    rows = policy_rows(mdp, pol)
    can = backward(rows, set(absorbing), set(absorbing))
    bad = set(range(mdp.n)) - can
    may_fail = backward(rows, bad, set(absorbing))
    sure = sorted(set(range(mdp.n)) - may_fail - set(absorbing))
    x: list[Fraction | float] = [INF] * mdp.n
    for s in absorbing:
        x[s] = Fraction(0)
    if sure:
        idx = {s: i for i, s in enumerate(sure)}
        a = [[Fraction(int(i == j)) for j in range(len(sure))] for i in range(len(sure))]
        b = [Fraction(mdp.choices[s][pol[s]][1]) for s in sure]
        for s in sure:
            for t, p in rows[s].items():
                if t in idx:
                    a[idx[s]][idx[t]] -= p
                else:
                    assert t in absorbing
        for s, v in zip(sure, gauss(a, b)):
            x[s] = v
    return x


def all_policies(mdp: MDP) -> list[tuple[int, ...]]:
    return list(itertools.product(*[range(len(c)) if c else (0,) for c in mdp.choices]))


def optimum(vectors: list[list], mode: str) -> list:
    pick = min if mode == "min" else max
    return [pick(v[s] for v in vectors) for s in range(len(vectors[0]))]


def close(a: float | Fraction, b: float | Fraction, tol: float = 1e-9) -> bool:
    a, b = float(a), float(b)
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def assert_exact(got: list, want: list, what: str) -> None:
    for s, (g, w) in enumerate(zip(got, want)):
        assert g == w, f"{what}: state {s}: markov {g}, brute force {w}"
        if w != INF:
            assert isinstance(g, RATIONALS), f"{what}: state {s}: {g!r} is not exact"


def assert_close(got: list, want: list, what: str) -> None:
    for s, (g, w) in enumerate(zip(got, want)):
        assert close(float(g), float(w)), f"{what}: state {s}: markov {g}, expected {w}"


def check_reach(mdp: MDP, targets: set[int], mode: str) -> None:
    """markov.reach in ``mode`` against brute force, exactly and in floats."""
    if mode == "dtmc":
        det = first_choices(mdp)
        want = bf_reach(det, (0,) * mdp.n, targets)
        assert_exact(reach(det, targets, "dtmc", exact=True), want, "P (chain)")
        assert_close(reach(to_float(det), targets, "dtmc", exact=False), want, "P (chain, floats)")
        pol = all_policies(mdp)[-1]
        assert_exact(
            reach(mdp, targets, "dtmc", exact=True, policy=list(pol)), bf_reach(mdp, pol, targets), "P (a fixed policy)"
        )
        return
    want = optimum([bf_reach(mdp, p, targets) for p in all_policies(mdp)], mode)
    assert_exact(reach(mdp, targets, mode, exact=True), want, f"P{mode}")
    assert_close(reach(to_float(mdp), targets, mode, exact=False), want, f"P{mode} (floats)")


def check_reward(mdp: MDP, absorbing: set[int], mode: str) -> None:
    """markov.expected_reward in ``mode`` against brute force, exactly and in floats."""
    if mode == "dtmc":
        det = first_choices(mdp)
        want = bf_reward(det, (0,) * mdp.n, absorbing)
        assert_exact(expected_reward(det, absorbing, "dtmc", exact=True), want, "R (chain)")
        assert_close(expected_reward(to_float(det), absorbing, "dtmc", exact=False), want, "R (chain, floats)")
        return
    want = optimum([bf_reward(mdp, p, absorbing) for p in all_policies(mdp)], mode)
    assert_exact(expected_reward(mdp, absorbing, mode, exact=True), want, f"R{mode}")
    assert_close(expected_reward(to_float(mdp), absorbing, mode, exact=False), want, f"R{mode} (floats)")


def absorbing_states(mdp: MDP) -> set[int]:
    return {s for s, c in enumerate(mdp.choices) if not c}


# Regressions: the smallest counterexamples hypothesis found against the first markov.py (shrunk by hand).
# Each property test runs them first (``@example``), whatever the random examples.
HALF = Fraction(1, 2)

PMIN_COUNTEREXAMPLE = (
    MDP(
        [
            [],  # 0: the target
            [([(0, Fraction(1))], 0), ([(1, Fraction(1))], 0)],  # 1: to the target, or stay forever
            [([(0, Fraction(1))], 0), ([(0, HALF), (1, HALF)], 0)],  # 2: to the target, or a gamble on 1
        ]
    ),
    {0},
)  # Pmin(2) = 1/2 (the gamble, then stay); markov says 1

PMAX_COUNTEREXAMPLE = (
    MDP(
        [
            [],  # 0: absorbing, not a target
            [],  # 1: the target
            [([(0, HALF), (1, HALF)], 0), ([(1, Fraction(1))], 0)],  # 2: a gamble, or the target surely
        ]
    ),
    {1},
)  # Pmax(2) = 1; markov says 1/2

TARGET_WITH_CHOICES = (
    MDP(
        [
            [([(1, Fraction(1))], 1)],  # 0: one action to the target
            [([(2, Fraction(1))], 0)],  # 1: the target, which moves on to 2
            [],  # 2: absorbing, not a target
        ]
    ),
    {1},
)  # P(F {1}) = [1, 1, 0], R until {1} = [1, 0, inf]; markov: P = [0, 0, 0], R = [inf, 0, inf]

ALL_MODES = ["dtmc", "min", "max"]


# ---------------------------------------------------------------- properties


@pytest.mark.parametrize("mode", ALL_MODES)
@SETTINGS
@given(case=mdps())
@example(case=PMIN_COUNTEREXAMPLE)
@example(case=PMAX_COUNTEREXAMPLE)
def test_reach_matches_brute_force(mode: str, case: tuple[MDP, set[int]]) -> None:
    """Absorbing targets (as in dsctl's chains: terminated, stuck, unexplored)."""
    mdp, targets = case
    check_reach(mdp, targets, mode)


@pytest.mark.parametrize("mode", ALL_MODES)
@SETTINGS
@given(case=mdps())
def test_expected_reward_matches_brute_force(mode: str, case: tuple[MDP, set[int]]) -> None:
    """Until the absorbing targets; states without choices outside them are never absorbed."""
    mdp, targets = case
    check_reward(mdp, targets, mode)


@pytest.mark.parametrize("mode", ALL_MODES)
@SETTINGS
@given(case=mdps())
def test_expected_reward_all_absorbing(mode: str, case: tuple[MDP, set[int]]) -> None:
    """Until any state without choices (dsctl's use: terminated, stuck and unexplored together)."""
    mdp, _ = case
    check_reward(mdp, absorbing_states(mdp), mode)


@SETTINGS
@given(mdps())
def test_min_below_max_and_values_in_range(case: tuple[MDP, set[int]]) -> None:
    mdp, targets = case
    lo = reach(mdp, targets, "min", exact=True)
    hi = reach(mdp, targets, "max", exact=True)
    for s in range(mdp.n):
        assert 0 <= lo[s] <= hi[s] <= 1
        if s in targets:
            assert lo[s] == 1
    absorbing = absorbing_states(mdp)
    rlo = expected_reward(mdp, absorbing, "min", exact=True)
    rhi = expected_reward(mdp, absorbing, "max", exact=True)
    for s in range(mdp.n):
        assert 0 <= rlo[s] <= rhi[s]


@pytest.mark.parametrize("mode", ALL_MODES)
@SETTINGS
@given(case=mdps(targets_absorbing=False))
@example(case=TARGET_WITH_CHOICES)
def test_reach_targets_with_choices(mode: str, case: tuple[MDP, set[int]]) -> None:
    """Targets that have choices of their own: reaching them is what counts, not what follows."""
    mdp, targets = case
    check_reach(mdp, targets, mode)


@pytest.mark.parametrize("mode", ALL_MODES)
@SETTINGS
@given(case=mdps(targets_absorbing=False))
@example(case=TARGET_WITH_CHOICES)
def test_expected_reward_absorbing_set_with_choices(mode: str, case: tuple[MDP, set[int]]) -> None:
    mdp, targets = case
    check_reward(mdp, targets, mode)


@pytest.mark.parametrize("exact", [True, False])
def test_pmin_counterexample(exact: bool) -> None:
    """markov solved each policy with the policy's own choices in the value-0 states (Prob0E) and set
    them to 0 only afterwards, so their predecessors kept values computed from the wrong choice."""
    mdp, targets = PMIN_COUNTEREXAMPLE
    assert reach(mdp if exact else to_float(mdp), targets, "min", exact=exact)[2] == HALF


@pytest.mark.parametrize("exact", [True, False])
def test_pmax_counterexample(exact: bool) -> None:
    """Choice 1 reaches the target surely. markov said 1/2, the value of choice 0, which the initial
    policy picks (both choices are at distance 1): it added the Prob1E states to the targets, but counted
    a target as reached only when no path through it missed the targets, and never improved there."""
    mdp, targets = PMAX_COUNTEREXAMPLE
    assert reach(mdp if exact else to_float(mdp), targets, "max", exact=exact)[2] == 1


def test_pmax_counterexample_other_order() -> None:
    """With the sure choice first, the initial policy is already optimal and markov is right."""
    mdp0, targets = PMAX_COUNTEREXAMPLE
    a, b, c = mdp0.choices
    mdp = MDP([a, b, [c[1], c[0]]])
    assert reach(mdp, targets, "max", exact=True) == [0, 1, 1]
    assert reach(mdp, targets, "min", exact=True) == [0, 1, HALF]


def test_target_with_choices_counterexample() -> None:
    """almost_surely followed paths through the targets: a target with choices was not reached."""
    mdp, targets = TARGET_WITH_CHOICES
    for mode in ALL_MODES:
        assert reach(mdp, targets, mode, exact=True) == [1, 1, 0]
        assert expected_reward(mdp, targets, mode, exact=True) == [1, 0, INF]


# ---------------------------------------------------------------- hand-derived cases


def geometric(p: Fraction) -> MDP:
    """Try until success: 0 --try--> 1 (done) with p, else back to 0."""
    return MDP([[([(1, p), (0, 1 - p)], 1)], []])


@pytest.mark.parametrize("p", [Fraction(1, 2), Fraction(1, 3), Fraction(9, 10), Fraction(1, 1000)])
def test_geometric_retry(p: Fraction) -> None:
    m = geometric(p)
    assert reach(m, {1}, "dtmc", exact=True) == [1, 1]
    assert expected_reward(m, {1}, "dtmc", exact=True) == [1 / p, 0]
    assert close(expected_reward(to_float(m), {1}, "dtmc")[0], float(1 / p))


def noisy_toggle(p: Fraction) -> MDP:
    """A switch, off (0) or on (1); the program toggles it until it is on, then stops (2). A noisy
    toggle flips it with probability p; a reliable one takes two actions (via 3) but always works."""
    return MDP(
        [
            [([(1, p), (0, 1 - p)], 1), ([(3, Fraction(1))], 1)],  # off: noisy toggle, or the slow one
            [([(2, Fraction(1))], 0)],  # on: stop
            [],
            [([(1, Fraction(1))], 1)],
        ]
    )


@pytest.mark.parametrize("p", [Fraction(1, 4), Fraction(1, 2), Fraction(2, 3), Fraction(1, 1)])
def test_noisy_toggle(p: Fraction) -> None:
    m = noisy_toggle(p)
    assert reach(m, {2}, "min", exact=True)[0] == 1
    assert expected_reward(m, {2}, "min", exact=True)[0] == min(2, 1 / p)
    assert expected_reward(m, {2}, "max", exact=True)[0] == max(2, 1 / p)
    assert close(expected_reward(to_float(m), {2}, "min")[0], float(min(Fraction(2), 1 / p)))
    # the random strategy of dsctl: halves of each
    half = Fraction(1, 2)
    rnd = MDP(
        [
            [([(1, half * p), (0, half * (1 - p)), (3, half)], 1)],
            [([(2, Fraction(1))], 0)],
            [],
            [([(1, Fraction(1))], 1)],
        ]
    )
    # E = 1 + (1-p)/2 E + 1/2 * 1  ->  E = 3 / (1 + p)
    assert expected_reward(rnd, {2}, "dtmc", exact=True)[0] == 3 / (1 + p)


def test_noisy_toggle_that_can_break() -> None:
    """The noisy toggle breaks the switch (4, stuck) with probability 1/10 a try; the slow one never does."""
    q = Fraction(1, 10)
    m = MDP(
        [
            [([(1, Fraction(1, 2)), (0, Fraction(1, 2) - q), (4, q)], 1), ([(3, Fraction(1))], 1)],
            [([(2, Fraction(1))], 0)],
            [],
            [([(1, Fraction(1))], 1)],
            [],
        ]
    )
    # noisy: P(on) = (1/2) / (1/2 + q) = 5/6; slow: 1
    assert reach(m, {2}, "min", exact=True)[0] == Fraction(5, 6)
    assert reach(m, {2}, "max", exact=True)[0] == 1  # markov said 5/6: the noisy toggle comes first
    assert reach(m, {4}, "max", exact=True)[0] == Fraction(1, 6)
    assert reach(m, {4}, "min", exact=True)[0] == 0
    # the noisy strategy may end stuck: its reward until {on} is infinite, so Rmax is; Rmin is the slow 2
    assert expected_reward(m, {2}, "max", exact=True)[0] == INF
    assert expected_reward(m, {2}, "min", exact=True)[0] == 2
    # until any end: noisy E = 1 + (1/2 - q) E -> E = 1 / (1/2 + q) = 5/3 < 2
    assert expected_reward(m, {2, 4}, "min", exact=True)[0] == Fraction(5, 3)
    assert expected_reward(m, {2, 4}, "max", exact=True)[0] == 2


def gamblers_ruin(n: int, p: Fraction, *, stakes: bool = False) -> MDP:
    """Capital 0..n, absorbing at 0 and n; win a stake with probability p. With ``stakes`` the gambler
    chooses any stake from 1 to min(i, n - i), else always 1."""
    q = 1 - p
    chs: list[list[tuple[list[tuple[int, Number]], int]]] = [[]]
    for i in range(1, n):
        top = min(i, n - i) if stakes else 1
        chs.append([([(i + k, p), (i - k, q)], 1) for k in range(1, top + 1)])
    chs.append([])
    return MDP(chs)


def ruin_win(i: int, n: int, p: Fraction) -> Fraction:
    if p == Fraction(1, 2):
        return Fraction(i, n)
    r = (1 - p) / p
    return (1 - r**i) / (1 - r**n)


def ruin_duration(i: int, n: int, p: Fraction) -> Fraction:
    if p == Fraction(1, 2):
        return Fraction(i * (n - i))
    q = 1 - p
    return Fraction(i) / (q - p) - Fraction(n) / (q - p) * ruin_win(i, n, p)


@pytest.mark.parametrize("p", [Fraction(1, 2), Fraction(2, 5), Fraction(3, 4)])
def test_gamblers_ruin_closed_form(p: Fraction) -> None:
    n = 10
    m = gamblers_ruin(n, p)
    win = reach(m, {n}, "dtmc", exact=True)
    dur = expected_reward(m, {0, n}, "dtmc", exact=True)
    assert win == [ruin_win(i, n, p) for i in range(n + 1)]
    assert dur == [ruin_duration(i, n, p) for i in range(n + 1)]
    fwin = reach(to_float(m), {n}, "dtmc")
    assert all(close(a, float(b)) for a, b in zip(fwin, win))


def test_gamblers_ruin_fair_every_strategy() -> None:
    """A fair game is a martingale: every strategy wins with probability i/N."""
    n = 8
    m = gamblers_ruin(n, Fraction(1, 2), stakes=True)
    want = [Fraction(i, n) for i in range(n + 1)]
    assert reach(m, {n}, "min", exact=True) == want
    assert reach(m, {n}, "max", exact=True) == want
    # timid play is the longest game (i(N-i)); bold play from 4 takes one bet
    assert expected_reward(m, {0, n}, "max", exact=True)[4] == 16
    assert expected_reward(m, {0, n}, "min", exact=True)[4] == 1


def test_gamblers_ruin_subfair_bold_play() -> None:
    """Subfair (p = 1/3), N = 4: bold play is optimal (Dubins and Savage); timid play is the worst."""
    p = Fraction(1, 3)
    m = gamblers_ruin(4, p, stakes=True)
    # bold: from 2 stake 2; from 1 stake 1 (to 2); from 3 stake 1 (to 4, or back to 2)
    assert reach(m, {4}, "max", exact=True) == [0, p * p, p, p + (1 - p) * p, 1]
    assert reach(m, {4}, "min", exact=True) == [ruin_win(i, 4, p) for i in range(5)]


def test_gamblers_ruin_long_chain_sparse_solver() -> None:
    """500 states take markov's sparse float solver; exact elimination agrees with the closed form."""
    n, p = 500, Fraction(1, 2)
    m = gamblers_ruin(n, p)
    fm = to_float(m)
    win = reach(fm, {n}, "dtmc")
    dur = expected_reward(fm, {0, n}, "dtmc")
    for i in (1, 137, 250, 499):
        assert close(win[i], i / n, 1e-8)
        assert close(dur[i], i * (n - i), 1e-8)
    ex = reach(m, {n}, "dtmc", exact=True)
    assert ex[137] == Fraction(137, n)
    assert expected_reward(m, {0, n}, "dtmc", exact=True)[250] == 250 * 250


def test_not_absorbed_is_infinite() -> None:
    """A loop without reward still never ends: infinite, as in Storm."""
    m = MDP([[([(0, Fraction(1, 2)), (1, Fraction(1, 2))], 0), ([(0, Fraction(1))], 0)], []])
    assert expected_reward(m, {1}, "min", exact=True)[0] == 0
    assert expected_reward(m, {1}, "max", exact=True)[0] == INF
    assert reach(m, {1}, "min", exact=True)[0] == 0
    assert reach(m, {1}, "max", exact=True)[0] == 1


# ---------------------------------------------------------------- the robot, exactly


def robot_chain(exact: bool, name: str = "robot.golog"):
    from dsctl.analysis.chain import explore
    from dsctl.lang.loader import Loader
    from dsctl.semantics.engine import Engine

    return explore(Engine(Loader().program(ROBOT / name), exact=exact))


@pytest.fixture(scope="module")
def robot_exact():
    return robot_chain(True)


def test_robot_expected_actions(robot_exact) -> None:
    from dsctl.analysis.statistics import analyse

    an = analyse(robot_exact, hl=False)
    assert an.termination == 1 and an.stuck == 0
    assert an.expected_actions == Fraction(84551781961, 4723367936)
    fl = analyse(robot_chain(False), hl=False)
    assert close(fl.expected_actions, 84551781961 / 4723367936)  # type: ignore[arg-type]


# ---------------------------------------------------------------- export (text only; Storm in test_storm.py)


def test_prism_text(robot_exact) -> None:
    from dsctl.output.export import to_prism
    from dsctl.output.export.explicit import with_final_worlds

    text = to_prism(robot_exact)
    # written with a terminated state of each final world (issue 17, item 7)
    ch, ends = with_final_worlds(robot_exact)
    assert len(ends) == 4 and len(ch.states) == len(robot_exact.states) + 4
    assert text.startswith("// dsctl export of robot.golog")
    assert "\ndtmc\n" in text
    assert f"s : [0..{len(ch.states) - 1}] init 0;" in text
    cmds = re.findall(r"^  \[(\w*)\] s=(\d+) -> (.*); //", text, re.M)
    assert len(cmds) == len(ch.states)  # one command per state: a chain, absorbing states loop
    assert {int(s) for _, s, _ in cmds} == set(range(len(ch.states)))
    for _, s, upd in cmds:
        total = sum(Fraction(p) for p, _ in re.findall(r"([\d/]+):\(s'=(\d+)\)", upd))
        assert total == 1, f"state {s}"
    acts = sum(1 for lab, _, _ in cmds if lab == "act")
    assert acts == sum(r for chs in ch.mdp().choices for _, r in chs)
    assert re.search(r'label "terminated" = s=1 \| ', text) and 'label "stuck" = s=2;' in text
    for t, w in ends.items():
        assert re.search(rf'label "Loc_{w.atom_list()[0][4:-1]}" = s={t};', text)
    assert 'label "unexplored" = false;' in text
    assert 'rewards "actions"\n  [act] true : 1;\nendrewards' in text


def test_prism_float_numbers_round_trip() -> None:
    from dsctl.output.export import mdp_to_prism, number

    for x in (0.1, 1 / 3, 1e-05, 0.9999999999999999, 2.5e-300):
        assert float(number(x)) == x
    assert number(Fraction(3, 7)) == "3/7" and number(Fraction(4, 2)) == "2" and number(1.0) == "1"
    m = MDP([[([(1, 1 / 3), (0, 2 / 3)], 1), ([(1, 1.0)], 0)], []])
    text = mdp_to_prism(m, {"goal": {1}})
    assert "\nmdp\n" in text
    assert f"  [act] s=0 -> {2 / 3!r}:(s'=0) + {1 / 3!r}:(s'=1); // choice 0" in text
    assert "  [] s=0 -> 1:(s'=1); // choice 1" in text
    assert "  [] s=1 -> 1:(s'=1); // absorbing" in text
    assert 'label "goal" = s=1;' in text


def test_drn_text(robot_exact) -> None:
    from dsctl.output.export import to_drn
    from dsctl.output.export.explicit import with_final_worlds

    text = to_drn(robot_exact)
    ch, _ = with_final_worlds(robot_exact)  # a terminated state of each final world too
    lines = text.splitlines()
    assert "@type: DTMC" in lines
    i = lines.index("@parameters")
    assert lines[i + 1] == ""
    assert lines[lines.index("@reward_models") + 1] == "actions"
    assert lines[lines.index("@nr_states") + 1] == str(len(ch.states))
    assert lines[lines.index("@nr_choices") + 1] == str(len(ch.states))
    states = [ln for ln in lines if ln.startswith("state ")]
    assert (
        states[0] == "state 0 [0] init" and states[1] == "state 1 [0] terminated" and states[2] == "state 2 [0] stuck"
    )
    assert [int(ln.split()[1]) for ln in states] == list(range(len(ch.states)))
    assert all(re.fullmatch(r"\t\t\d+ : \d+(/\d+)?", ln) for ln in lines if ln.startswith("\t\t"))


def test_dot_text(robot_exact, tmp_path: Path) -> None:
    from dsctl.output.export import export

    ch = robot_exact
    text = export(ch, "dot")
    assert 'digraph "robot.golog" {' in text
    assert 's1 [label="terminated", shape=doublecircle' in text
    assert re.search(r's5 \[label="5: Loc\(1\) \| \{Loc\(1\), Loc\(2\), Loc\(3\)\}\\nrobot\.golog:\d+:\d+"\]', text)
    assert re.search(r's4 -> s5 \[label="move\(-1, -2\) 0\.2"\];', text)
    assert text.count(" -> ") == ch.n_transitions
    # balanced quotes on every line: labels are escaped
    for ln in text.splitlines():
        assert len(re.findall(r'(?<!\\)"', ln)) % 2 == 0, ln
    graphviz_parses(text, tmp_path)


def graphviz_parses(text: str, tmp_path: Path) -> None:
    """Graphviz reads the text (``nop`` parses without a layout; else ``dot``), when it is installed."""
    f = tmp_path / "graph.dot"
    f.write_text(text, encoding="utf-8")
    nop, dot = shutil.which("nop"), shutil.which("dot")
    if nop is not None:
        subprocess.run([nop, str(f)], check=True, timeout=60, stdout=subprocess.DEVNULL)
    elif dot is not None:
        subprocess.run([dot, "-Tcanon", "-o", str(tmp_path / "graph.canon"), str(f)], check=True, timeout=120)


def test_dot_escapes() -> None:
    from dsctl.output.export.dot import _q

    assert _q('a "b" \\ c\nd') == '"a \\"b\\" \\\\ c\\nd"'


CHOICE_PROGRAM = f"""theory "{ROBOT / "robot.bat"}";
sonar();
(move(-1) | move(1)); sonar();
while ¬Know(∃x (Loc(x) ∧ x ≤ 2)) do move(-1); sonar() done;
?(Know(∃x (Loc(x) ∧ x ≥ 1)))
"""


def test_export_program_with_choices(tmp_path: Path) -> None:
    """A program with choices is an mdp: a command per option, a point per option in DOT."""
    from dsctl.analysis.chain import explore
    from dsctl.lang.loader import Loader
    from dsctl.output.export import to_dot, to_drn, to_prism
    from dsctl.output.export.explicit import with_final_worlds
    from dsctl.semantics.engine import Engine

    f = tmp_path / "choice.golog"
    f.write_text(CHOICE_PROGRAM, encoding="utf-8")
    ch = explore(Engine(Loader().program(f), exact=True))
    assert not ch.deterministic
    prism = to_prism(ch)
    assert "\nmdp\n" in prism
    ends = with_final_worlds(ch)[1]  # a terminated state of each final world, absorbing
    assert ends and prism.count(" -> ") == sum(max(len(ts), 1) for ts in ch.trans) + len(ends)
    assert "@type: MDP" in to_drn(ch)
    dot = to_dot(ch)
    several = [s for s, ts in enumerate(ch.trans) if len(ts) > 1]
    assert several and all(f"c{s}_1 [shape=point" in dot for s in several)
    assert "stuck" in dot
    graphviz_parses(dot, tmp_path)


def test_export_unknown_format(robot_exact) -> None:
    from dsctl.output.export import export

    with pytest.raises(ValueError, match="unknown export format"):
        export(robot_exact, "json")


# ---------------------------------------------------------------- the completion bound's solvers


@SETTINGS
@given(case=mdps(max_states=10))
@example(case=PMAX_COUNTEREXAMPLE)
def test_max_reach_small_matches_reach(case: tuple[MDP, set[int]]) -> None:
    """The dense solver of small components against ``reach``'s maximum, with one target."""
    mdp, targets = case
    target = min(targets) if targets else 0
    got = max_reach_small(to_float(mdp), target)
    want = reach(mdp, {target}, "max", exact=True)
    assert_close(got, want, f"Pmax(F {target}) by the small solver")


@SETTINGS
@given(case=mdps(max_states=10))
@example(case=PMAX_COUNTEREXAMPLE)
def test_max_reach_float_matches_reach(case: tuple[MDP, set[int]]) -> None:
    """The per-component maximal reachability of the completion bound against ``reach``'s maximum."""
    mdp, targets = case
    assert_close(max_reach_float(to_float(mdp), targets), reach(mdp, targets, "max", exact=True), "Pmax per component")
