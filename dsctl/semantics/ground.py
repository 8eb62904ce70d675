"""The grounding stage: nature's choices and oi classes found by solving the axioms, not by trying
every instance.

``GroundModel`` is a ``Model`` (the reference, which stays for ``check``, explanations and tests)
whose ``nature`` and ``oi_class`` are computed differently, with identical results:

- nature's choice of an agent action in a world: the likelihood axiom is specialised once per
  action (the action variable replaced by the action's term over fresh parameter variables, action
  equalities decided, conditional terms and definitions unfolded into cases, cases of likelihood 0
  dropped) and *solved* for nature's parameters. That yields the candidate instances, a superset of
  those with positive likelihood (a handful where the sort has dozens of values); each candidate's
  precondition and likelihood are then evaluated by the reference. If the possible candidates'
  likelihoods sum to 1, the instances not found have likelihood 0 (likelihoods are never negative),
  so the choice is the reference's; otherwise the reference computes it (and reports the error).
- oi classes: the oi axiom solved for the action variable, instead of evaluated for every ground
  action.

Every result is cached per world (worlds are numbered as they are reached), so each agent action
is grounded once per world.

The axioms are specialised by the rewriting of ``rewrite.py`` and solved by the evaluator of
``solve.py``.
"""

from __future__ import annotations

from .. import core as C
from ..diagnostics import ModelError
from ..numbers import ZERO, Rational
from .axioms import finite
from .evaluate import Env
from .model import Model, World
from .rewrite import positive_cases, rigid, simplify, substitute
from .solve import SolvingEvaluator


class _Pattern:
    """The likelihood axiom specialised to one action: a formula over the action's parameters (and
    u) whose solutions include every instance of positive likelihood."""

    __slots__ = ("params", "nature", "formula", "targets")

    def __init__(self, params: tuple[C.VarInfo, ...], nature: tuple[C.VarInfo, ...], formula: C.Expr, u: C.VarInfo):
        self.params = params
        self.nature = nature
        self.formula = formula
        self.targets = (*nature, u)


class GroundModel(Model):
    """The model with nature's choices and oi classes solved for (see the module's docstring)."""

    def __init__(self, theory: C.TheoryDef):
        super().__init__(theory)
        self.solver = SolvingEvaluator(self.ground)
        self._patterns: dict[str, _Pattern | None] = {}
        self._nature_map: dict[tuple[str, tuple[C.Value, ...], World], dict[C.GroundAction, Rational]] = {}
        self._pos: dict[tuple[str, bool], list[dict[C.Value, int]]] = {}
        self._action_rank = {name: i for i, name in enumerate(theory.actions)}
        self._oi_bodies: list[tuple[str, C.Expr, tuple[C.VarInfo, ...]]] | None = None
        # per axiom kind and action name: whether the axiom reads no fluent for that action (then its
        # answer for a ground action is the same in every world, and is computed once)
        self._rigid: dict[tuple[str, str], bool] = {}
        self._rigid_poss: dict[C.GroundAction, bool] = {}
        self._rigid_lik: dict[C.GroundAction, Rational] = {}
        self.solved = 0  # counters of work, for tests
        self.fallbacks = 0

    # ------------------------------------------------------------ successor states

    def _successor(self, a: C.GroundAction, w: World) -> World:
        if all(self._frame(ssa, a.name) for ssa in self.theory.ssas.values()):
            return w  # (an action that changes no fluent, such as a sensing action)
        return super()._successor(a, w)

    def _closed_ssa(self, ssa: C.SSA, a: C.GroundAction, w: World) -> set[tuple[C.Value, ...]]:
        if self._frame(ssa, a.name):
            return set(w.ext(ssa.fluent.name))
        return super()._closed_ssa(ssa, a, w)

    def _frame(self, ssa: C.SSA, name: str) -> bool:
        """Whether the successor state axiom of ``ssa.fluent``, for actions named ``name``, simplifies
        to the fluent itself (``F(x) <-> ... | ~(a = ...) & F(x)`` for an action it does not
        mention): then the action leaves the fluent as it is, in every world."""
        key = ("frame " + ssa.fluent.name, name)
        got = self._rigid.get(key)
        if got is None:
            got = False
            if not ssa.outer and not ssa.fluent.functional:
                act = self.theory.actions[name]
                params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
                term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
                body = simplify(substitute(ssa.body, {ssa.action_var: term}))
                got = (
                    isinstance(body, C.Atom)
                    and body.fluent is ssa.fluent
                    and len(body.args) == len(ssa.head)
                    and all(isinstance(x, C.Var) and x.var is h for x, h in zip(body.args, ssa.head))
                )
            self._rigid[key] = got
        return got

    # ------------------------------------------------------------ axioms that read no fluent

    def poss(self, a: C.GroundAction, w: World) -> bool:
        if not self._world_free("poss", a.name):
            return super().poss(a, w)
        got = self._rigid_poss.get(a)
        if got is None:
            got = self._rigid_poss[a] = super().poss(a, w)
        return got

    def likelihood(self, a: C.GroundAction, w: World) -> Rational:
        if not self._world_free("likelihood", a.name):
            return super().likelihood(a, w)
        got = self._rigid_lik.get(a)
        if got is None:
            got = self._rigid_lik[a] = super().likelihood(a, w)
        return got

    def _world_free(self, kind: str, name: str) -> bool:
        """Whether the precondition (``poss``) or likelihood axiom, for actions named ``name``, reads
        no fluent: then the reference computes it in the first world asked and that answer holds in
        every world (its errors too, which are raised before anything is kept)."""
        key = (kind, name)
        got = self._rigid.get(key)
        if got is None:
            got = self._rigid[key] = self._reads_no_fluent(kind, name)
        return got

    def _reads_no_fluent(self, kind: str, name: str) -> bool:
        th = self.theory
        if kind == "likelihood" and th.likelihood_eqs:
            eq = th.likelihood_eqs.get(name)
            return eq is None or rigid(eq.value)
        ax = th.poss if kind == "poss" else th.likelihood
        if ax is None:
            return True
        if ax.outer:
            return False  # (the reference checks that every value of the free variables agrees)
        act = th.actions[name]
        params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
        term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
        return rigid(simplify(substitute(ax.body, {ax.action_var: term})))

    # ------------------------------------------------------------ nature

    def nature(
        self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World
    ) -> tuple[tuple[C.GroundAction, Rational], ...]:
        key = (act.name, agent_args, w)
        got = self._nature.get(key)
        if got is None:
            got = self._solved_nature(act, agent_args, w)
            if got is None:
                self.fallbacks += 1
                got = super().nature(act, agent_args, w)
            else:
                self.solved += 1
                self._nature[key] = got
        return got

    def nature_map(self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World) -> dict[C.GroundAction, Rational]:
        """Nature's choice as a mapping from instance to likelihood (the possible ones only)."""
        key = (act.name, agent_args, w)
        got = self._nature_map.get(key)
        if got is None:
            got = dict(self.nature(act, agent_args, w))
            self._nature_map[key] = got
        return got

    def _solved_nature(
        self, act: C.ActionSig, agent_args: tuple[C.Value, ...], w: World
    ) -> tuple[tuple[C.GroundAction, Rational], ...] | None:
        if not act.nature_params:
            return None  # one instance: nothing to search
        pat = self._pattern(act)
        if pat is None:
            return None
        env: Env = {}
        it = iter(agent_args)
        for v, p in zip(pat.params, act.params):
            if not p.nature:
                env[v] = next(it)
        try:
            sols = self.solver.solutions(pat.formula, pat.targets, env, w)
        except ModelError:
            return None
        found: dict[tuple[int, ...], C.GroundAction] = {}
        for sol in sols:
            nat = sol[:-1]
            i = self._instance_key(act, nat)
            if i is None or i in found:
                continue  # outside nature's sorts: not an instance
            it = iter(agent_args)
            nit = iter(nat)
            args = tuple(next(nit) if q.nature else next(it) for q in act.params)
            found[i] = self.ground(act, args)
        weighted: list[tuple[C.GroundAction, Rational]] = []
        total = ZERO
        for i in sorted(found):
            g = found[i]
            if self.poss(g, w):
                lik = self.likelihood(g, w)
                weighted.append((g, lik))
                total += lik
        if total != 1:
            return None  # let the reference decide (and explain)
        return tuple((g, lik) for g, lik in weighted if lik > 0)

    def _instance_key(self, act: C.ActionSig, nat: tuple[C.Value, ...]) -> tuple[int, ...] | None:
        """Where nature's arguments ``nat`` come among the instances of ``act`` in the reference's
        order (the positions of the values in nature's sorts, compared as tuples), or None when a
        value is outside its sort. Nothing is enumerated: a sort of readings may be large."""
        positions = self._positions(act, nature_only=True)
        key = []
        for v, pos in zip(nat, positions):
            j = pos.get(v)
            if j is None:
                return None
            key.append(j)
        return tuple(key)

    def _positions(self, act: C.ActionSig, *, nature_only: bool) -> list[dict[C.Value, int]]:
        """For each parameter of ``act`` (nature's only, if asked), each value's position in its
        sort; the sorts must be finite, as for enumerating the instances (E717)."""
        key = (act.name, nature_only)
        got = self._pos.get(key)
        if got is None:
            got = []
            for i, p in enumerate(act.params):
                if nature_only and not p.nature:
                    continue
                what = (
                    f"nature's parameter {p.name or i + 1} of {act.name}"
                    if nature_only
                    else (f"parameter {p.name or i + 1} of {act.name}")
                )
                got.append({v: j for j, v in enumerate(finite(p.sort, what))})
            self._pos[key] = got
        return got

    def _pattern(self, act: C.ActionSig) -> _Pattern | None:
        if act.name in self._patterns:
            return self._patterns[act.name]
        pat = None
        th = self.theory
        params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
        nature = tuple(v for v, p in zip(params, act.params) if p.nature)
        if th.likelihood_eqs:
            eq = th.likelihood_eqs.get(act.name)
            if eq is not None:
                u = C.VarInfo("u", C.REAL, in_sort_only=False)
                body = substitute(C.Cmp("=", C.Var(u), eq.value), {p: C.Var(v) for p, v in zip(eq.params, params)})
                pat = _Pattern(params, nature, positive_cases(body, u), u)
        elif th.likelihood is not None and not th.likelihood.outer and th.likelihood.value_var is not None:
            ax = th.likelihood
            uv = th.likelihood.value_var
            term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
            body = simplify(substitute(ax.body, {ax.action_var: term}))
            pat = _Pattern(params, nature, simplify(positive_cases(body, uv)), uv)
        self._patterns[act.name] = pat
        return pat

    # ------------------------------------------------------------ oi classes

    def oi_class(self, a: C.GroundAction) -> tuple[C.GroundAction, ...]:
        got = self._oi.get(a)
        if got is not None:
            return got
        ax = self.theory.oi
        if ax is None or ax.outer or ax.value_var is None:
            return super().oi_class(a)
        self._check_all_finite()
        found: dict[tuple[int, tuple[int, ...]], C.GroundAction] = {}
        try:
            for name, body, params in self._oi_patterns(ax):
                for args in self.solver.solutions(body, params, {ax.value_var: a}, self.empty_world):
                    i = self._action_key(name, args)
                    if i is not None:
                        found[i] = self.ground_named(name, args)
        except ModelError:
            return super().oi_class(a)
        if self._action_key(a.name, a.args) not in found:
            return super().oi_class(a)  # (it reports the error)
        got = tuple(found[i] for i in sorted(found))
        self._oi[a] = got
        return got

    def _oi_patterns(self, ax: C.ActionAxiom) -> list[tuple[str, C.Expr, tuple[C.VarInfo, ...]]]:
        """The oi axiom with its first action an open term of each action, simplified once (the
        same for every second action)."""
        if self._oi_bodies is None:
            self._oi_bodies = []
            for act in self.theory.actions.values():
                params = tuple(C.VarInfo(p.name or f"_{i}", p.sort) for i, p in enumerate(act.params))
                term = C.ActionTerm(act, tuple(C.Var(v) for v in params))
                self._oi_bodies.append((act.name, simplify(substitute(ax.body, {ax.action_var: term})), params))
        return self._oi_bodies

    def _check_all_finite(self) -> None:
        """Every action's parameters range over finite sorts (E717 for the first that does not, as
        enumerating every ground action would say)."""
        for act in self.theory.actions.values():
            self._positions(act, nature_only=False)

    def _action_key(self, name: str, args: tuple[C.Value, ...]) -> tuple[int, tuple[int, ...]] | None:
        """Where the ground action ``name(args)`` comes among all ground actions in the reference's
        order (actions as declared, then the positions of the arguments in their sorts), or None
        when it is not one."""
        act = self.theory.actions.get(name)
        if act is None or len(args) != len(act.params):
            return None
        key = []
        for v, pos in zip(args, self._positions(act, nature_only=False)):
            j = pos.get(v)
            if j is None:
                return None
            key.append(j)
        return self._action_rank[name], tuple(key)

    # ------------------------------------------------------------ belief progression

    def observed(self, a: C.GroundAction, s: World) -> tuple[tuple[C.GroundAction, Rational], ...]:
        key = (a, s)
        got = self._observed.get(key)
        if got is None:
            act = self.theory.actions[a.name]
            if not act.nature_params:
                return super().observed(a, s)
            agent = self.agent_args(a)
            nm = self.nature_map(act, agent, s)
            out = []
            for b in self.oi_class(a):
                if b.name == a.name and self.agent_args(b) == agent:
                    p = nm.get(b)
                    if p is not None:
                        out.append((b, p))
                elif self.poss(b, s):
                    p = self.likelihood(b, s)
                    if p != 0:
                        out.append((b, p))
            got = tuple(out)
            self._observed[key] = got
        return got


__all__ = ["GroundModel"]
