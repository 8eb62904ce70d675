"""verify-mapping: is a refinement mapping a sound and complete abstraction? (DESIGN.md 1.4)

The pairs (high-level state s_h, low-level belief b) reachable from the two initial states by
high-level actions and their refinements are explored breadth-first. For every pair and every
ground high-level action A:
  1. s_h and b are m-isomorphic: s_h |= F(n) iff Know(m(F(n))), and s_h |/= F(n) iff Know(~m(F(n)));
  2. soundness: if a run of m(A) from b terminates (for some true world in its support), Poss(A)
     holds in s_h and every terminating run ends in a belief m-isomorphic to do(A, s_h);
  3. completeness: if Poss(A) holds in s_h, m(A) terminates with probability 1 and never gets stuck,
     from every true world in the support of b.
With Know-based refinements the support abstraction makes the pairs finite and the check a proof;
otherwise beliefs with weights are explored up to a bound, and the answer says it is bounded.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass, field

from .. import core as C
from ..diagnostics import Diagnostic, ModelError
from ..numbers import one_of, prob, short, zero_of
from ..semantics.belief import Belief
from ..semantics.engine import Engine
from ..semantics.model import Model, model_error_with
from ..semantics.world import World
from .chain import BLOCKED, Chain, explore, quotient
from .markov import almost_surely, can_reach

KINDS = ("initial state", "isomorphism", "precondition", "effect", "non-termination", "stuck")


@dataclass
class Violation:
    kind: str
    hl_trace: list[C.GroundAction]
    ll_trace: list[C.GroundAction]
    message: str
    details: list[str] = field(default_factory=list)
    hl_action: C.GroundAction | None = None
    occurrences: int = 1  # pairs where the same violation was found (the first, shortest, is shown)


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
    truncated: int = 0  # violations not listed
    errors: list[Diagnostic] = field(default_factory=list)  # the theories broke a rule while exploring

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


def _ground_hl_atoms(hl: C.TheoryDef) -> list[tuple[C.FluentSig, tuple[C.Value, ...]]]:
    out = []
    for f in hl.fluents.values():
        sorts = list(f.params) + ([f.result] if f.result is not None else [])
        for combo in itertools.product(*[s.values for s in sorts]):
            out.append((f, tuple(combo)))
    return out


def _ground_hl_actions(model: Model) -> list[C.GroundAction]:
    return model.all_ground_actions()


class Verifier:
    def __init__(
        self,
        mapping: C.MappingDef,
        *,
        exact: bool = False,
        max_pairs: int = 20_000,
        max_depth: int | None = None,
        max_states: int = 200_000,
        max_violations: int = 50,
    ):
        self.mapping = mapping
        self.low = Model(mapping.low)
        self.high = Model(mapping.high)
        self.exact = exact
        self.max_pairs = max_pairs
        self.max_depth = max_depth
        self.max_states = max_states
        self.max_violations = max_violations
        self.atoms = _ground_hl_atoms(mapping.high)
        self.actions = _ground_hl_actions(self.high)
        self.engines: dict[C.GroundAction, Engine] = {}
        decidable = True
        for g in self.actions:
            eng = Engine(self._program_for(g), exact=exact, representation="beliefs", model=self.low)
            self.engines[g] = eng
            decidable = decidable and eng.machine.support_decidable and not eng.machine.has_choices
        # beliefs are kept as their support when that is exact: Know-based refinements without choices
        # (the agent makes its choices by its whole belief)
        self.support = decidable
        self.violations: list[Violation] = []
        self._seen: dict[object, Violation] = {}
        self._mapped: dict[tuple[str, tuple[C.Value, ...], World], bool] = {}
        self.truncated = 0
        self.ll_states = 0

    def _program_for(self, g: C.GroundAction) -> C.ProgramDef:
        act = self.mapping.high.actions[g.name]
        main = C.PAction(act, tuple(C.Const(v) for v in g.args))
        return C.ProgramDef(f"m({g.pretty()})", self.mapping.high, {}, main, self.mapping)

    # ------------------------------------------------------------ m-isomorphism

    def mapped_holds(self, f: C.FluentSig, args: tuple[C.Value, ...], w: World) -> bool:
        key = (f.name, args, w)
        got = self._mapped.get(key)
        if got is None:
            entry = self.mapping.fluents[f.name]
            got = self.low.ev.holds(entry.formula, dict(zip(entry.params, args)), w)
            self._mapped[key] = got
        return got

    def isomorphism_problems(self, s_h: World, b: Belief) -> list[str]:
        out = []
        for f, args in self.atoms:
            atom = f"{f.name}({', '.join(C.format_value(a) for a in args)})" if args else f.name
            true_h = args in s_h.ext(f.name)
            values = {w: self.mapped_holds(f, args, w) for w in b.worlds()}
            if true_h and not all(values.values()):
                bad = [w for w, v in values.items() if not v]
                out.append(
                    f"{atom} holds at the high level, but the agent does not know m({atom}): "
                    f"{self._degree(b, values, True)}; it is false in {self._worlds(b, bad)}"
                )
            if not true_h and any(values.values()):
                bad = [w for w, v in values.items() if v]
                out.append(
                    f"{atom} is false at the high level, but the agent does not know ¬m({atom}): "
                    f"{self._degree(b, values, True)}; m({atom}) is true in {self._worlds(b, bad)}"
                )
        return out

    def _degree(self, b: Belief, values: dict[World, bool], want: bool) -> str:
        if b.weights is None:
            n = sum(1 for v in values.values() if v == want)
            return f"it holds in {n} of the {len(values)} possible worlds"
        total = sum((b.weights[w] for w, v in values.items() if v), zero_of(b.exact))
        return f"B(m(…)) = {short(total)}"

    def _worlds(self, b: Belief, ws: list[World]) -> str:
        parts = []
        for w in ws[:4]:
            label = ", ".join(w.atom_list()) or "{}"
            parts.append(f"{label} ({prob(b.weights[w])})" if b.weights is not None else label)
        return ", ".join(parts) + (" …" if len(ws) > 4 else "")

    # ------------------------------------------------------------ the exploration

    def _add(self, v: Violation) -> None:
        """Record a violation once per kind, high-level action and reason; breadth-first order makes the
        first witness the shortest; later ones only count."""
        key = (v.kind, v.hl_action, _without_world(v.message))
        seen = self._seen.get(key)
        if seen is not None:
            seen.occurrences += 1
        elif len(self.violations) < self.max_violations:
            self._seen[key] = v
            self.violations.append(v)
        else:
            self.truncated += 1

    def run(self) -> Verification:
        s_h0 = self._hl_initial()
        b0 = Belief.initial(self.low, exact=self.exact, support_only=self.support)
        init_w: dict[World, list[C.GroundAction]] = {w: [] for w in b0.support}
        probs = self.isomorphism_problems(s_h0, b0)
        for p in probs:
            self._add(Violation("initial state", [], [], p))
        start = _Pair(s_h0, b0, [], init_w, 0)  # type: ignore[arg-type]
        seen = {(s_h0, b0.key())}
        queue: deque[_Pair] = deque([start])
        pairs = 1
        bounded_reason = None
        sound_broken = complete_broken = False
        iso_broken = bool(probs)
        errors: list[Diagnostic] = []
        while queue and not errors:
            pair = queue.popleft()
            if self.max_depth is not None and pair.depth >= self.max_depth:
                bounded_reason = bounded_reason or f"--max-depth {self.max_depth}"
                continue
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
                for s_h2, b2, witness in res.successors:
                    key = (s_h2, b2.key())
                    if key in seen:
                        continue
                    if pairs >= self.max_pairs:
                        bounded_reason = bounded_reason or f"--max-pairs {self.max_pairs}"
                        continue
                    seen.add(key)
                    pairs += 1
                    probs = self.isomorphism_problems(s_h2, b2)
                    if probs:
                        iso_broken = True
                        w0 = next(iter(witness.values()))
                        for p in probs:
                            self._add(Violation("isomorphism", pair.hl_trace + [g], w0, p, hl_action=g))
                    queue.append(_Pair(s_h2, b2, pair.hl_trace + [g], witness, pair.depth + 1))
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
        )

    def _hl_initial(self) -> World:
        s = next(iter(self.engines.values())).hl_initial()
        assert s is not None
        return s

    def _step(self, pair: _Pair, g: C.GroundAction) -> _StepResult:
        eng = self.engines[g]
        cfg0 = eng.machine.initial()
        worlds = pair.b.worlds()
        one = one_of(self.exact)
        starts = [(cfg0, w, pair.b, one) for w in worlds]
        try:
            chain = explore(eng, max_states=self.max_states, starts=starts)
        except ModelError as exc:
            hl = ", ".join(a.pretty() for a in pair.hl_trace)
            raise model_error_with(exc, f"in m({g.pretty()}) after the high-level trace ⟨{hl}⟩") from None
        self.ll_states += chain.n_states
        res = _StepResult()
        if chain.frontier:
            res.bound = f"--max-states {self.max_states}"
        poss = self.high.poss(g, pair.s_h)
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
        succ: dict[object, tuple[Belief, dict[World, list[C.GroundAction]]]] = {}
        effect_reported = False
        for s in finals:
            st = chain.states[s]
            assert st is not None
            _, w, b = st
            if poss and s_h2 is not None:
                probs = self.isomorphism_problems(s_h2, b)
                if probs and not effect_reported:
                    res.sound_broken = True
                    effect_reported = True
                    self._add(
                        Violation(
                            "effect",
                            hl_t,
                            witness(s),
                            f"m({g.pretty()}) ends in a belief that is not m-isomorphic to the high-level "
                            f"state after it, {self._hl_str(s_h2)}",
                            probs,
                            hl_action=g,
                        )
                    )
                key = b.key()
                entry = succ.setdefault(key, (b, {}))
                entry[1].setdefault(w, witness(s))
        if poss:
            for b, wit in succ.values():
                res.successors.append((s_h2, b, wit))  # type: ignore[arg-type]
            # completeness: from every world the agent considers possible, m(A) terminates with probability
            # 1 and never gets stuck (for a refinement with choices: under the agent's best strategy)
            mdp = chain.mdp()
            if not chain.frontier:
                starts_idx = [t for t, _, _ in chain.trans[0][0].outcomes]
                if chain.deterministic:
                    sure = almost_surely(mdp, {chain.term}, "dtmc")
                    bad = [k for k, t in enumerate(starts_idx) if t not in sure]
                else:
                    # some strategy of the agent, choosing by what it believes (not by the true world),
                    # terminates from every world it considers possible
                    q, group, _ = quotient(chain)
                    qsure = almost_surely(q, {chain.term}, "max")
                    bad = [] if group[starts_idx[0]] in qsure else list(range(len(starts_idx)))
                if bad:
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
                            if chain.trans[s]
                            and chain.trans[s][0].option is BLOCKED
                            and chain.trans[s][0].outcomes[0][0] == s
                        ),
                        key=lambda x: chain.depth[x],
                    )
                    real_stuck = stuck_states
                    if real_stuck:
                        s = real_stuck[0]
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
                        self._add(
                            Violation(
                                "non-termination",
                                hl_t,
                                witness(s),
                                f"m({g.pretty()}) can run forever: after this trace it can never terminate "
                                f"(true world {', '.join(chain.states[s][1].atom_list())})",  # type: ignore[index]
                                [cyc] if cyc else [],
                                hl_action=g,
                            )
                        )
                    elif not real_stuck:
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
        return res

    def _hl_str(self, s: World) -> str:
        return ", ".join(s.atom_list()) or "the state where no atom is true"


@dataclass
class _StepResult:
    successors: list[tuple[World, Belief, dict[World, list[C.GroundAction]]]] = field(default_factory=list)
    sound_broken: bool = False
    complete_broken: bool = False
    bound: str | None = None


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


def _without_world(message: str) -> str:
    """A violation's reason without the true world it names, to tell repetitions apart."""
    import re

    return re.sub(r"\(true world [^)]*\)|in the true world \{[^}]*\}", "", message)


def verify_mapping(mapping: C.MappingDef, **kw: object) -> Verification:
    return Verifier(mapping, **kw).run()  # type: ignore[arg-type]
