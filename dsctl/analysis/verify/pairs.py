"""The pairs (high-level state s_h, low-level belief b) reachable from the two initial states by
high-level actions and their refinements, explored; the violations found, grouped.

With Know-based refinements and θ = 1 the support abstraction makes the pairs finite and the check a
proof (explored breadth-first). Otherwise beliefs with weights are explored best-first (the most
likely pairs first) up to a bound, and the answer says how far it got.
"""

from __future__ import annotations

import functools
import heapq
import itertools
import time
from collections.abc import Callable

from ... import core as C
from ...diagnostics import Diagnostic, ModelError
from ...numbers import HALF, ONE, less, rational
from ...semantics.belief import Belief, ties
from ...semantics.engine import Engine
from ...semantics.ground import GroundModel
from ...semantics.model import Model
from ...semantics.world import World
from .error import Errors
from .isomorphism import Isomorphism
from .refinement import EMPTY, Refinements, Trail
from .refinement import Pair as _Pair
from .results import Mismatch, NotIsomorphic, Num, Progress, Verification, Violation, ViolationKind

# as run --enumerate's --epsilon: small enough that every number shown (four significant digits) is exact
DEFAULT_EPSILON = 1e-10


class Verifier:
    """Explores the pairs of one mapping (``max_pairs``, ``max_depth``: bounds on the pairs; ``max_states``
    on each refinement's states; ``max_total_states``: on the states of all refinements together;
    ``epsilon``: with beliefs with weights, where each refinement's exploration stops (None: at a
    bound only); ``max_violations``: groups listed) and checks each high-level action
    from each of them; ``run`` gives the verdict."""

    def __init__(
        self,
        mapping: C.MappingDef,
        *,
        exact: bool = False,
        threshold: Num = ONE,
        max_pairs: int | None = None,
        max_depth: int | None = None,
        max_states: int = 200_000,
        max_total_states: int | None = None,
        max_violations: int = 50,
        list_all: bool = False,
        progress: Callable[[Progress], None] | None = None,
        epsilon: float | None = DEFAULT_EPSILON,
    ):
        if not (less(HALF, threshold) and not less(1, threshold)):
            raise ValueError("the threshold must be in (1/2, 1]")
        self.mapping = mapping
        self.low = GroundModel(mapping.low)
        self.high = Model(mapping.high)
        # every initial world of the low level is followed: the initial belief counts against the bound (E901)
        self.low.bound_initial(max_states, "--max-states")
        self.high.bound_initial(max_states, "--max-states")
        self.exact = exact
        self.threshold: Num = rational(threshold) if exact else float(threshold)  # as shown
        self.know = threshold == 1
        self.max_depth = max_depth
        self.max_violations = max_violations
        self.list_all = list_all
        self.progress = progress
        self.iso = Isomorphism(mapping, self.low, rational(threshold))
        self.actions = self.high.all_ground_actions()
        engines: dict[C.GroundAction, Engine] = {}
        decidable = True
        for g in self.actions:
            eng = Engine(self._program_for(g), exact=exact, representation="beliefs", model=self.low)
            engines[g] = eng
            decidable = decidable and eng.machine.support_decidable and not eng.machine.has_choices
        # beliefs are kept as their support when that is exact: Know-based refinements without choices
        # (the agent makes its choices by its whole belief), and θ = 1 (θ-isomorphism needs weights)
        self.support = decidable and self.know
        self.refinements = Refinements(
            mapping,
            self.high,
            engines,
            self.iso,
            exact=exact,
            threshold=self.threshold,
            support=self.support,
            max_states=max_states,
            epsilon=epsilon,
        )
        # the refinements' states over the whole run: with weights a refinement whose beliefs never
        # settle explores up to --max-states from every pair, so --max-pairs alone does not bound the work
        self.max_total_states = max_total_states if max_total_states is not None else (None if self.support else 50_000)
        self.refinements.max_total_states = self.max_total_states
        self.errors = Errors(self.actions, exact=exact, know=self.know, support=self.support)
        # supports are few and cheap; beliefs with weights may never repeat
        self.max_pairs = max_pairs if max_pairs is not None else (20_000 if self.support else 2_000)
        self.violations: list[Violation] = []
        self.every: list[Violation] = []
        self._groups: dict[object, Violation] = {}
        self.truncated = 0
        self.found = 0  # violations found, in all groups
        self.checked: set[C.GroundAction] = set()  # actions checked from a pair where Poss holds
        self._last = 0.0  # when progress was last reported: at once, then at most every 0.2 s
        self._status = (1, 0, 0, 1)  # pairs found, pairs explored, depth, pairs queued
        # called with the verifier after each violation is recorded (it may raise to stop the run:
        # a search over candidate mappings, verify-mapping --repair, stops one that is already lost)
        self.on_violation: Callable[[Verifier], None] | None = None

    def _program_for(self, g: C.GroundAction) -> C.ProgramDef:
        act = self.mapping.high.actions[g.name]
        main = C.PAction(act, tuple(C.Const(v) for v in g.args))
        return C.ProgramDef(f"m({g.pretty()})", self.mapping.high, {}, main, self.mapping, sources=self.mapping.sources)

    def mismatches(self, s_h: World, b: Belief) -> list[Mismatch]:
        """The atoms on which ``s_h`` and ``b`` are not θ-isomorphic (none: they are)."""
        return self.iso.mismatches(s_h, b)

    def _iso_violation(
        self,
        kind: ViolationKind,
        hl: list[C.GroundAction],
        ll: list[C.GroundAction],
        s_h: World,
        b: Belief,
        g: C.GroundAction | None,
    ) -> bool:
        """Record that the pair (s_h, b) is not θ-isomorphic, if it is not."""
        mms = self.iso.mismatches(s_h, b)
        if mms:
            self._add(Violation(kind, hl, ll, NotIsomorphic(s_h, tuple(mms)), self.threshold, hl_action=g))
        return bool(mms)

    # ------------------------------------------------------------ violations, grouped

    def _add(self, v: Violation) -> None:
        """Group violations by kind and high-level action: the group shows the shortest witness and how
        many violations it stands for. With ``list_all`` every violation is kept as well."""
        self.found += 1
        self._group(v)
        if self.on_violation is not None:
            self.on_violation(self)

    def _group(self, v: Violation) -> None:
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
        """The exploration, as a queue of checks (one ground high-level action from one pair).

        The work is spread over the actions: a check of an action that has not yet been checked where
        Poss(A) holds goes first (it gives the action its abstraction error and its completeness
        check), and while such actions are left a check gets only a share of what is left of
        --max-total-states, so that one refinement whose beliefs never settle cannot take it all.
        Within that, checks go as the pairs do: breadth-first for supports (a proof: every pair is
        explored), the pair whose witness run is most likely first for beliefs with weights."""
        ties_before = ties()
        s_h0 = self._hl_initial()
        b0 = Belief.initial(self.low, exact=self.exact, support_only=self.support)
        init_w: dict[World, Trail] = {w: EMPTY for w in b0.support}
        iso_broken = self._iso_violation("initial state", [], [], s_h0, b0, None)
        weighted = b0.weights is not None and not self.exact  # float weights: merges must be proved
        b0_exact = functools.partial(Belief.initial, self.low, exact=True) if weighted else None
        start = _Pair(s_h0, b0, [], init_w, 0, 1.0, b0_exact)
        # each pair's exact belief on demand, to prove that a pair found again is the same (issue 17, item 2)
        seen: dict[object, Callable[[], Belief] | None] = {(s_h0, b0.key()): b0_exact}
        counter = itertools.count()
        # a check: (0 if it is its action's first where Poss holds else 1, the pair's priority, its
        # depth, order queued, the action's index, whether Poss holds, the pair's number, the pair)
        heap: list[tuple[int, float, int, int, int, bool, int, _Pair]] = []
        left: dict[int, int] = {}  # the checks not yet made of each pair queued, by its number
        numbers = itertools.count()
        pair_bounds: list[str] = []  # bounds that left pairs unexplored
        step_bounds: list[str] = []  # bounds that cut a refinement short

        def first(k: int, poss: bool) -> int:
            return 0 if poss and self.actions[k] not in self.checked else 1

        def push(p: _Pair) -> None:
            if self.max_depth is not None and p.depth >= self.max_depth:
                _note(pair_bounds, f"--max-depth {self.max_depth}")
                return
            prio = float(p.depth) if self.support else -p.prob
            num = next(numbers)
            left[num] = len(self.actions)
            for k, g in enumerate(self.actions):
                poss = self.high.poss(g, p.s_h)
                heapq.heappush(heap, (first(k, poss), prio, p.depth, next(counter), k, poss, num, p))

        push(start)
        beyond: set[object] = set()  # pairs found beyond --max-pairs
        pairs = 1
        explored = 0
        depth = 0
        sound_broken = complete_broken = False
        errors: list[Diagnostic] = []
        rounded_pairs = 0
        while heap and not errors:
            item = heapq.heappop(heap)
            cls, _, _, _, k, poss, num, pair = item
            if cls != first(k, poss):
                # the action has been checked where Poss holds since this check was queued
                heapq.heappush(heap, (first(k, poss), *item[1:]))
                continue
            if self.max_total_states is not None and self.refinements.ll_states >= self.max_total_states:
                # the check is not made: its pair counts as queued
                _note(pair_bounds, f"--max-total-states {self.max_total_states}")
                break
            g = self.actions[k]
            try:
                res = self.refinements.step(
                    pair, g, self._report if self.progress is not None else None, budget=self._budget(g, poss)
                )
            except ModelError as exc:
                errors = exc.diagnostics
                break
            left[num] -= 1
            if not left[num]:
                del left[num]
                explored += 1
                depth = max(depth, pair.depth)
            if res.poss:
                self.checked.add(g)
            for v in res.violations:
                self._add(v)
            if res.effect_broken:
                self.errors.effect_broken.add(g)
            if res.error is not None:
                self.errors.record(g, pair.hl_trace, res.error)
            sound_broken |= res.sound_broken
            complete_broken |= res.complete_broken
            rounded_pairs += res.rounded
            if res.bound:
                _note(step_bounds, res.bound)
                if res.poss:
                    self.errors.cut.add(g)
            for (s_h2, b2, witness, p2), ex2 in zip(res.successors, res.successor_exact):
                key = (s_h2, b2.key())
                if key in seen:
                    if weighted and len(b2.support) > 1 and not _same(seen[key], ex2):
                        rounded_pairs += 1  # equal to 12 digits, not proved equal (one world: weight 1)
                    continue
                if pairs >= self.max_pairs:
                    _note(pair_bounds, f"--max-pairs {self.max_pairs}")
                    beyond.add(key)
                    continue
                seen[key] = ex2
                pairs += 1
                w0 = next(iter(witness.values())).to_list()
                if self._iso_violation("isomorphism", pair.hl_trace + [g], w0, s_h2, b2, g):
                    # what follows a pair that is not θ-isomorphic would only repeat this violation's
                    # consequences (a high-level action whose refinement cannot work there): the
                    # pair is reported, not explored
                    iso_broken = True
                    continue
                push(_Pair(s_h2, b2, pair.hl_trace + [g], witness, pair.depth + 1, pair.prob * p2, ex2))
            self._status = (pairs, explored, depth, len(left))
            self._report(0)
        bounds = pair_bounds + [b for b in step_bounds if b not in pair_bounds]
        if errors:
            bounds = ["the exploration stopped at an error of the theories"]
        else:
            if rounded_pairs:
                # the pairs or a refinement's chain closed only because float beliefs that agree to 12
                # digits were taken for one: what exact arithmetic would find beyond them is not known
                # (DESIGN.md 2)
                bounds.append(f"{rounded_pairs} merges of float beliefs equal only to 12 digits; --exact decides")
            tied = ties() - ties_before
            if tied and not self.exact:
                # a float degree of belief within 1e-9 of a threshold was taken as equal to it: exact
                # arithmetic may decide that comparison otherwise (DESIGN.md 2)
                bounds.append(
                    f"{tied} comparisons of a float degree of belief within 1e-9 of a number; --exact decides"
                )
        return self._verdict(
            pairs=pairs,
            explored=explored,
            depth=depth,
            queued=len(left) + len(beyond),
            bounds=bounds,
            sound_broken=sound_broken or iso_broken,
            complete_broken=complete_broken or iso_broken,
            errors=errors,
        )

    def _budget(self, g: C.GroundAction, poss: bool) -> int | None:
        """What a check of ``g`` may explore of --max-total-states (None: no such bound). While k actions
        have not been checked where Poss holds, a check gets 1/(k+1) of what is left, and a first check
        of one of them where Poss holds 1/k: whatever a refinement does, the others keep their share."""
        if self.max_total_states is None:
            return None
        rest = max(1, self.max_total_states - self.refinements.ll_states)
        k = sum(1 for a in self.actions if a not in self.checked)
        if k == 0:
            return rest
        return max(1, rest // (k if poss and g not in self.checked else k + 1))

    def _verdict(
        self,
        *,
        pairs: int,
        explored: int,
        depth: int,
        queued: int,
        bounds: list[str],
        sound_broken: bool,
        complete_broken: bool,
        errors: list[Diagnostic],
    ) -> Verification:
        """The verdict: False where a violation was found; otherwise True only where nothing was cut (no
        bound, no --epsilon, no error of the theories), else None (bounded, exit status 3)."""
        bounded = bool(bounds)
        sound = False if sound_broken else (None if bounded else True)
        complete = False if complete_broken else (None if bounded else True)
        return Verification(
            self.mapping.path,
            "support" if self.support else "beliefs",
            sound,
            complete,
            bounded,
            pairs,
            len(self.actions),
            self.refinements.ll_states,
            self.violations,
            bounds[0] if bounds else None,
            self.truncated,
            errors,
            threshold=self.threshold,
            depth=depth,
            margin=self.iso.margin,
            action_errors=self.errors.result(),
            all_violations=self.every if self.list_all else None,
            queued=queued,
            expanded=explored,
            found=self.found,
            sources=self.mapping.sources,
            bounds=bounds,
            epsilon=self.refinements.epsilon if not self.support else None,
        )

    def _report(self, ll_now: int) -> None:
        """Tell the progress display where the exploration is (``ll_now``: states of the refinement
        being explored)."""
        if self.progress is None or time.monotonic() - self._last < 0.2:
            return
        self._last = time.monotonic()
        pairs, explored, depth, queued = self._status
        ll = self.refinements.ll_states + ll_now
        self.progress(Progress(pairs, explored, queued, depth, len(self._groups), self.iso.margin, ll))

    def _hl_initial(self) -> World:
        """The high-level initial state, a world of ``self.high`` (worlds of another Model of the same
        theory are other objects: the initial pair would not be recognised when it recurs)."""
        b0 = self.high.initial_belief()
        if len(b0) != 1:
            next(iter(self.refinements.engines.values())).hl_initial()  # raises E741, with the place
        return b0[0][0]


def _note(bounds: list[str], why: str) -> None:
    """A bound hit, named once, in the order first hit."""
    if why not in bounds:
        bounds.append(why)


def _same(a: Callable[[], Belief] | None, b: Callable[[], Belief] | None) -> bool:
    """Whether two exact beliefs given on demand are equal (False when one is not known)."""
    return a is not None and b is not None and a().key() == b().key()


def verify_mapping(
    mapping: C.MappingDef,
    *,
    exact: bool = False,
    threshold: Num = ONE,
    max_pairs: int | None = None,
    max_depth: int | None = None,
    max_states: int = 200_000,
    max_total_states: int | None = None,
    max_violations: int = 50,
    list_all: bool = False,
    progress: Callable[[Progress], None] | None = None,
    epsilon: float | None = DEFAULT_EPSILON,
) -> Verification:
    """Whether ``mapping`` (what api.load_mapping returns) is a sound and complete abstraction, with
    the violations and their witnesses (the options as for :class:`Verifier`)."""
    return Verifier(
        mapping,
        exact=exact,
        threshold=threshold,
        max_pairs=max_pairs,
        max_depth=max_depth,
        max_states=max_states,
        max_total_states=max_total_states,
        max_violations=max_violations,
        list_all=list_all,
        progress=progress,
        epsilon=epsilon,
    ).run()
