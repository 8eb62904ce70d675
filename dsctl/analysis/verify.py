"""verify-mapping: is a refinement mapping a sound and complete θ-abstraction? (DESIGN.md 1.4)

The pairs (high-level state s_h, low-level belief b) reachable from the two initial states by
high-level actions and their refinements are explored. For every pair and every ground high-level
action A:
  1. s_h and b are θ-isomorphic: s_h |= F(n) implies B(m(F(n))) >= θ, and s_h |/= F(n) implies
     B(¬m(F(n))) >= θ (θ = 1: Know, decided from the support);
  2. soundness: if a run of m(A) from b terminates (for some true world in its support), Poss(A)
     holds in s_h and every terminating run ends in a belief θ-isomorphic to do(A, s_h);
  3. completeness: if Poss(A) holds in s_h, m(A) terminates with probability 1 and never gets stuck,
     from every true world in the support of b.
Beside the verdict, the abstraction error of A: the largest probability, over the pairs explored,
that a run of m(A) ends in a true world where a mapped atom disagrees with do(A, s_h).

With Know-based refinements and θ = 1 the support abstraction makes the pairs finite and the check a
proof (explored breadth-first). Otherwise beliefs with weights are explored best-first (the most
likely pairs first) up to a bound, and the answer says how far it got.
"""

from __future__ import annotations

import heapq
import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal, Union, get_args

from .. import core as C
from ..diagnostics import Diagnostic, ModelError, error
from ..numbers import one_of, prob, short, zero_of
from ..semantics.belief import Belief
from ..semantics.engine import Engine
from ..semantics.model import Model, model_error_with
from ..semantics.world import World
from ..sources import SourceMap
from .chain import BLOCKED, Chain, explore, quotient
from .markov import almost_surely, can_reach, reach

Num = Union[Fraction, float]

ViolationKind = Literal["initial state", "isomorphism", "precondition", "effect", "non-termination", "stuck"]
KINDS: tuple[ViolationKind, ...] = get_args(ViolationKind)


@dataclass(frozen=True)
class Mismatch:
    """One ground high-level atom on which a pair is not θ-isomorphic (structured, for tools)."""

    atom: str  # "At(near)"
    high: bool  # its truth value at the high level
    belief: Num | None  # B(m(atom)); None where only the support is kept
    holds_in: int  # possible worlds where m(atom) holds
    worlds: int  # possible worlds
    against: tuple[World, ...]  # the possible worlds that disagree with the high level


@dataclass
class Violation:
    kind: ViolationKind
    hl_trace: list[C.GroundAction]
    ll_trace: list[C.GroundAction]
    message: str
    details: list[str] = field(default_factory=list)
    hl_action: C.GroundAction | None = None
    occurrences: int = 1  # violations of this kind and high-level action (the shortest one is shown)
    mismatches: list[Mismatch] = field(default_factory=list)


@dataclass
class ActionError:
    """The abstraction error of one ground high-level action (see the module docstring)."""

    action: C.GroundAction
    error: Num | None  # None: not computed (beliefs kept as their support, and an effect violation)
    hl_trace: list[C.GroundAction]  # the pair where the largest error was seen
    by_construction: bool  # θ = 1 and no effect violation: 0 because known atoms are true
    unexplored: Num | None = None  # probability of runs cut off by --max-states at that pair
    note: str | None = None  # why there is no number


@dataclass
class Verification:
    mapping: str
    representation: str
    sound: bool | None
    complete: bool | None
    bounded: bool
    pairs: int
    hl_actions: int
    ll_states: int
    violations: list[Violation]
    bound_reason: str | None = None
    truncated: int = 0  # groups of violations not listed
    errors: list[Diagnostic] = field(default_factory=list)  # the theories broke a rule while exploring
    threshold: Num = 1.0
    depth: int = 0  # the largest high-level depth of a pair explored (all its actions checked)
    margin: Num | None = None  # smallest B(m(F)) - θ (or B(¬m(F)) - θ) seen where it was >= 0
    action_errors: list[ActionError] = field(default_factory=list)
    all_violations: list[Violation] | None = None  # every violation (with --all)
    queued: int = 0  # pairs found but not explored when a bound was hit
    expanded: int = 0  # pairs whose actions were all checked
    found: int = 0  # violations found (each group counts its occurrences)
    sources: SourceMap | None = None  # the texts the mapping was read from, for quoting the errors

    @property
    def ok(self) -> bool:
        return bool(self.sound) and bool(self.complete)


@dataclass
class _Pair:
    s_h: World
    b: Belief
    hl_trace: list[C.GroundAction]
    witness: dict[World, list[C.GroundAction]]  # a low-level trace reaching b with each true world
    depth: int
    prob: float  # probability of its witness run: the priority of best-first exploration


@dataclass
class Progress:
    """What the exploration has done so far, for a progress display."""

    pairs: int
    explored: int
    queued: int
    depth: int
    violations: int
    margin: Num | None
    ll_states: int


def _ground_hl_atoms(hl: C.TheoryDef) -> list[tuple[C.FluentSig, tuple[C.Value, ...]]]:
    out = []
    for f in hl.fluents.values():
        sorts = list(f.params) + ([f.result] if f.result is not None else [])
        for combo in itertools.product(*[s.values for s in sorts]):
            out.append((f, tuple(combo)))
    return out


def _atom_str(f: C.FluentSig, args: tuple[C.Value, ...]) -> str:
    return f"{f.name}({', '.join(C.format_value(a) for a in args)})" if args else f.name


class Verifier:
    def __init__(
        self,
        mapping: C.MappingDef,
        *,
        exact: bool = False,
        threshold: Num = Fraction(1),
        max_pairs: int | None = None,
        max_depth: int | None = None,
        max_states: int = 200_000,
        max_violations: int = 50,
        list_all: bool = False,
        progress: Callable[[Progress], None] | None = None,
    ):
        if not Fraction(1, 2) < threshold <= 1:
            raise ValueError("the threshold must be in (1/2, 1]")
        self.mapping = mapping
        self.low = Model(mapping.low)
        self.high = Model(mapping.high)
        self.exact = exact
        self.threshold: Num = Fraction(threshold) if exact else float(threshold)  # as shown
        self._theta = Fraction(threshold)  # as compared: exactly, with float beliefs too
        self.know = threshold == 1
        self.max_depth = max_depth
        self.max_states = max_states
        self.max_violations = max_violations
        self.list_all = list_all
        self.progress = progress
        self.atoms = _ground_hl_atoms(mapping.high)
        self.actions = self.high.all_ground_actions()
        self.engines: dict[C.GroundAction, Engine] = {}
        decidable = True
        for g in self.actions:
            eng = Engine(self._program_for(g), exact=exact, representation="beliefs", model=self.low)
            self.engines[g] = eng
            decidable = decidable and eng.machine.support_decidable and not eng.machine.has_choices
        # beliefs are kept as their support when that is exact: Know-based refinements without choices
        # (the agent makes its choices by its whole belief), and θ = 1 (θ-isomorphism needs weights)
        self.support = decidable and self.know
        # supports are few and cheap; beliefs with weights may never repeat
        self.max_pairs = max_pairs if max_pairs is not None else (20_000 if self.support else 2_000)
        self.violations: list[Violation] = []
        self.every: list[Violation] = []
        self._groups: dict[object, Violation] = {}
        self._mapped: dict[tuple[str, tuple[C.Value, ...], World], bool] = {}
        self.truncated = 0
        self.found = 0  # violations found, in all groups
        self.ll_states = 0
        self.margin: Num | None = None
        self._errors: dict[C.GroundAction, ActionError] = {}
        self._effect_broken: set[C.GroundAction] = set()
        self._last = 0.0  # when progress was last reported: at once, then at most every 0.2 s
        self._status = (1, 0, 0, 1)  # pairs found, pairs explored, depth, pairs queued

    def _program_for(self, g: C.GroundAction) -> C.ProgramDef:
        act = self.mapping.high.actions[g.name]
        main = C.PAction(act, tuple(C.Const(v) for v in g.args))
        return C.ProgramDef(f"m({g.pretty()})", self.mapping.high, {}, main, self.mapping, sources=self.mapping.sources)

    # ------------------------------------------------------------ θ-isomorphism

    def mapped_holds(self, f: C.FluentSig, args: tuple[C.Value, ...], w: World) -> bool:
        key = (f.name, args, w)
        got = self._mapped.get(key)
        if got is None:
            entry = self.mapping.fluents[f.name]
            got = self.low.ev.holds(entry.formula, dict(zip(entry.params, args)), w)
            self._mapped[key] = got
        return got

    def mismatches(self, s_h: World, b: Belief) -> list[Mismatch]:
        """The atoms on which ``s_h`` and ``b`` are not θ-isomorphic (none: they are)."""
        out = []
        ws = b.worlds()
        for f, args in self.atoms:
            true_h = args in s_h.ext(f.name)
            values = {w: self.mapped_holds(f, args, w) for w in ws}
            n_true = sum(1 for v in values.values() if v)
            degree: Num | None = None
            if b.weights is not None:
                degree = _degree(b, values, True)
            against = tuple(w for w, v in values.items() if v != true_h)
            if self.know:
                # Know, decided from the support exactly
                broken = bool(against)
            else:
                assert degree is not None
                # B(m(F)) or B(¬m(F)), summed as a program's condition B(...) sums it
                agree = degree if true_h else _degree(b, values, False)
                broken = agree < self._theta  # (a float compares with a Fraction exactly)
                margin = agree - self._theta if isinstance(agree, Fraction) else agree - float(self._theta)
                if not broken and (self.margin is None or margin < self.margin):
                    self.margin = margin
            if broken:
                out.append(Mismatch(_atom_str(f, args), true_h, degree, n_true, len(ws), against))
        return out

    def mismatch_text(self, mm: Mismatch, b: Belief) -> str:
        atom = mm.atom
        if mm.belief is None:
            degree = f"it holds in {mm.holds_in} of the {mm.worlds} possible worlds"
        else:
            degree = f"B(m({atom})) = {short(mm.belief)}"
        worlds = self._worlds(b, list(mm.against))
        if self.know:
            if mm.high:
                return (
                    f"{atom} holds at the high level, but the agent does not know m({atom}): "
                    f"{degree}; it is false in {worlds}"
                )
            return (
                f"{atom} is false at the high level, but the agent does not know ¬m({atom}): "
                f"{degree}; m({atom}) is true in {worlds}"
            )
        th = short(self.threshold)
        if mm.high:
            return f"{atom} holds at the high level, but B(m({atom})) < {th}: {degree}; it is false in {worlds}"
        return f"{atom} is false at the high level, but B(¬m({atom})) < {th}: {degree}; m({atom}) is true in {worlds}"

    def isomorphism_problems(self, s_h: World, b: Belief) -> list[str]:
        return [self.mismatch_text(mm, b) for mm in self.mismatches(s_h, b)]

    def _worlds(self, b: Belief, ws: list[World]) -> str:
        parts = []
        for w in ws[:4]:
            label = ", ".join(w.atom_list()) or "{}"
            label = "{" + label + "}" if label != "{}" else label
            parts.append(f"{label} ({prob(b.weights[w])})" if b.weights is not None else label)
        return ", ".join(parts) + (" …" if len(ws) > 4 else "")

    def _iso_violation(
        self,
        kind: ViolationKind,
        hl: list[C.GroundAction],
        ll: list[C.GroundAction],
        s_h: World,
        b: Belief,
        g: C.GroundAction | None,
    ) -> bool:
        """Record that the pair (s_h, b) is not θ-isomorphic, if it is not: one violation naming the
        first atom, the others in its details."""
        mms = self.mismatches(s_h, b)
        if mms:
            texts = [self.mismatch_text(mm, b) for mm in mms]
            self._add(Violation(kind, hl, ll, texts[0], texts[1:], hl_action=g, mismatches=mms))
        return bool(mms)

    # ------------------------------------------------------------ violations, grouped

    def _add(self, v: Violation) -> None:
        """Group violations by kind and high-level action: the group shows the shortest witness and how
        many violations it stands for. With ``list_all`` every violation is kept as well."""
        self.found += 1
        if self.list_all:
            self.every.append(v)
        key = (v.kind, v.hl_action)
        group = self._groups.get(key)
        if group is None:
            if len(self.violations) >= self.max_violations:
                self.truncated += 1
                self._groups[key] = v  # counted once, not listed
                return
            self._groups[key] = v
            self.violations.append(v)
            return
        if (len(v.hl_trace), len(v.ll_trace)) < (len(group.hl_trace), len(group.ll_trace)):
            # a shorter witness (best-first exploration does not find the shortest first)
            v.occurrences = group.occurrences + 1
            self._groups[key] = v
            for i, x in enumerate(self.violations):
                if x is group:
                    self.violations[i] = v
        else:
            group.occurrences += 1

    # ------------------------------------------------------------ the exploration

    def run(self) -> Verification:
        s_h0 = self._hl_initial()
        b0 = Belief.initial(self.low, exact=self.exact, support_only=self.support)
        init_w: dict[World, list[C.GroundAction]] = {w: [] for w in b0.support}
        iso_broken = self._iso_violation("initial state", [], [], s_h0, b0, None)
        start = _Pair(s_h0, b0, [], init_w, 0, 1.0)
        seen = {(s_h0, b0.key())}
        counter = itertools.count()
        # breadth-first for supports (a proof: every pair is explored); best-first for beliefs with
        # weights: the pair whose witness run is most likely first, ties by depth
        heap: list[tuple[float, int, int, _Pair]] = []

        def push(p: _Pair) -> None:
            prio = float(p.depth) if self.support else -p.prob
            heapq.heappush(heap, (prio, p.depth, next(counter), p))

        push(start)
        beyond: set[object] = set()  # pairs found beyond --max-pairs
        pairs = 1
        explored = 0
        depth = 0
        bounded_reason = None
        sound_broken = complete_broken = False
        errors: list[Diagnostic] = []
        while heap and not errors:
            pair = heapq.heappop(heap)[3]
            if self.max_depth is not None and pair.depth >= self.max_depth:
                bounded_reason = bounded_reason or f"--max-depth {self.max_depth}"
                continue
            explored += 1
            depth = max(depth, pair.depth)
            for g in self.actions:
                try:
                    res = self._step(pair, g)
                except ModelError as exc:
                    errors = exc.diagnostics
                    break
                sound_broken |= res.sound_broken
                complete_broken |= res.complete_broken
                if res.bound:
                    bounded_reason = bounded_reason or res.bound
                for s_h2, b2, witness, p2 in res.successors:
                    key = (s_h2, b2.key())
                    if key in seen:
                        continue
                    if pairs >= self.max_pairs:
                        bounded_reason = bounded_reason or f"--max-pairs {self.max_pairs}"
                        beyond.add(key)
                        continue
                    seen.add(key)
                    pairs += 1
                    w0 = next(iter(witness.values()))
                    if self._iso_violation("isomorphism", pair.hl_trace + [g], w0, s_h2, b2, g):
                        # what follows a pair that is not θ-isomorphic would only repeat this violation's
                        # consequences (a high-level action whose refinement cannot work there): the
                        # pair is reported, not explored
                        iso_broken = True
                        continue
                    push(_Pair(s_h2, b2, pair.hl_trace + [g], witness, pair.depth + 1, pair.prob * p2))
            self._status = (pairs, explored, depth, len(heap))
            self._report(0)
        if errors:
            bounded_reason = "the exploration stopped at an error of the theories"
        bounded = bounded_reason is not None
        sound = False if (sound_broken or iso_broken) else (None if bounded else True)
        complete = False if (complete_broken or iso_broken) else (None if bounded else True)
        return Verification(
            self.mapping.path,
            "support" if self.support else "beliefs",
            sound,
            complete,
            bounded,
            pairs,
            len(self.actions),
            self.ll_states,
            self.violations,
            bounded_reason,
            self.truncated,
            errors,
            threshold=self.threshold,
            depth=depth,
            margin=self.margin,
            action_errors=self._action_errors(),
            all_violations=self.every if self.list_all else None,
            queued=len(heap) + len(beyond),
            expanded=explored,
            found=self.found,
            sources=self.mapping.sources,
        )

    def _report(self, ll_now: int) -> None:
        """Tell the progress display where the exploration is (``ll_now``: states of the refinement
        being explored)."""
        if self.progress is None or time.monotonic() - self._last < 0.2:
            return
        self._last = time.monotonic()
        pairs, explored, depth, queued = self._status
        self.progress(Progress(pairs, explored, queued, depth, len(self._groups), self.margin, self.ll_states + ll_now))

    def _action_errors(self) -> list[ActionError]:
        out = []
        for g in self.actions:
            got = self._errors.get(g)
            if got is not None:
                got.by_construction = self.know and g not in self._effect_broken
                out.append(got)
            elif self.support and g not in self._effect_broken:
                # θ = 1 and every end belief knows the mapped atoms: they are true in the true world,
                # which the belief never excludes
                out.append(ActionError(g, zero_of(self.exact), [], True))
            elif self.support:
                out.append(ActionError(g, None, [], False, note="not computed: the beliefs are kept as their support"))
            else:
                out.append(ActionError(g, None, [], False, note=f"Poss({g.pretty()}) holds in no pair explored"))
        return out

    def _hl_initial(self) -> World:
        """The high-level initial state, a world of ``self.high`` (worlds of another Model of the same
        theory are other objects: the initial pair would not be recognised when it recurs)."""
        b0 = self.high.initial_belief()
        if len(b0) != 1:
            next(iter(self.engines.values())).hl_initial()  # raises E741, with the place
        return b0[0][0]

    def _hl_deterministic(self, g: C.GroundAction, s_h: World) -> None:
        """The high-level theory must be deterministic (DESIGN.md 1.4), as `check` demands: a possible
        action has likelihood 1."""
        p = self.high.likelihood(g, s_h)
        if p != 1:
            ax = self.mapping.high.likelihood
            raise ModelError(
                error(
                    "E744",
                    f"the high-level theory must be deterministic, but the likelihood of {g.pretty()} is "
                    f"{short(p)}, not 1, in the high-level state {{{', '.join(s_h.atom_list())}}}",
                    ax.span if ax is not None else None,
                    hint="a high-level theory has no noise: make the likelihood of every possible action 1",
                )
            )

    def _step(self, pair: _Pair, g: C.GroundAction) -> _StepResult:
        eng = self.engines[g]
        cfg0 = eng.machine.initial()
        worlds = pair.b.worlds()
        one = one_of(self.exact)
        starts = [(cfg0, w, pair.b, one) for w in worlds]
        try:
            # the weights are kept to the end (a later refinement may choose, or θ < 1 may need them)
            chain = explore(
                eng,
                max_states=self.max_states,
                starts=starts,
                keep_weights=not self.support,
                progress=(lambda n, _depth, _unexplored: self._report(n)) if self.progress is not None else None,
            )
        except ModelError as exc:
            hl = ", ".join(a.pretty() for a in pair.hl_trace)
            raise model_error_with(exc, f"in m({g.pretty()}) after the high-level trace ⟨{hl}⟩") from None
        self.ll_states += chain.n_states
        res = _StepResult()
        if chain.frontier:
            res.bound = f"--max-states {self.max_states}"
        poss = self.high.poss(g, pair.s_h)
        if poss:
            self._hl_deterministic(g, pair.s_h)
        s_h2 = self.high.do(g, pair.s_h) if poss else None
        # the states where a run of m(A) terminates (a program that cannot go on is stuck, not terminated)
        finals = [
            s
            for s in range(3, len(chain.states))
            if any(tr.option.final and tr.outcomes[0][0] == chain.term for tr in chain.trans[s])
        ]

        def witness(s: int) -> list[C.GroundAction]:
            k, acts = chain.path_to(s)
            return pair.witness.get(worlds[k], []) + acts

        hl_t = pair.hl_trace + [g]
        # soundness
        if finals and not poss:
            res.sound_broken = True
            s = finals[0]
            self._add(
                Violation(
                    "precondition",
                    hl_t,
                    witness(s),
                    f"m({g.pretty()}) can terminate, but Poss({g.pretty()}) is false at the high level "
                    f"in {self._hl_str(pair.s_h)}",
                    hl_action=g,
                )
            )
        succ: dict[object, tuple[Belief, dict[World, list[C.GroundAction]], float]] = {}
        effect_reported = False
        for s in finals:
            st = chain.states[s]
            assert st is not None
            _, w, b = st
            if poss and s_h2 is not None:
                mms = self.mismatches(s_h2, b)
                if mms:
                    res.sound_broken = True
                    self._effect_broken.add(g)
                    if not effect_reported:
                        effect_reported = True
                        self._add(
                            Violation(
                                "effect",
                                hl_t,
                                witness(s),
                                f"m({g.pretty()}) ends in a belief that is not θ-isomorphic to the high-level "
                                f"state after it, {self._hl_str(s_h2)}"
                                if not self.know
                                else f"m({g.pretty()}) ends in a belief that is not m-isomorphic to the "
                                f"high-level state after it, {self._hl_str(s_h2)}",
                                [self.mismatch_text(mm, b) for mm in mms],
                                hl_action=g,
                                mismatches=mms,
                            )
                        )
                key = b.key()
                entry = succ.get(key)
                p = self._path_prob(chain, s, pair.b, worlds)
                if entry is None:
                    succ[key] = (b, {w: witness(s)}, p)
                else:
                    entry[1].setdefault(w, witness(s))
                    succ[key] = (entry[0], entry[1], max(entry[2], p))
        if poss and s_h2 is not None:
            for b, wit, p in succ.values():
                res.successors.append((s_h2, b, wit, p))
            if not self.support:
                self._record_error(g, pair, chain, finals, s_h2, worlds)
            # completeness: from every world the agent considers possible, m(A) terminates with probability
            # 1 and never gets stuck (for a refinement with choices: under the agent's best strategy)
            self._completeness(pair, g, chain, worlds, witness, res)
        return res

    def _path_prob(self, chain: Chain, s: int, b: Belief, worlds: list[World]) -> float:
        """The probability of the breadth-first witness run to ``s``, the true world's weight included."""
        p = 1.0
        cur = s
        while True:
            prev, _ = chain.parents[cur]
            if prev == 0:
                k = [t for t, _, _ in chain.trans[0][0].outcomes].index(cur)
                wgt = b.weights[worlds[k]] if b.weights is not None else 1
                return p * float(wgt)
            step = next(
                (float(q) for tr in chain.trans[prev] for t, q, _ in tr.outcomes if t == cur),
                1.0,
            )
            p *= step
            cur = prev

    def _record_error(
        self, g: C.GroundAction, pair: _Pair, chain: Chain, finals: list[int], s_h2: World, worlds: list[World]
    ) -> None:
        """The probability that m(A) from this pair ends in a true world where a mapped atom disagrees with
        do(A, s_h): the true world drawn from the belief, then nature's choices. For a refinement with
        choices, an upper bound: the largest over all strategies, even those that see the true world."""
        b = pair.b
        assert b.weights is not None
        wrong = set()
        for s in finals:
            st = chain.states[s]
            assert st is not None
            w = st[1]
            if any(self.mapped_holds(f, args, w) != (args in s_h2.ext(f.name)) for f, args in self.atoms):
                wrong.add(s)
        zero = zero_of(self.exact)
        starts = [t for t, _, _ in chain.trans[0][0].outcomes]
        mdp = chain.mdp()
        mode = "dtmc" if chain.deterministic else "max"
        value: Num = zero
        if wrong:
            r = reach(mdp, wrong, mode, self.exact)
            value = sum((b.weights[w] * r[t] for w, t in zip(worlds, starts)), zero)
        gap: Num | None = None
        if chain.frontier:
            r = reach(mdp, set(chain.frontier), mode, self.exact)
            gap = sum((b.weights[w] * r[t] for w, t in zip(worlds, starts)), zero)
        got = self._errors.get(g)
        if got is None or got.error is None or value > got.error:
            self._errors[g] = ActionError(g, value, pair.hl_trace, False, gap)

    def _completeness(
        self,
        pair: _Pair,
        g: C.GroundAction,
        chain: Chain,
        worlds: list[World],
        witness: Callable[[int], list[C.GroundAction]],
        res: _StepResult,
    ) -> None:
        if chain.frontier:
            return
        hl_t = pair.hl_trace + [g]
        mdp = chain.mdp()
        starts_idx = [t for t, _, _ in chain.trans[0][0].outcomes]
        if chain.deterministic:
            sure = almost_surely(mdp, {chain.term}, "dtmc")
            bad = [k for k, t in enumerate(starts_idx) if t not in sure]
        else:
            # some strategy of the agent, choosing by what it believes (not by the true world),
            # terminates from every world it considers possible. Every start counts: where the
            # refinement does not choose at its first step, the starts are states of their own.
            q, group, _ = quotient(chain)
            qsure = almost_surely(q, {chain.term}, "max")
            bad = [k for k, t in enumerate(starts_idx) if group[t] not in qsure]
        if not bad:
            return
        res.complete_broken = True
        live = set(range(3, len(chain.states)))
        stuck_states = sorted(
            (s for s in live if any(t == chain.stuck for tr in chain.trans[s] for t, _, _ in tr.outcomes)),
            key=lambda x: chain.depth[x],
        )
        # a program that loops without acting is a state that only goes back to itself
        silent = sorted(
            (
                s
                for s in live
                if chain.trans[s] and chain.trans[s][0].option is BLOCKED and chain.trans[s][0].outcomes[0][0] == s
            ),
            key=lambda x: chain.depth[x],
        )
        if stuck_states:
            s = stuck_states[0]
            self._add(
                Violation(
                    "stuck",
                    hl_t,
                    witness(s),
                    f"m({g.pretty()}) gets stuck: {chain.stuck_reasons.get(s, 'it cannot continue')}",
                    hl_action=g,
                )
            )
        # runs that go on for ever: states from which no run ends, terminated or stuck
        ends = can_reach(mdp, {chain.term, chain.stuck})
        forever = sorted((s for s in live if s not in ends), key=lambda x: chain.depth[x])
        if silent:
            s = silent[0]
            self._add(
                Violation(
                    "non-termination",
                    hl_t,
                    witness(s),
                    f"m({g.pretty()}) can run forever: {chain.stuck_reasons[s]}",
                    hl_action=g,
                )
            )
        elif forever:
            s = forever[0]
            cyc = _cycle_hint(chain, s)
            st = chain.states[s]
            assert st is not None
            self._add(
                Violation(
                    "non-termination",
                    hl_t,
                    witness(s),
                    f"m({g.pretty()}) can run forever: after this trace it can never terminate "
                    f"(true world {', '.join(st[1].atom_list())})",
                    [cyc] if cyc else [],
                    hl_action=g,
                )
            )
        elif not stuck_states:
            w = worlds[bad[0]]
            self._add(
                Violation(
                    "non-termination",
                    hl_t,
                    pair.witness.get(w, []),
                    f"m({g.pretty()}) does not terminate with probability 1 from the true "
                    f"world {', '.join(w.atom_list())}",
                    hl_action=g,
                )
            )

    def _hl_str(self, s: World) -> str:
        return ", ".join(s.atom_list()) or "the state where no atom is true"


@dataclass
class _StepResult:
    successors: list[tuple[World, Belief, dict[World, list[C.GroundAction]], float]] = field(default_factory=list)
    sound_broken: bool = False
    complete_broken: bool = False
    bound: str | None = None


def _degree(b: Belief, values: dict[World, bool], want: bool) -> Num:
    """B of the worlds where ``values`` is ``want``, exactly as a condition B(...) computes it (see
    View.degree): 1 or 0 from the support, otherwise the weights summed in the belief's fixed order."""
    assert b.weights is not None
    sat = [w for w in b.ordered() if values[w] == want]
    if len(sat) == len(b.support):
        return one_of(b.exact)
    if not sat:
        return zero_of(b.exact)
    total: Num = zero_of(b.exact)
    for w in sat:
        total += b.weights[w]
    return total


def _cycle_hint(chain: Chain, s: int) -> str | None:
    """A short description of how the run goes on forever from ``s``."""
    seen = {s}
    path = []
    cur = s
    for _ in range(12):
        ts = chain.trans[cur]
        if not ts or not ts[0].outcomes:
            return None
        t, _, a = ts[0].outcomes[0]
        if a is not None:
            path.append(a.pretty())
        if t in seen:
            return "it can go on: " + ", ".join(path) + ", … (and never knows enough to stop)"
        seen.add(t)
        cur = t
    return "it can go on: " + ", ".join(path) + ", …"


def verify_mapping(mapping: C.MappingDef, **kw: object) -> Verification:
    """Whether ``mapping`` (what api.load_mapping returns) is a sound and complete abstraction, with
    the violations and their witnesses; ``kw``: exact, max_pairs, max_depth, max_states."""
    return Verifier(mapping, **kw).run()  # type: ignore[arg-type]
