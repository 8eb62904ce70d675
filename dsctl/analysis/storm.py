"""``run --enumerate --solver storm``: the explored chain handed to Storm in memory (stormpy, the
optional GPL extra ``storm``), and Storm's answers in place of dsctl's.

Storm gets exactly what dsctl's own solver gets: the chain (a program without choices) or the
decision process the agent faces (``chain.quotient``: a program with choices, minimum and maximum
over the agent's strategies), states numbered as dsctl numbers them, absorbing states with a
self-loop, the labels "terminated", "stuck", "unexplored" and the reward model "actions". Storm
computes the termination, stuck and unexplored probabilities and the expected number of actions:
in floats with its sound solvers to an absolute precision of 1e-12, with ``--exact`` in exact
rationals. The rest of the analysis (length distribution, traces, high-level statistics) is dsctl's.
"""

from __future__ import annotations

import math
import sys
from dataclasses import replace
from typing import Any

from ..diagnostics import InputError, error
from ..numbers import ZERO, Rational, fraction_text, rational, rational_of_text
from .chain import Chain, quotient
from .markov import INF, MDP
from .statistics import Analysis, Interval

PRECISION = rational(1, 10**12)


def import_stormpy() -> Any:
    """stormpy, or a clear error saying how to get it."""
    try:
        import stormpy
    except ImportError as exc:  # also a broken install (missing shared libraries)
        raise InputError(
            error(
                "E015",
                f"--solver storm needs Storm's Python bindings (stormpy), which cannot be imported: {exc}",
                hint="pip install 'dsctl[storm]' (stormpy is GPL-licensed, so dsctl never requires it), "
                "or use --solver dsctl",
            )
        ) from None
    return stormpy


def storm_model(mdp: MDP, labels: dict[str, set[int]], exact: bool) -> Any:
    """``mdp`` as a sparse Storm model (a DTMC when every state has at most one choice)."""
    stormpy = import_stormpy()
    from stormpy import datastructures as ds
    from stormpy import models as sm

    vt = stormpy.Rational if exact else float
    conv = (lambda x: stormpy.Rational(fraction_text(rational(x)))) if exact else float
    det = all(len(c) <= 1 for c in mdp.choices)
    b = ds.SparseMatrixBuilder[vt](
        rows=0, columns=0, entries=0, force_dimensions=False, has_custom_row_grouping=not det, row_groups=0
    )
    rewards = []
    row = 0
    for s, chs in enumerate(mdp.choices):
        if not det:
            b.new_row_group(row)
        for succ, reward in chs or [([(s, 1)], 0)]:
            acc: dict[int, Any] = {}
            for t, p in succ:
                if p:
                    acc[t] = acc[t] + p if t in acc else p
            for t in sorted(acc):
                b.add_next_value(row, t, conv(acc[t]))
            rewards.append(conv(reward))
            row += 1
    matrix = b.build(row, mdp.n)
    labeling = sm.StateLabeling(mdp.n)
    for name, states in {"init": {0}, **labels}.items():
        labeling.add_label(name)
        for s in states:
            labeling.add_label_to_state(name, s)
    rew = sm.SparseRewardModel[vt](optional_state_action_reward_vector=rewards)
    comp = sm.SparseModelComponents[vt](
        transition_matrix=matrix, state_labeling=labeling, reward_models={"actions": rew}
    )
    return (sm.SparseDtmc if det else sm.SparseMdp)[vt](comp)


def _env(exact: bool) -> Any:
    if exact:
        return None
    import stormpy
    from stormpy import environments

    env = environments.sound()
    solver = env.solver()
    for sub in (solver.min_max(), solver.native()):
        sub.precision = stormpy.Rational(PRECISION)
        sub.relative_termination_criterion = False
    return env


def _value(v: object, exact: bool) -> Rational | float:
    if isinstance(v, float) or not exact:
        return float(v)  # type: ignore[arg-type]
    text = str(v)
    if text in ("inf", "infinity"):
        return INF
    limit = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # exact values of long runs have thousands of digits
    try:
        return rational_of_text(text)
    finally:
        sys.set_int_max_str_digits(limit)


STORM_NOTE = (
    "the termination, stuck and unexplored probabilities and the expected number of actions are Storm's; "
    "the queries, the misread probability and the bounds are dsctl's (--solver storm)"
)


class StormQueries:
    """Properties checked by Storm at the initial state of a model."""

    def __init__(self, model: Any, exact: bool):
        self.stormpy = import_stormpy()
        self.model, self.exact, self.env = model, exact, _env(exact)

    def value(self, prop: str) -> Rational | float:
        formula = self.stormpy.parse_properties(prop)[0]
        res = self.stormpy.model_checking(self.model, formula, environment=self.env, only_initial_states=True)
        return _value(res.get_value(0), self.exact)


def solve_with_storm(chain: Chain, an: Analysis) -> Analysis:
    """``an`` with Storm's termination, stuck and unexplored probabilities and expected actions."""
    det = chain.deterministic
    if det:
        mdp, frontier = chain.mdp(), set(chain.frontier)
    else:
        mdp, _, frontier = quotient(chain)
    labels = {"terminated": {chain.term}, "stuck": {chain.stuck}, "unexplored": frontier}
    q = StormQueries(storm_model(mdp, labels, chain.exact), chain.exact)
    zero: Rational | float = ZERO if chain.exact else 0.0

    def prob(label: str) -> Any:
        if det:
            return q.value(f'P=? [F "{label}"]')
        return Interval(q.value(f'Pmin=? [F "{label}"]'), q.value(f'Pmax=? [F "{label}"]'))

    end = '("terminated" | "stuck" | "unexplored")' if frontier else '("terminated" | "stuck")'
    expected: Any
    if frontier:
        expected = None  # unknown, as dsctl says in its notes
    elif det:
        # Storm's expected reward is infinite where the end is not reached almost surely
        reach = q.value(f"P=? [F {end}]")
        expected = q.value(f'R{{"actions"}}=? [F {end}]') if reach == 1 or not chain.exact else None
        if isinstance(expected, float) and math.isinf(expected):
            expected = None
    else:
        expected = Interval(q.value(f'R{{"actions"}}min=? [F {end}]'), q.value(f'R{{"actions"}}max=? [F {end}]'))
    return replace(
        an,
        termination=prob("terminated"),
        stuck=prob("stuck"),
        unexplored=prob("unexplored") if frontier else zero,
        expected_actions=expected,
        solver="storm",
        notes=[*an.notes, STORM_NOTE],
    )


__all__ = ["import_stormpy", "storm_model", "solve_with_storm", "StormQueries"]
