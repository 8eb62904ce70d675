"""The action theory at work: preconditions, likelihoods, effects, oi classes, nature's
choices and the initial belief, all computed exactly (rationals) and remembered per world and action."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable
from typing import cast

from .. import core as C
from ..diagnostics import Diagnostic, ModelError, error
from ..numbers import ONE, ZERO, Rational
from .axioms import agree, check_functional, check_likelihood, finite, per_outer, show_atoms
from .evaluate import Env, Evaluator
from .initial import MAX_INITIAL, initial_weights
from .world import Atom, World, atom_str


class Model:
    """A checked theory, ready to compute with. Everything it computes is exact and memoised."""

    def __init__(self, theory: C.TheoryDef):
        self.theory = theory
        self.ev = Evaluator(self.ground)
        self._worlds: dict[frozenset[Atom], World] = {}
        self._ground: dict[tuple[str, tuple[C.Value, ...]], C.GroundAction] = {}
        self._poss: dict[tuple[C.GroundAction, World], bool] = {}
        self._lik: dict[tuple[C.GroundAction, World], Rational] = {}
        self._do: dict[tuple[C.GroundAction, World], World] = {}
        self._oi: dict[C.GroundAction, tuple[C.GroundAction, ...]] = {}
        self._inst: dict[tuple[str, tuple[C.Value, ...]], tuple[C.GroundAction, ...]] = {}
        self._nature: dict[tuple[str, tuple[C.Value, ...], World], tuple[tuple[C.GroundAction, Rational], ...]] = {}
        self._all: list[C.GroundAction] | None = None
        self._initial: tuple[tuple[World, Rational], ...] | None = None
        self._observed: dict[tuple[C.GroundAction, World], tuple[tuple[C.GroundAction, Rational], ...]] = {}
        self._fluent_order = sorted(theory.fluents)
        self._functional = frozenset(f.name for f in theory.fluents.values() if f.functional)
        self.empty_world = self.world(frozenset())
        # the bound on the initial worlds built (E901 beyond it) and the option that sets it, if any
        self.max_initial: tuple[int, str] = (MAX_INITIAL, "")
        # called now and then with the number of initial worlds built so far (a progress display)
        self.progress: Callable[..., None] | None = None

    # ------------------------------------------------------------ interning

    def world(self, atoms: Iterable[Atom]) -> World:
        key = frozenset(atoms)
        w = self._worlds.get(key)
        if w is None:
            w = World(key, len(self._worlds), self._functional)
            self._worlds[key] = w
        return w

    def ground(self, act: C.ActionSig, args: tuple[C.Value, ...]) -> C.GroundAction:
        key = (act.name, args)
        g = self._ground.get(key)
        if g is None:
            g = C.GroundAction(act.name, args)
            self._ground[key] = g
        return g

    def ground_named(self, name: str, args: tuple[C.Value, ...]) -> C.GroundAction:
        return self.ground(self.theory.actions[name], args)

    def all_ground_actions(self) -> list[C.GroundAction]:
        if self._all is None:
            out = []
            for act in self.theory.actions.values():
                doms = [finite(p.sort, f"parameter {p.name or i + 1} of {act.name}") for i, p in enumerate(act.params)]
                for combo in itertools.product(*doms):
                    out.append(self.ground(act, combo))
            self._all = out
        return self._all

    def instances(self, act: C.ActionSig, agent_args: tuple[C.Value, ...]) -> tuple[C.GroundAction, ...]:
        """The ground instances of an agent's action: every completion of nature's arguments."""
        key = (act.name, agent_args)
        got = self._inst.get(key)
        if got is None:
            doms = []
            it = iter(agent_args)
            for i, p in enumerate(act.params):
                if p.nature:
                    doms.append(finite(p.sort, f"nature's parameter {p.name or i + 1} of {act.name}"))
                else:
                    doms.append((next(it),))
            got = tuple(self.ground(act, combo) for combo in itertools.product(*doms))
            self._inst[key] = got
        return got

    def agent_args(self, a: C.GroundAction) -> tuple[C.Value, ...]:
        act = self.theory.actions[a.name]
        return tuple(v for v, p in zip(a.args, act.params) if not p.nature)

    # ------------------------------------------------------------ axioms

    def poss(self, a: C.GroundAction, w: World) -> bool:
        key = (a, w)
        got = self._poss.get(key)
        if got is None:
            ax = self.theory.poss
            if ax is None:
                got = True
            else:
                got = bool(self._closed(ax, {ax.action_var: a}, w, None, lambda: f"the precondition of {a.pretty()}"))
            self._poss[key] = got
        return got

    def likelihood(self, a: C.GroundAction, w: World) -> Rational:
        key = (a, w)
        got = self._lik.get(key)
        if got is None:
            got = self._likelihood(a, w)
            self._lik[key] = got
        return got

    def _likelihood(self, a: C.GroundAction, w: World) -> Rational:
        th = self.theory
        if th.likelihood_eqs:
            eq = th.likelihood_eqs.get(a.name)
            if eq is None:
                return ONE
            val = self.ev.ev(eq.value, dict(zip(eq.params, a.args)), w)
            return check_likelihood(a, w, {val}, eq.span)
        ax = th.likelihood
        if ax is None:
            return ONE
        assert ax.value_var is not None
        vals = cast(
            frozenset[tuple[C.Value, ...]],
            self._closed(ax, {ax.action_var: a}, w, ax.value_var, lambda: f"the likelihood of {a.pretty()}"),
        )
        return check_likelihood(a, w, {v[0] for v in vals}, ax.span)

    def oi_class(self, a: C.GroundAction) -> tuple[C.GroundAction, ...]:
        """The actions the agent cannot tell apart from ``a`` (``a`` included)."""
        got = self._oi.get(a)
        if got is None:
            ax = self.theory.oi
            if ax is None:
                got = (a,)
            else:
                assert ax.value_var is not None
                out = []

                def named(b: C.GroundAction) -> Callable[[], str]:
                    return lambda: f"oi({b.pretty()}, {a.pretty()})"

                for b in self.all_ground_actions():
                    if self._closed(
                        ax,
                        {ax.action_var: b, ax.value_var: a},
                        self.empty_world,
                        None,
                        named(b),
                    ):
                        out.append(b)
                if a not in out:
                    raise ModelError(
                        error("E716", f"the oi axiom says {a.pretty()} is distinguishable from itself", ax.span)
                    )
                got = tuple(out)
            self._oi[a] = got
        return got

    def do(self, a: C.GroundAction, w: World) -> World:
        """The successor world, by the successor state axioms."""
        key = (a, w)
        got = self._do.get(key)
        if got is None:
            got = self._successor(a, w)
            self._do[key] = got
        return got

    def _successor(self, a: C.GroundAction, w: World) -> World:
        atoms: list[Atom] = []
        for fname in self._fluent_order:
            f = self.theory.fluents[fname]
            ssa = self.theory.ssas.get(fname)
            if ssa is None:
                atoms.extend((fname, t) for t in w.ext(fname))
                continue
            sols = self._closed_ssa(ssa, a, w)
            sorts = list(f.params) + ([f.result] if f.result is not None else [])
            for t in sols:
                for v, s, _hv in zip(t, sorts, ssa.head):
                    if v not in s:
                        atom = atom_str((fname, t))
                        raise ModelError(
                            error(
                                "E713",
                                f"after {a.pretty()} in world {w}, {atom} would hold, but {C.format_value(v)} is not "
                                f"in {s.describe()}",
                                ssa.span,
                                hint="widen the sort, or make the action impossible there in the precondition axiom",
                            )
                        )
                atoms.append((fname, t))
            if f.functional:
                check_functional(f, a, w, sols, ssa)
        return self.world(atoms)

    def _closed_ssa(self, ssa: C.SSA, a: C.GroundAction, w: World) -> set[tuple[C.Value, ...]]:
        env: Env = {ssa.action_var: a}
        if not ssa.outer:
            return self.ev.solutions(ssa.body, ssa.head, env, w)
        results = per_outer(ssa.outer, lambda e: frozenset(self.ev.solutions(ssa.body, ssa.head, e, w)), env)
        agreed = agree(
            results,
            ssa.outer,
            f"the successor state axiom of {ssa.fluent.name}",
            a,
            w,
            ssa.span,
            lambda r: show_atoms(ssa.fluent.name, r),
        )
        return set(cast(frozenset[tuple[C.Value, ...]], agreed))

    def _closed(
        self, ax: C.ActionAxiom, env: Env, w: World, target: C.VarInfo | None, what: Callable[[], str]
    ) -> object:
        """Evaluate an action axiom's right-hand side: a truth value, or the set of values of ``target``.
        ``what`` names the axiom for an error message (written only when there is one).

        Variables free on the right only are quantified universally around the axiom, as the paper
        says: the axiom is consistent only if every value of them gives the same answer."""

        def run(e: Env) -> object:
            if target is None:
                return self.ev.holds(ax.body, e, w)
            return frozenset(self.ev.solutions(ax.body, (target,), e, w))

        if not ax.outer:
            return run(dict(env))
        a = env.get(ax.action_var)
        results = per_outer(ax.outer, run, env)
        show = (
            (lambda r: str(r).lower())
            if target is None
            else (lambda r: ("u = " + ", ".join(sorted(C.format_value(v[0]) for v in r))) if r else "no value")
        )
        return agree(results, ax.outer, what, a, w, ax.span, show)  # type: ignore[arg-type]

    # ------------------------------------------------------------ nature

    def nature(
        self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World
    ) -> tuple[tuple[C.GroundAction, Rational], ...]:
        """Nature's choice in world ``w``: the possible instances with positive likelihood, and their
        likelihoods. Empty when no instance is possible (the program is stuck there). The likelihoods of
        the possible instances must sum to 1."""
        key = (act.name, agent_args, w)
        got = self._nature.get(key)
        if got is None:
            possible = [g for g in self.instances(act, agent_args) if self.poss(g, w)]
            weighted = [(g, self.likelihood(g, w)) for g in possible]
            total = sum((p for _, p in weighted), ZERO)
            if possible and total != 1:
                shown = ", ".join(f"{g.pretty()}: {C.format_value(p)}" for g, p in weighted if p) or "all 0"
                agent = f"{act.name}({', '.join(C.format_value(v) for v in agent_args)})"
                raise ModelError(
                    error(
                        "E715",
                        f"the likelihoods of the possible instances of {agent} sum to {C.format_value(total)} in world "
                        f"{w}, not 1",
                        self.theory.likelihood.span if self.theory.likelihood else act.span,
                        notes=(shown,),
                        hint="widen the sort of nature's parameter, or fix the likelihood axiom",
                    )
                )
            got = tuple((g, p) for g, p in weighted if p > 0)
            self._nature[key] = got
        return got

    def observed(self, a: C.GroundAction, s: World) -> tuple[tuple[C.GroundAction, Rational], ...]:
        """What the agent may have done in world ``s`` when it did ``a`` and observed its oi class:
        the possible actions of the class with positive likelihood there, and their likelihoods.
        The agent does the action in every world it considers possible, so its instances'
        likelihoods must sum to 1 there too (``nature`` checks that)."""
        key = (a, s)
        got = self._observed.get(key)
        if got is None:
            act = self.theory.actions[a.name]
            if act.nature_params:
                self.nature(act, self.agent_args(a), s)
            out = []
            for b in self.oi_class(a):
                if self.poss(b, s):
                    p = self.likelihood(b, s)
                    if p != 0:
                        out.append((b, p))
            got = tuple(out)
            self._observed[key] = got
        return got

    # ------------------------------------------------------------ the initial belief

    def initial_belief(self) -> list[tuple[World, Rational]]:
        """The initial worlds with their weights, normalised to sum to 1."""
        if self._initial is None:
            acc = self.initial_weights()
            total = sum(acc.values(), ZERO)
            self._initial = tuple(
                sorted(((w, p / total) for w, p in acc.items() if p > 0), key=lambda x: x[0].sort_key())
            )
        return list(self._initial)

    def initial_weights(self) -> dict[World, Rational]:
        """The initial worlds with their weights as written (an alternative without one weighs 1)."""
        return initial_weights(self)

    def bound_initial(self, limit: int, option: str = "") -> None:
        """Build at most ``limit`` initial worlds (E901 beyond, naming ``option`` as the way to raise it)."""
        self.max_initial = (limit, option)


def model_error_with(exc: ModelError, context: str) -> ModelError:
    """The same error with one more line of context (the step, the trace)."""
    diags: list[Diagnostic] = []
    for d in exc.diagnostics:
        diags.append(Diagnostic(d.severity, d.code, d.message, d.span, d.notes, d.hint, d.context + (context,)))
    out = ModelError(diags)
    return out
