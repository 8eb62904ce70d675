"""A lower bound on the expected actions of *any* program with a program's goal, from the low-level
theory exported as a POMDP and Storm's belief-discretisation model checker (``stormpy.pomdp``, part
of the optional GPL extra ``storm``; never required).

The POMDP (kept simple, and documented in docs/cli.md, ``dsctl optimize``):

* a state is a true world, the oi class of the last action (what the agent observed; "start" at
  first) and a phase; an extra first state draws the initial world from the initial belief;
* the agent's actions are the ground agent actions (nature's arguments left out); in each state
  nature picks an instance with its likelihood; an action no instance of which is possible leads to
  an absorbing state that never reaches the goal;
* the observation of a state is the oi class of the action that led to it;
* each agent action costs 1;
* the goal is a sequence of conditions on the true world, reached in order (the phase counts those
  reached): for a high-level program that is a sequence of actions, the mapped high-level state
  after each action (every mapped atom as the high-level state says); for a low-level program, the
  φ of each top-level loop ``while ¬Know(φ)``.

Every program that ends knowing its goal (at θ = 1 what is known is true) passes through those
conditions in order, and it is a strategy of the POMDP that sees what the agent sees. So the
minimum expected cost to reach the last phase (Rmin) is at most any such program's expected actions;
the discretisation's value is below that minimum (Storm: "a lower bound for minimization"). The bound
ignores that the program must also *know* each condition, so it may be far below what any program
can reach.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

from .. import core as C
from ..diagnostics import DsctlError
from ..semantics.model import Model
from ..semantics.world import World
from .optimize import LowerBound

RESOLUTION = 4
MAX_POMDP_STATES = 100_000
MAX_AGENT_ACTIONS = 1_000


def _goal_phases(program: C.ProgramDef) -> tuple[list[Callable[[World], bool]], list[str], Model] | str:
    """The goal conditions of ``program`` over its low-level worlds, or why there are none."""
    if program.mapping is not None:
        m = program.mapping
        low = Model(m.low)
        high = Model(m.high)
        parts = program.main.parts if isinstance(program.main, C.PSeq) else (program.main,)
        if not all(isinstance(p, C.PAction) for p in parts):
            return "the high-level program is not a sequence of actions"
        init = high.initial_belief()
        if len(init) != 1:
            return "the high-level initial state is not known"
        from .verify.isomorphism import atom_str, ground_hl_atoms

        atoms = ground_hl_atoms(m.high)
        h = init[0][0]
        goals: list[Callable[[World], bool]] = []
        names: list[str] = []
        for p in parts:
            assert isinstance(p, C.PAction)
            args = tuple(high.ev.ev(a, {}, h) for a in p.args)
            g = high.ground(p.action, args)
            h = high.do(g, h)
            want = [(f, args, args in h.ext(f.name)) for f, args in atoms]

            goals.append(_mapped_goal(low, m, want))
            names.append(" ∧ ".join(("" if t else "¬") + f"m({atom_str(f, a)})" for f, a, t in want))
        return goals, names, low
    low = Model(program.theory)
    parts = program.main.parts if isinstance(program.main, C.PSeq) else (program.main,)
    goals = []
    names = []
    for p in parts:
        if isinstance(p, C.PWhile) and isinstance(p.cond, C.NotF) and isinstance(p.cond.arg, C.Know):
            phi = p.cond.arg.arg

            goals.append(_holds_goal(low, phi))
            names.append(_source_text(program, phi.span) or f"the exit condition of loop {len(goals)}")
    if not goals:
        return "the program has no top-level loop while ¬Know(φ) to read a goal from"
    return goals, names, low


def _mapped_goal(low: Model, m: C.MappingDef, want: list[Any]) -> Callable[[World], bool]:
    """Every mapped atom in the low-level world as the high-level state says (True/False per atom)."""

    def goal(w: World) -> bool:
        return all(
            low.ev.holds(m.fluents[f.name].formula, dict(zip(m.fluents[f.name].params, a)), w) == t for f, a, t in want
        )

    return goal


def _holds_goal(low: Model, phi: C.Expr) -> Callable[[World], bool]:
    def goal(w: World) -> bool:
        return bool(low.ev.holds(phi, {}, w))

    return goal


def _source_text(program: C.ProgramDef, span: Any) -> str | None:
    if span is None or program.sources is None:
        return None
    text = program.sources.text(span)
    return " ".join(text.split()) if text else None


def lower_bound(program: C.ProgramDef, resolution: int = RESOLUTION) -> LowerBound:
    """Storm's lower bound on the expected actions of any program with ``program``'s goal, or a
    LowerBound without a value saying why there is none (Storm not installed, no goal, ...)."""
    try:
        import stormpy
        import stormpy.pomdp as sp
        from stormpy import datastructures as ds
        from stormpy import models as sm
    except ImportError as exc:  # also a broken install
        return LowerBound(None, f"no lower bound: Storm's POMDP module (stormpy.pomdp) is not installed ({exc})")
    got = _goal_phases(program)
    if isinstance(got, str):
        return LowerBound(None, f"no lower bound: {got}")
    goals, names, low = got
    try:
        built = _build(low, goals)
    except DsctlError as exc:
        return LowerBound(None, f"no lower bound: the theory breaks a rule while exported ({exc})")
    if isinstance(built, str):
        return LowerBound(None, f"no lower bound: {built}")
    rows, obs, goal_states, n, labels = built
    b = ds.SparseMatrixBuilder[float](
        rows=0, columns=0, entries=0, force_dimensions=False, has_custom_row_grouping=True, row_groups=0
    )
    rewards: list[float] = []
    row = 0
    cl_rows: list[str] = []
    for s in range(n):
        b.new_row_group(row)
        for label, succ, reward in rows[s]:
            for t in sorted(succ):
                b.add_next_value(row, t, float(succ[t]))
            rewards.append(float(reward))
            cl_rows.append(label)
            row += 1
    matrix = b.build(row, n)
    labeling = sm.StateLabeling(n)
    labeling.add_label("init")
    labeling.add_label_to_state("init", 0)
    labeling.add_label("goal")
    for s in goal_states:
        labeling.add_label_to_state("goal", s)
    choices = sm.ChoiceLabeling(row)
    for lab in labels:
        choices.add_label(lab)
    for i, lab in enumerate(cl_rows):
        choices.add_label_to_choice(lab, i)
    comp = sm.SparseModelComponents[float](
        transition_matrix=matrix,
        state_labeling=labeling,
        reward_models={"actions": sm.SparseRewardModel[float](optional_state_action_reward_vector=rewards)},
    )
    comp.observability_classes = obs
    comp.choice_labeling = choices
    try:
        pomdp = sm.SparsePomdp[float](comp)
        prop = stormpy.parse_properties('R{"actions"}min=? [F "goal"]')[0]
        res = sp.verify_with_belief_discretization(pomdp, prop, resolution=resolution)
    except Exception as exc:  # noqa: BLE001  (Storm's errors come as RuntimeError of many kinds)
        return LowerBound(None, f"no lower bound: Storm's POMDP module failed: {exc}", " then ".join(names), n)
    value = float(res.value)
    if not res.completed_exploration:
        return LowerBound(None, "no lower bound: Storm's belief exploration did not complete", " then ".join(names), n)
    return LowerBound(
        value,
        f"lower bound from Storm's POMDP module (belief discretisation, resolution {resolution}, {n} POMDP states)",
        " then ".join(names),
        n,
    )


def _build(
    low: Model, goals: list[Callable[[World], bool]]
) -> tuple[list[list[tuple[str, dict[int, Any], int]]], list[int], set[int], int, list[str]] | str:
    """The POMDP's rows (choice label, successors, reward) per state, observations, goal states."""
    th = low.theory
    agent: list[tuple[C.ActionSig, tuple[C.Value, ...], str]] = []
    for act in th.actions.values():
        doms = [p.sort.values for p in act.params if not p.nature]
        for combo in itertools.product(*doms):
            if len(agent) == MAX_AGENT_ACTIONS:
                return f"the theory has more than {MAX_AGENT_ACTIONS:,} ground agent actions"
            agent.append((act, combo, f"{act.name}({', '.join(C.format_value(v) for v in combo)})"))
    labels = ["start"] + [lab for _, _, lab in agent]
    obs_ids: dict[object, int] = {"init": 0, "start": 1, "sink": 2}
    index: dict[tuple[World, object, int], int] = {}
    states: list[tuple[World, object, int] | None] = [None, None]  # 0: the draw of the initial world; 1: sink
    n_phases = len(goals)

    def advance(w: World, k: int) -> int:
        while k < n_phases and goals[k](w):
            k += 1
        return k

    def sid(w: World, o: object, k: int) -> int:
        key = (w, o, k)
        got = index.get(key)
        if got is None:
            got = index[key] = len(states)
            states.append(key)
        return got

    rows: list[list[tuple[str, dict[int, Any], int]]] = [[], []]
    start: dict[int, Any] = {}
    for w, p in low.initial_belief():
        t = sid(w, "start", advance(w, 0))
        start[t] = start.get(t, 0) + p
    rows[0] = [("start", start, 0)]
    rows[1] = [(lab, {1: 1}, 1) for _, _, lab in agent]
    s = 2
    while s < len(states):
        if len(states) > MAX_POMDP_STATES:
            return f"the POMDP has more than {MAX_POMDP_STATES:,} states"
        key = states[s]
        assert key is not None
        w, _, k = key
        out: list[tuple[str, dict[int, Any], int]] = []
        for act, combo, lab in agent:
            if k == n_phases:
                out.append((lab, {s: 1}, 0))
                continue
            succ: dict[int, Any] = {}
            try:
                nature = low.nature(act, combo, w)
                for g, prob in nature:
                    w2 = low.do(g, w)
                    t = sid(w2, low.oi_class(g), advance(w2, k))
                    succ[t] = succ.get(t, 0) + prob
            except DsctlError:
                succ = {}  # the action leaves a sort here: as if impossible
            out.append((lab, succ or {1: 1}, 1))
        rows.append(out)
        s += 1
    obs: list[int] = [0, obs_ids["sink"]]
    goal_states: set[int] = set()
    for i in range(2, len(states)):
        key = states[i]
        assert key is not None
        o = key[1]
        if o not in obs_ids:
            obs_ids[o] = len(obs_ids)
        obs.append(obs_ids[o])
        if key[2] == n_phases:
            goal_states.add(i)
    return rows, obs, goal_states, len(states), labels


__all__ = ["lower_bound", "RESOLUTION"]
