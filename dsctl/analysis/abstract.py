"""``dsctl abstract``: the high-level theory derived from the low-level theory and a mapping (issue 22,
item 2).

The mapping names a high-level theory; of it only the declarations (sorts, fluents, actions) are
read. From the initial low-level belief the initial high-level state is read off through the
mapping (each ground high-level atom known true or known false, or with θ < 1 believed to at least
θ either way; an atom that is neither is *undetermined*). Then the pairs (high-level state, low-level
belief) are explored breadth-first (beliefs kept as their support) or most likely first (beliefs with
weights), as verify-mapping explores them: for every ground high-level action A the refinement m(A)
is run from the belief, from every true world it considers possible, and what it can end in is read
off through the mapping. Poss(A) holds in a state where some run of m(A) terminates; the effect of A
is the state its ends read as (deterministic when all ends agree; otherwise every outcome with its
probability). The theory is then written from what was observed: the initial state, a precondition
axiom and one successor state axiom per fluent, each correct on every state explored (a condition
over the atoms is found that separates the states where A is possible, or where an atom holds after
A, from the others), and the default likelihood and oi axioms of a theory without noise.

What is proved: with the support abstraction (θ = 1, Know-based refinements without choices) the
pairs and every refinement's chain are finite and explored to the end, and the derived behaviour is
exact. Otherwise (beliefs with weights) the exploration stops at a bound or at ``epsilon``, and the
result says so: the probabilities are then lower bounds, with the unexplored probability beside them.
"""

from __future__ import annotations

import heapq
import itertools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from .. import core as C
from ..diagnostics import Diagnostic, DsctlError, ModelError, error, printable
from ..lang import syntax as S
from ..lang.check import check_mapping, check_theory
from ..lang.loader import Loader
from ..lang.parse import parse_file, parse_text
from ..numbers import ONE, less, one_of, rational, zero_of
from ..semantics.belief import Belief
from ..semantics.model import Model, model_error_with
from ..semantics.world import Atom, World, atom_key, atom_str
from ..sources import SourceMap
from .chain import Chain, explore, quotient
from .frontier import BestFirst
from .markov import almost_surely, reach
from .verify import Verification, Verifier, verify_mapping
from .verify.error import PathProbs
from .verify.isomorphism import degree
from .verify.pairs import DEFAULT_EPSILON
from .verify.results import Num

StateKey = frozenset[Atom]  # a high-level state: its true ground atoms


# ---------------------------------------------------------------- loading


@dataclass
class Sources:
    """What ``abstract`` reads: the mapping over the declarations of its high-level theory only
    (``mapping``), the mapping over the written high-level theory when that loads (``written``), and
    the syntax of the declarations (``declarations``), copied into the derived theory."""

    mapping: C.MappingDef
    written: C.MappingDef | None
    declarations: tuple[S.TheoryItem, ...]
    map_tree: S.MappingFile
    written_errors: list[Diagnostic]
    high_path: str


_DECLARATIONS = (S.SortDecl, S.FluentDecl, S.ActionDecl, S.DefDecl)


def load(path: str | Path, free_vars: str = "forall", sources: SourceMap | None = None) -> Sources:
    """The mapping at ``path`` with its theories; the high-level theory is read for its declarations
    only, so that it may have no axioms at all (then there is nothing to compare the derived one with)."""
    sources = sources if sources is not None else SourceMap()
    loader = Loader(free_vars=free_vars, sources=sources)
    from ..lang.files import expect_kind

    expect_kind(path, "map")
    loaded = loader.load(path, "map")
    if loaded.mapping is not None:
        written: C.MappingDef | None = loaded.mapping
        written_errors: list[Diagnostic] = []
    else:
        written = None
        written_errors = loader.diagnostics()
    tree = loaded.syntax
    if not isinstance(tree, S.MappingFile):
        raise DsctlError(loader.diagnostics() or [error("E005", f"{path} has errors")])
    dirs = {d.kind: d for d in tree.directives}
    if "high" not in dirs or "low" not in dirs:
        raise DsctlError(loader.diagnostics())
    base = Path(path).parent
    # the files the mapping names, as the loader found them (a missing one is its located E004)
    low = loader.files.get(loader._key(base / dirs["low"].target))
    high_path = base / dirs["high"].target
    high = loader.files.get(loader._key(high_path))
    if low is None or low.theory is None or high is None:
        raise DsctlError(loader.diagnostics())
    res = parse_file(high_path, "bat", sources)
    if res.tree is None or not isinstance(res.tree, S.TheoryFile):
        raise DsctlError(loader.diagnostics() or list(res.diagnostics))
    decls = tuple(i for i in res.tree.items if isinstance(i, _DECLARATIONS))
    # the declarations alone, with a placeholder initial state (every atom false), which nothing reads
    placeholder = S.Initially("known", (S.Alternative(S.Bool(True)),))
    decl_tree = S.TheoryFile(str(high_path), decls + (placeholder,))
    decl_th, diags = check_theory(decl_tree, free_vars, sources)
    if any(d.is_error for d in diags):
        raise DsctlError([d for d in diags if d.is_error])
    m, mdiags = check_mapping(tree, decl_th, low.theory, sources)
    if m is None or any(d.is_error for d in mdiags):
        raise DsctlError([d for d in mdiags if d.is_error] or loader.diagnostics())
    return Sources(m, written, decls, tree, [d for d in written_errors if d.is_error], str(high_path))


# ---------------------------------------------------------------- what was observed


@dataclass
class HLState:
    """A high-level state read off a low-level belief: its true atoms, and the atoms neither believed
    true nor believed false (θ) there, which the state counts as false."""

    index: int
    atoms: StateKey
    undetermined: tuple[str, ...] = ()
    explored: bool = False  # the actions were tried from a belief of this state
    functional: frozenset[str] = frozenset()  # the functional fluents, written  level = 0

    def atom_list(self) -> list[str]:
        return [atom_str(a, compact=False, functional=self.functional) for a in sorted(self.atoms, key=atom_key)]


@dataclass
class Outcome:
    """One way m(A) can end from the beliefs of a state: in a state (``state``), or ``stuck``,
    running for ever (``diverges``), or beyond a bound (``unexplored``); with its probability, as an
    interval over the beliefs of the state and (beliefs kept as supports) the true worlds."""

    kind: str  # "state" | "stuck" | "diverges" | "unexplored"
    state: int | None
    low: Num
    high: Num


@dataclass
class Cell:
    """What m(A) did from the beliefs reached with one high-level state."""

    state: int
    action: C.GroundAction
    beliefs: int = 0  # the beliefs of the state it was run from
    terminates: bool = False  # some run terminates: Poss(A) is derived to hold
    complete: bool | None = True  # terminates with probability 1 from every belief (None: a bound cut it)
    bounded: bool = False
    outcomes: dict[tuple[str, int | None], list[Num]] = field(default_factory=dict)
    effect: int | None = None  # the outcome written into the theory
    hl_trace: list[C.GroundAction] = field(default_factory=list)  # how the state was first reached

    @property
    def poss(self) -> bool:
        return self.terminates

    @property
    def deterministic(self) -> bool:
        return sum(1 for k, _ in self.outcomes if k == "state") <= 1

    def outcome_list(self) -> list[Outcome]:
        order = {"state": 0, "stuck": 1, "diverges": 2, "unexplored": 3}
        items = sorted(self.outcomes.items(), key=lambda kv: (order[kv[0][0]], kv[0][1] or 0))
        return [Outcome(k, s, lo, hi) for (k, s), (lo, hi) in items]


@dataclass
class Issue:
    """Something the derived theory cannot say exactly (data, phrased by the renderers)."""

    kind: str  # "undetermined" | "not deterministic" | "not almost surely"
    state: int
    action: C.GroundAction | None
    atoms: tuple[str, ...] = ()


@dataclass
class Difference:
    """A way the written high-level theory's reachable behaviour differs from the derived one."""

    kind: str  # "initial state" | "transition" | "state"
    state: tuple[str, ...]
    action: str | None
    written: str | None
    derived: str | None


@dataclass
class Comparison:
    written_path: str
    equivalent: bool
    differences: list[Difference]
    written_states: int
    derived_states: int
    written_transitions: int
    derived_transitions: int


@dataclass
class Abstraction:
    """The result of ``dsctl abstract``."""

    mapping_path: str
    high_path: str
    threshold: Num
    representation: str  # "support" | "beliefs"
    states: list[HLState]
    cells: list[Cell]
    actions: list[C.GroundAction]
    issues: list[Issue]
    bounds: list[str]
    pairs: int
    ll_states: int
    text: str = ""
    comparison: Comparison | None = None
    verification: Verification | None = None
    check_errors: list[Diagnostic] = field(default_factory=list)  # the derived text does not check (a defect)
    written_errors: list[Diagnostic] = field(default_factory=list)
    epsilon: float | None = None

    @property
    def bounded(self) -> bool:
        return bool(self.bounds)

    @property
    def exact(self) -> bool:
        """Nothing was cut, every outcome deterministic and every atom determined."""
        return not self.bounds and not self.issues

    def cell(self, state: int, action: C.GroundAction) -> Cell | None:
        for c in self.cells:
            if c.state == state and c.action == action:
                return c
        return None


# ---------------------------------------------------------------- the exploration


@dataclass
class _Pair:
    state: int
    b: Belief
    hl_trace: list[C.GroundAction]
    depth: int
    prob: float


class Abstractor:
    """Explores the pairs of a mapping over the declarations of its high-level theory (the options as
    for verify-mapping's :class:`Verifier`, whose refinements' engines it drives)."""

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
        epsilon: float | None = DEFAULT_EPSILON,
    ):
        self.v = Verifier(
            mapping,
            exact=exact,
            threshold=threshold,
            max_pairs=max_pairs,
            max_depth=max_depth,
            max_states=max_states,
            max_total_states=max_total_states,
            epsilon=epsilon,
        )
        self.mapping = mapping
        self.exact = exact
        # float beliefs with weights taken for one because they agree to 12 digits, not proved equal
        # (pairs found again, refinement states, end beliefs): then nothing derived is exact (DESIGN.md 2)
        self.rounded = 0
        self.theta = rational(threshold)
        self.know = self.theta == 1
        self.support = self.v.support
        self.iso = self.v.iso
        self.actions = self.v.actions
        self.max_pairs = self.v.max_pairs
        self.max_depth = max_depth
        self.max_states = max_states
        self.max_total_states = self.v.max_total_states
        self.epsilon = epsilon
        self.states: list[HLState] = []
        self._index: dict[tuple[StateKey, tuple[str, ...]], int] = {}
        self._recorded: set[tuple[str, int | None]] = set()  # the outcomes of the belief being run
        self._functional = frozenset(f.name for f in mapping.high.fluents.values() if f.functional)
        self.ll_states = 0

    def read_state(self, b: Belief) -> tuple[StateKey, tuple[str, ...]]:
        """The high-level state ``b`` reads as through the mapping, and the atoms it leaves undetermined."""
        ws = b.worlds()
        true: list[Atom] = []
        undetermined: list[str] = []
        for f, args in self.iso.atoms:
            values = {w: self.iso.mapped_holds(f, args, w) for w in ws}
            if self.know:
                yes = all(values.values())
                no = not any(values.values())
            else:
                yes = not less(degree(b, values, True), self.theta)
                no = not less(degree(b, values, False), self.theta)
            if yes:
                true.append((f.name, args))
            elif not no:
                undetermined.append(atom_str((f.name, args), compact=False, functional=self._functional))
        return frozenset(true), tuple(undetermined)

    def _state(self, key: StateKey, undetermined: tuple[str, ...]) -> int:
        i = self._index.get((key, undetermined))
        if i is None:
            i = len(self.states)
            self._index[(key, undetermined)] = i
            self.states.append(HLState(i, key, undetermined, functional=self._functional))
        return i

    def run(self) -> Abstraction:
        b0 = Belief.initial(self.v.low, exact=self.exact, support_only=self.support)
        key0, und0 = self.read_state(b0)
        s0 = self._state(key0, und0)
        issues: list[Issue] = []
        if und0:
            issues.append(Issue("undetermined", s0, None, und0))
        cells: dict[tuple[int, C.GroundAction], Cell] = {}
        bounds: list[str] = []
        seen = {(s0, b0.key())}
        heap: list[tuple[float, int, _Pair]] = []
        counter = itertools.count()
        start = _Pair(s0, b0, [], 0, 1.0)
        heapq.heappush(heap, (0.0, next(counter), start))
        pairs = 1
        while heap:
            _, _, pair = heapq.heappop(heap)
            st = self.states[pair.state]
            st.explored = True
            for g in self.actions:
                if self.max_total_states is not None and self.ll_states >= self.max_total_states:
                    _note(bounds, f"--max-total-states {self.max_total_states}")
                    break
                cell = cells.get((pair.state, g))
                if cell is None:
                    cell = cells[(pair.state, g)] = Cell(pair.state, g, hl_trace=list(pair.hl_trace))
                for s2, b2, p in self._step(pair, g, cell, bounds):
                    key = (s2, b2.key())
                    if key in seen:
                        self.rounded += self._merged(b2)
                        continue
                    if self.states[s2].undetermined:
                        continue  # the state is not defined there: reported, not explored
                    if pairs >= self.max_pairs:
                        _note(bounds, f"--max-pairs {self.max_pairs}")
                        continue
                    if self.max_depth is not None and pair.depth + 1 > self.max_depth:
                        _note(bounds, f"--max-depth {self.max_depth}")
                        continue
                    seen.add(key)
                    pairs += 1
                    nxt = _Pair(s2, b2, pair.hl_trace + [g], pair.depth + 1, pair.prob * p)
                    prio = float(nxt.depth) if self.support else -nxt.prob
                    heapq.heappush(heap, (prio, next(counter), nxt))
            else:
                continue
            break
        if self.rounded:
            _note(bounds, f"{self.rounded} merges of float beliefs equal only to 12 digits; --exact decides")
        out = list(cells.values())
        for c in out:
            self._decide(c, issues)
        for s in self.states:
            if s.undetermined and s.index != s0:
                by = next((c for c in out if ("state", s.index) in c.outcomes), None)
                issues.append(Issue("undetermined", s.index, by.action if by else None, s.undetermined))
        return Abstraction(
            self.mapping.path,
            self.mapping.high.path,
            self.v.threshold,
            "support" if self.support else "beliefs",
            self.states,
            out,
            self.actions,
            issues,
            bounds,
            pairs,
            self.ll_states,
            epsilon=self.epsilon if not self.support else None,
        )

    def _merged(self, b: Belief) -> int:
        """1 when ``b`` was taken for a belief found before by its 12-digit key without proof that the
        two are equal: float weights over more than one world (one world has weight 1 exactly)."""
        return int(not self.exact and b.weights is not None and len(b.support) > 1)

    def _decide(self, c: Cell, issues: list[Issue]) -> None:
        """Poss and the effect written for one cell, and what cannot be said exactly."""
        if c.terminates and c.complete is False:
            issues.append(Issue("not almost surely", c.state, c.action))
        if c.terminates:
            ends = [(k, v) for k, v in c.outcomes.items() if k[0] == "state"]
            # the most likely outcome (its largest probability), the first state found on a tie
            best = max(ends, key=lambda kv: (kv[1][1], -(kv[0][1] or 0)))
            c.effect = best[0][1]
            if len(ends) > 1:
                issues.append(Issue("not deterministic", c.state, c.action))

    def _step(self, pair: _Pair, g: C.GroundAction, cell: Cell, bounds: list[str]) -> list[tuple[int, Belief, float]]:
        """Run m(g) from ``pair``; record it in ``cell``; the end beliefs, their states and priorities."""
        limit = self.max_states
        if self.max_total_states is not None:
            limit = max(1, min(limit, self.max_total_states - self.ll_states))
        eng = self.v.refinements.engines[g]
        cfg0 = eng.machine.initial()
        worlds = pair.b.worlds()
        one = one_of(self.exact)
        try:
            chain = explore(
                eng,
                max_states=limit,
                starts=[(cfg0, w, pair.b, one) for w in worlds],
                keep_weights=not self.support,
                order=BestFirst(self.epsilon) if self.epsilon is not None and not self.support else None,
            )
        except ModelError as exc:
            hl = ", ".join(a.pretty() for a in pair.hl_trace)
            raise model_error_with(exc, f"in m({g.pretty()}) after the high-level trace ⟨{hl}⟩") from None
        self.ll_states += chain.n_states
        self.rounded += chain.rounded
        cell.beliefs += 1
        if chain.frontier:
            cell.bounded = True
            _note(
                bounds,
                f"--epsilon {chain.epsilon:g}" if chain.epsilon is not None else (chain.bound_hit or "--max-states"),
            )
        finals = [
            s
            for s in range(3, len(chain.states))
            if any(tr.option.final and tr.outcomes[0][0] == chain.term for tr in chain.trans[s])
        ]
        groups: dict[int, set[int]] = {}
        out: list[tuple[int, Belief, float]] = []
        path_prob = PathProbs(chain, pair.b, worlds)
        got: dict[object, int] = {}
        for s in finals:
            stt = chain.states[s]
            assert stt is not None
            b2 = stt[2]
            key, und = self.read_state(b2)
            i = self._state(key, und)
            groups.setdefault(i, set()).add(s)
            if b2.key() not in got:
                got[b2.key()] = len(out)
                out.append((i, b2, path_prob(s)))
            else:
                self.rounded += self._merged(b2)
        if finals:
            cell.terminates = True
        # the probability of each way to end, from each true world; then over the belief
        mdp = chain.mdp()
        mode = "dtmc" if chain.deterministic else "max"
        starts = [t for t, _, _ in chain.trans[0][0].outcomes]
        targets: dict[tuple[str, int | None], set[int]] = {("state", i): ss for i, ss in groups.items()}
        targets[("stuck", None)] = {chain.stuck}
        if chain.frontier:
            targets[("unexplored", None)] = set(chain.frontier)
        zero = zero_of(self.exact)
        self._recorded = set()
        total_per_start = [zero for _ in starts]
        for k, ts in targets.items():
            r = reach(mdp, ts, mode, self.exact)
            vals = [r[t] for t in starts]
            for n, v in enumerate(vals):
                total_per_start[n] += v
            sure = False
            if not self.exact and any(v >= 1 for v in vals):
                # a float that reads 1 is 1 only where the graph says so: else it is below 1 by rounding
                certain = almost_surely(mdp, ts, mode)
                sure = all(t in certain for t in starts)
                vals = [v if v < 1 or t in certain else _BELOW_ONE for v, t in zip(vals, starts)]
            if k[0] == "state" and not self.exact and all(v == 0 for v in vals):
                # some run ends there, but its probability underflowed: positive, below any float
                vals = [math.ulp(0.0) for _ in vals]
            self._record(cell, k, vals, pair.b, worlds, sure)
        rest = [max(zero, one - t) for t in total_per_start]
        self._record(cell, ("diverges", None), rest, pair.b, worlds)
        for k in list(cell.outcomes):
            if k not in self._recorded:
                cell.outcomes[k][0] = zero  # not an outcome from this belief
        cell.complete = _and(cell.complete, self._complete(chain))
        return out

    def _record(
        self, cell: Cell, k: tuple[str, int | None], vals: list[Num], b: Belief, worlds: list[World], sure: bool = False
    ) -> None:
        """Widen the outcome's interval by what it is from ``b``: its probability under the belief when
        the belief has weights, else each true world's (``sure``: it is 1 from every world, exactly)."""
        if all(v == 0 for v in vals):
            return
        self._recorded.add(k)
        if b.weights is not None:
            zero = zero_of(self.exact)
            p = sum((b.weights[w] * v for w, v in zip(worlds, vals)), zero)
            if not self.exact and p >= 1:
                p = 1.0 if sure else _BELOW_ONE
            lo = hi = p
        else:
            lo, hi = min(vals), max(vals)
        got = cell.outcomes.get(k)
        if got is None:
            # an outcome not seen from an earlier belief of the state had probability 0 there
            cell.outcomes[k] = [lo if cell.beliefs == 1 else zero_of(self.exact), hi]
        else:
            got[0] = min(got[0], lo)
            got[1] = max(got[1], hi)

    def _complete(self, chain: Chain) -> bool | None:
        """m(A) terminates with probability 1 and never gets stuck from every start (None: cut by a bound)."""
        if chain.frontier:
            return None
        mdp = chain.mdp()
        starts = [t for t, _, _ in chain.trans[0][0].outcomes]
        if chain.deterministic:
            sure = almost_surely(mdp, {chain.term}, "dtmc")
            return all(t in sure for t in starts)
        q, group, _ = quotient(chain)
        qsure = almost_surely(q, {chain.term}, "max")
        return all(group[t] in qsure for t in starts)


_BELOW_ONE = math.nextafter(1.0, 0.0)  # a float probability below 1 that rounds to 1


def _and(a: bool | None, b: bool | None) -> bool | None:
    if a is False or b is False:
        return False
    if a is None or b is None:
        return None
    return True


def _note(bounds: list[str], why: str) -> None:
    if why not in bounds:
        bounds.append(why)


# ---------------------------------------------------------------- conditions over the states

Literal = tuple[Atom, bool]


def learn(pos: list[StateKey], neg: list[StateKey], atoms: list[Atom], keep_first: bool = False) -> list[list[Literal]]:
    """A disjunction of conjunctions of literals over ``atoms`` that holds in every state of ``pos`` and
    in none of ``neg`` (the two must not share a state): each conjunction is grown from a state of
    ``pos`` by adding, one at a time, the literal true there that rules out most of the states of
    ``neg`` still left (on a tie, the one that keeps most states of ``pos`` not yet covered, then a
    positive one), until none is left; with ``keep_first``, the literal that keeps most of ``pos``
    among those that rule out some of ``neg`` (then most of ``neg``). [] is false, [[]] true."""
    if not pos:
        return []
    if not neg:
        return [[]]
    terms: list[list[Literal]] = []
    left = list(pos)
    while left:
        s = left[0]
        term: list[Literal] = []
        against = list(neg)
        lits = [(a, a in s) for a in atoms]
        kept = list(left)
        while against:
            scored = []
            for lit in lits:
                if lit in term:
                    continue
                out = sum(1 for t in against if (lit[0] in t) != lit[1])
                if out:
                    keep = sum(1 for t in kept if (lit[0] in t) == lit[1])
                    scored.append(((keep, out, lit[1]) if keep_first else (out, keep, lit[1]), lit))
            best = max(scored, key=lambda x: x[0])[1]
            term.append(best)
            against = [t for t in against if (best[0] in t) == best[1]]
            kept = [t for t in kept if (best[0] in t) == best[1]]
        term.sort(key=lambda lit: atom_key(lit[0]))
        terms.append(term)
        left = [t for t in left if not all((a in t) == v for a, v in term)]
    return terms


def best_learned(pos: list[StateKey], neg: list[StateKey], atoms: list[Atom]) -> list[list[Literal]]:
    """The shorter of the two conditions :func:`learn` grows (fewer literals, then fewer terms)."""
    return min((learn(pos, neg, atoms, k) for k in (False, True)), key=lambda t: (sum(len(x) for x in t), len(t)))


# ---------------------------------------------------------------- the theory, as syntax


class _Writer:
    """The derived theory as a syntax tree (which dsctl's printer prints)."""

    def __init__(self, ab: Abstraction, src: Sources):
        self.ab = ab
        self.src = src
        self.th = src.mapping.high
        self.atoms: list[Atom] = [(f.name, args) for f, args in ground_atoms(self.th)]
        taken = set(self.th.constants) | set(self.th.fluents) | set(self.th.actions) | set(self.th.sorts)
        taken |= set(self.th.defs) | {"a", "u", "a'", "Poss", "l", "oi", "Know", "B", "E"}
        self.taken = taken

    # ---- names and atoms

    def fresh(self, sort: C.Sort, used: set[str]) -> str:
        stem = "".join(ch for ch in sort.name[:1].lower() if ch.isalpha()) or "x"
        for n in itertools.count(1):
            name = stem if n == 1 else f"{stem}{n}"
            if name not in used and name not in self.taken:
                used.add(name)
                return name
        raise AssertionError  # pragma: no cover

    def value(self, v: C.Value) -> S.Expr:
        if isinstance(v, str):
            return S.Name(v)
        return S.Num(v)  # type: ignore[arg-type]

    def atom(self, a: Atom) -> S.Expr:
        name, args = a
        f = self.th.fluents[name]
        vals = [self.value(x) for x in args]
        if f.functional:
            head: S.Expr = S.App(name, tuple(vals[:-1])) if f.arity else S.Name(name)
            return S.Compare("=", head, vals[-1])
        return S.App(name, tuple(vals)) if vals else S.Name(name)

    def literal(self, lit: Literal) -> S.Expr:
        e = self.atom(lit[0])
        return e if lit[1] else S.Not(e)

    def dnf(self, terms: list[list[Literal]]) -> S.Expr:
        if not terms:
            return S.Bool(False)
        parts = [_and_of([self.literal(lit) for lit in t]) for t in terms]
        return _or_of(parts)

    # ---- the data

    def explored(self) -> list[HLState]:
        return [s for s in self.ab.states if s.explored]

    def cells_of(self, g: C.GroundAction) -> list[Cell]:
        return [c for c in self.ab.cells if c.action == g]

    # ---- the axioms

    def poss(self) -> S.Expr:
        parts: list[S.Expr] = []
        for act in self.th.actions.values():
            inst = [g for g in self.ab.actions if g.name == act.name]
            data = {g: self.cells_of(g) for g in inst}
            if not any(c.poss for cs in data.values() for c in cs):
                continue  # possible nowhere
            ground: dict[C.GroundAction, S.Expr] = {}
            for g, cs in data.items():
                pos = [self.ab.states[c.state].atoms for c in cs if c.poss]
                neg = [self.ab.states[c.state].atoms for c in cs if not c.poss]
                if pos or not cs:
                    ground[g] = self.dnf(best_learned(pos, neg, self.atoms)) if cs else S.Bool(True)
            used: set[str] = set()
            ys = [self.fresh(p.sort, used) for p in act.params]
            lifted = self.lift(act, ys, ground, len(inst))
            if lifted is not None:
                head = S.Compare("=", S.Name("a"), S.App(act.name, tuple(S.Name(y) for y in ys)))
                body = head if isinstance(lifted, S.Bool) and lifted.value else S.And((head, lifted))
                parts.append(_exists(ys, act, body))
            else:
                by_instance: list[S.Expr] = []
                for g, cond in ground.items():
                    head = S.Compare("=", S.Name("a"), S.App(act.name, tuple(self.value(v) for v in g.args)))
                    by_instance.append(head if isinstance(cond, S.Bool) and cond.value else _and_of([head, cond]))
                parts.append(_or_of(by_instance))
        return _or_of(parts) if parts else S.Bool(False)

    def lift(self, act: C.ActionSig, ys: list[str], ground: dict[C.GroundAction, S.Expr], n: int) -> S.Expr | None:
        """One condition for every instance of ``act`` (its arguments written as ``ys``), if the
        instances' conditions are that one with the arguments filled in; None otherwise."""
        if len(ground) != n:
            return None
        got: S.Expr | None = None
        for g, e in ground.items():
            le = _replace(e, {v: y for v, y in reversed(list(zip(g.args, ys)))})
            if got is None:
                got = le
            elif le != got:
                return None
        return got

    def ssa(self, f: C.FluentSig) -> S.SuccessorStateAxiom:
        used: set[str] = set()
        sorts = list(f.params) + ([f.result] if f.result is not None else [])
        xs = [self.fresh(s, used) for s in sorts]
        head_atom = self.atom((f.name, tuple(xs)))
        frame_atom = head_atom
        changing: list[S.Expr] = []  # a = A(...) for the actions that change f somewhere
        parts: list[S.Expr] = []
        fatoms = [a for a in self.atoms if a[0] == f.name]
        for act in self.th.actions.values():
            inst = [g for g in self.ab.actions if g.name == act.name]
            ys = [self.fresh(p.sort, set(used)) for p in act.params]
            # the behaviour of each atom after each instance, over the states where it is possible
            labels: dict[tuple[C.GroundAction, Atom], set[str]] = {}
            data: dict[tuple[C.GroundAction, Atom], list[tuple[StateKey, bool]]] = {}
            for g in inst:
                for c in self.cells_of(g):
                    if not c.poss or c.effect is None:
                        continue
                    before = self.ab.states[c.state].atoms
                    after = self.ab.states[c.effect].atoms
                    for a in fatoms:
                        data.setdefault((g, a), []).append((before, a in after))
            for (g, a), obs in data.items():
                ok = {"T", "F", "U"}
                for before, v in obs:
                    if not v:
                        ok.discard("T")
                    if v:
                        ok.discard("F")
                    if v != (a in before):
                        ok.discard("U")
                labels[(g, a)] = ok
            if all("U" in lab for lab in labels.values()):
                continue  # f is as before after every instance where it was seen
            a_head = S.Compare("=", S.Name("a"), S.App(act.name, tuple(S.Name(y) for y in ys)))
            pairs_ = [(i, j) for i, s in enumerate(sorts) for j, p in enumerate(act.params) if s.name == p.sort.name]
            classes: dict[tuple[bool, ...], set[str]] = {}
            g_cells: dict[tuple[bool, ...], list[tuple[C.GroundAction, Atom]]] = {}
            for (g, a), lab in labels.items():
                pat = tuple(a[1][i] == g.args[j] for i, j in pairs_)
                classes[pat] = classes.get(pat, {"T", "F", "U"}) & lab
                g_cells.setdefault(pat, []).append((g, a))
            changing.append(_exists(ys, act, a_head) if act.params else a_head)
            choice: dict[tuple[bool, ...], S.Expr] | None = {}
            for pat, lab in classes.items():
                got = self._class_formula(pat, lab, act, g_cells[pat], data, labels, xs, ys, frame_atom)
                if got is None:
                    choice = None
                    break
                assert choice is not None
                choice[pat] = got
            if choice is not None:
                uniform = len(set(choice.values())) == 1
                terms: list[S.Expr] = []
                for pat, cond in sorted(choice.items(), key=lambda kv: kv[0]):
                    if isinstance(cond, S.Bool) and not cond.value:
                        continue
                    conds: list[S.Expr] = [] if uniform else _pattern(pat, pairs_, xs, ys)
                    conds.append(cond)
                    terms.append(_and_of(conds))
                if not terms:
                    continue
                body = _or_of(terms)
                parts.append(self._effect(act, ys, xs, a_head, body, pairs_))
            else:
                # not one behaviour per way the arguments coincide: instance by instance, atom by atom
                for g in inst:
                    ga = S.Compare("=", S.Name("a"), S.App(act.name, tuple(self.value(v) for v in g.args)))
                    terms = []
                    for a in fatoms:
                        cell_obs = data.get((g, a))
                        if not cell_obs:
                            continue
                        eqs: list[S.Expr] = [S.Compare("=", S.Name(x), self.value(v)) for x, v in zip(xs, a[1])]
                        lab = labels[(g, a)]
                        if "T" in lab:
                            terms.append(_and_of(eqs) if eqs else S.Bool(True))
                        elif "F" not in lab:
                            pos = [b for b, v in cell_obs if v]
                            neg = [b for b, v in cell_obs if not v]
                            terms.append(_and_of(eqs + [self.dnf(best_learned(pos, neg, self.atoms))]))
                    if terms:
                        parts.append(_and_of([ga, _or_of(terms)]))
        if changing:
            parts.append(S.And((S.Not(_or_of(changing)), frame_atom)))
        else:
            parts.append(frame_atom)
        return S.SuccessorStateAxiom("a", head_atom, _or_of(parts))

    def _class_formula(
        self,
        pat: tuple[bool, ...],
        lab: set[str],
        act: C.ActionSig,
        cells: list[tuple[C.GroundAction, Atom]],
        data: dict[tuple[C.GroundAction, Atom], list[tuple[StateKey, bool]]],
        labels: dict[tuple[C.GroundAction, Atom], set[str]],
        xs: list[str],
        ys: list[str],
        frame_atom: S.Expr,
    ) -> S.Expr | None:
        """When the atom holds after the action, for the atoms and instances whose arguments coincide as
        ``pat`` says: always, never, as before, or (one condition for all of them, the arguments
        written as variables) a condition on the state before; None if there is no such one."""
        if lab:
            x = _pick(lab)
            return S.Bool(x == "T") if x != "U" else frame_atom
        got: S.Expr | None = None
        for g, a in cells:
            obs = data[(g, a)]
            pos = [b for b, v in obs if v]
            neg = [b for b, v in obs if not v]
            cond = self.dnf(best_learned(pos, neg, self.atoms))
            subst: dict[object, str] = {}
            for v, x in zip(a[1], xs):
                subst.setdefault(v, x)
            for v, y in zip(g.args, ys):
                subst.setdefault(v, y)
            lifted = _replace(cond, subst)
            if got is None:
                got = lifted
            elif lifted != got:
                return None
        return got

    def _effect(
        self,
        act: C.ActionSig,
        ys: list[str],
        xs: list[str],
        a_head: S.Expr,
        body: S.Expr,
        pairs_: list[tuple[int, int]],
    ) -> S.Expr:
        """∃ys (a = A(ys) ∧ body), written a = A(x...) when the body only equates every y with an x."""
        if not act.params:
            return a_head if isinstance(body, S.Bool) and body.value else _and_of([a_head, body])
        eqs = body.parts if isinstance(body, S.And) else (body,)
        subst: dict[str, str] = {}
        for e in eqs:
            if isinstance(e, S.Compare) and e.op == "=" and isinstance(e.left, S.Name) and isinstance(e.right, S.Name):
                if e.left.id in xs and e.right.id in ys:
                    subst.setdefault(e.right.id, e.left.id)
                    continue
            subst = {}
            break
        if subst and len(subst) == len(ys) and len(eqs) == len(ys):
            return S.Compare("=", S.Name("a"), S.App(act.name, tuple(S.Name(subst[y]) for y in ys)))
        if isinstance(body, S.Bool) and body.value:
            return _exists(ys, act, a_head)
        return _exists(ys, act, _and_of([a_head, body]))

    def initial(self) -> S.Initially:
        s0 = self.ab.states[0].atoms
        parts: list[S.Expr] = [self.atom(a) for a in sorted(s0, key=atom_key)]
        for f in self.th.fluents.values():
            if f.functional or any(a[0] == f.name for a in s0):
                continue
            used: set[str] = set()
            xs = [self.fresh(s, used) for s in f.params]
            e: S.Expr = S.Not(S.App(f.name, tuple(S.Name(x) for x in xs)) if xs else S.Name(f.name))
            parts.append(S.Quant("forall", tuple(S.VarDecl(x) for x in xs), e) if xs else e)
        return S.Initially("known", (S.Alternative(_and_of(parts) if parts else S.Bool(True)),))

    def tree(self) -> tuple[S.TheoryFile, dict[int, list[str]]]:
        """The theory, and the comments to print before its items (by index)."""
        items: list[S.TheoryItem] = list(self.src.declarations)
        notes: dict[int, list[str]] = {}
        for f in self.th.fluents.values():
            notes[len(items)] = self.ssa_notes(f)
            items.append(self.ssa(f))
        notes[len(items)] = ["Possible where some run of the refinement terminates (in the states explored)."]
        items.append(S.PreconditionAxiom("a", self.poss()))
        notes[len(items)] = ["Nothing is noisy."]
        items.append(S.LikelihoodAxiom("a", "u", S.Compare("=", S.Name("u"), S.Num(1))))
        items.append(S.OIAxiom("a", "a'", S.Compare("=", S.Name("a"), S.Name("a'"))))
        s0 = self.ab.states[0]
        init_note = ["The initial state, read off the initial low-level belief through the mapping."]
        if s0.undetermined:
            init_note.append(
                "Undetermined there (neither believed true nor false), taken as false: "
                + ", ".join(s0.undetermined)
                + "."
            )
        notes[len(items)] = init_note
        items.append(self.initial())
        return S.TheoryFile(self.ab.high_path, tuple(items)), notes

    def ssa_notes(self, f: C.FluentSig) -> list[str]:
        out = []
        for i in self.ab.issues:
            if i.kind == "not deterministic" and i.action is not None:
                c = self.ab.cell(i.state, i.action)
                if c is None or c.effect is None:
                    continue
                before = set(self.ab.states[i.state].atoms)
                changes = {
                    o.state
                    for o in c.outcome_list()
                    if o.kind == "state"
                    and o.state is not None
                    and any(a[0] == f.name for a in set(self.ab.states[o.state].atoms) ^ before)
                }
                if changes:
                    out.append(
                        f"Not deterministic: {i.action.pretty()} in {state_text(self.ab.states[i.state])} ends in "
                        + "; ".join(outcome_text(self.ab, o) for o in c.outcome_list())
                        + f"; written: {state_text(self.ab.states[c.effect])}."
                    )
        return out


def _pick(lab: set[str]) -> str:
    for x in ("U", "F", "T"):
        if x in lab:
            return x
    raise AssertionError  # pragma: no cover


def _pattern(pat: tuple[bool, ...], pairs_: list[tuple[int, int]], xs: list[str], ys: list[str]) -> list[S.Expr]:
    return [S.Compare("=" if eq else "!=", S.Name(xs[i]), S.Name(ys[j])) for eq, (i, j) in zip(pat, pairs_)]


def _exists(ys: list[str], act: C.ActionSig, body: S.Expr) -> S.Expr:
    if not ys:
        return body
    return S.Quant("exists", tuple(S.VarDecl(y) for y in ys), body)


def _and_of(parts: list[S.Expr]) -> S.Expr:
    flat: list[S.Expr] = []
    for p in parts:
        if isinstance(p, S.Bool) and p.value:
            continue
        if isinstance(p, S.And):
            flat.extend(p.parts)
        else:
            flat.append(p)
    if not flat:
        return S.Bool(True)
    return flat[0] if len(flat) == 1 else S.And(tuple(flat))


def _or_of(parts: list[S.Expr]) -> S.Expr:
    flat: list[S.Expr] = []
    for p in parts:
        if isinstance(p, S.Bool) and not p.value:
            continue
        if isinstance(p, S.Bool) and p.value:
            return S.Bool(True)
        if isinstance(p, S.Or):
            flat.extend(p.parts)
        else:
            flat.append(p)
    if not flat:
        return S.Bool(False)
    return flat[0] if len(flat) == 1 else S.Or(tuple(flat))


def _replace(e: S.Expr, subst: dict[object, str], names: bool = False) -> S.Expr:
    """``e`` with every constant (a name or number) found in ``subst`` replaced by the variable it maps to."""
    if isinstance(e, S.Name):
        if e.id in subst:
            return S.Name(subst[e.id])
        return e
    if isinstance(e, S.Num):
        if not names and e.value in subst and not isinstance(e.value, bool):
            return S.Name(subst[e.value])
        return e
    if isinstance(e, S.App):
        return S.App(e.name, tuple(_replace(a, subst, names) for a in e.args))
    if isinstance(e, S.Compare):
        return S.Compare(e.op, _replace(e.left, subst, names), _replace(e.right, subst, names))
    if isinstance(e, S.Not):
        return S.Not(_replace(e.arg, subst, names))
    if isinstance(e, S.And):
        return S.And(tuple(_replace(p, subst, names) for p in e.parts))
    if isinstance(e, S.Or):
        return S.Or(tuple(_replace(p, subst, names) for p in e.parts))
    return e


def ground_atoms(th: C.TheoryDef) -> list[tuple[C.FluentSig, tuple[C.Value, ...]]]:
    from .verify.isomorphism import ground_hl_atoms

    return ground_hl_atoms(th)


# ---------------------------------------------------------------- words for the data (shared by renderers)


def state_text(s: HLState) -> str:
    atoms = s.atom_list()
    text = "{" + ", ".join(atoms) + "}" if atoms else "{} (no atom true)"
    if s.undetermined:
        text += f" with {', '.join(s.undetermined)} undetermined"
    return text


def probability_text(x: Num) -> str:
    """A probability for people: 1 and 0 only when exactly 1 and 0 (a float just below 1 reads >.9999)."""
    from ..numbers import prob, short

    text = short(x)
    if text in ("1", "0") and x != int(text):
        return prob(x, 4)
    return text


def outcome_text(ab: Abstraction, o: Outcome) -> str:
    lo, hi = probability_text(o.low), probability_text(o.high)
    p = lo if o.low == o.high else f"{lo} to {hi}"
    what = state_text(ab.states[o.state]) if o.kind == "state" and o.state is not None else o.kind
    return f"{what} with probability {p}"


# ---------------------------------------------------------------- comparison of two theories' behaviour


def behaviour(model: Model, limit: int = 100_000) -> tuple[StateKey, dict[StateKey, dict[str, StateKey | None]]]:
    """The initial state of a deterministic theory and, for every state reachable from it, where each
    ground action leads (None: not possible there)."""
    b0 = model.initial_belief()
    if len(b0) != 1:
        raise ModelError(error("E741", "the high-level theory must have exactly one initial world", None))
    w0 = b0[0][0]
    acts = model.all_ground_actions()
    out: dict[StateKey, dict[str, StateKey | None]] = {}
    todo = [w0]
    seen = {w0.atoms}
    while todo and len(seen) <= limit:
        w = todo.pop(0)
        row: dict[str, StateKey | None] = {}
        for g in acts:
            if model.poss(g, w):
                w2 = model.do(g, w)
                row[g.pretty()] = w2.atoms
                if w2.atoms not in seen:
                    seen.add(w2.atoms)
                    todo.append(w2)
            else:
                row[g.pretty()] = None
        out[w.atoms] = row
    return w0.atoms, out


def _key_text(k: StateKey | None, fun: frozenset[str] = frozenset()) -> str | None:
    if k is None:
        return None
    atoms = [atom_str(a, compact=False, functional=fun) for a in sorted(k, key=atom_key)]
    return "{" + ", ".join(atoms) + "}"


def compare(written: C.TheoryDef, derived: C.TheoryDef) -> Comparison:
    """The reachable behaviour of the written theory beside the derived one: the same initial state,
    states and transitions, or the differences."""
    w0, wb = behaviour(Model(written))
    d0, db = behaviour(Model(derived))
    fun = frozenset(f.name for f in written.fluents.values() if f.functional)
    diffs: list[Difference] = []
    if w0 != d0:
        diffs.append(Difference("initial state", (), None, _key_text(w0, fun), _key_text(d0, fun)))
    for s in sorted(set(wb) & set(db), key=lambda k: sorted(map(atom_key, k))):
        for a in wb[s]:
            x, y = wb[s][a], db[s].get(a)
            if x != y:
                diffs.append(
                    Difference(
                        "transition",
                        tuple(atom_str(t, compact=False, functional=fun) for t in sorted(s, key=atom_key)),
                        a,
                        _key_text(x, fun) if x is not None else "impossible",
                        _key_text(y, fun) if y is not None else "impossible",
                    )
                )
    for s in sorted(set(wb) ^ set(db), key=lambda k: sorted(map(atom_key, k))):
        diffs.append(
            Difference(
                "state",
                tuple(atom_str(t, compact=False, functional=fun) for t in sorted(s, key=atom_key)),
                None,
                "reachable" if s in wb else "not reachable",
                "reachable" if s in db else "not reachable",
            )
        )
    return Comparison(
        os.path.normpath(written.path),
        not diffs,
        diffs,
        len(wb),
        len(db),
        sum(1 for r in wb.values() for v in r.values() if v is not None),
        sum(1 for r in db.values() for v in r.values() if v is not None),
    )


# ---------------------------------------------------------------- the whole command


def abstract(
    path: str | Path,
    *,
    exact: bool = False,
    threshold: Num = ONE,
    max_pairs: int | None = None,
    max_depth: int | None = None,
    max_states: int = 200_000,
    max_total_states: int | None = None,
    epsilon: float | None = DEFAULT_EPSILON,
    free_vars: str = "forall",
    verify: bool = True,
    sources: SourceMap | None = None,
    out_path: str | None = None,
    loaded: Sources | None = None,
) -> Abstraction:
    """The high-level theory derived from the mapping at ``path`` (with its text in ``.text``), its
    behaviour compared with the written high-level theory's, and (``verify``) the mapping verified
    with the derived theory in place of the written one (``loaded``: what :func:`load` read of it)."""
    from ..lang.printer.derived import format_derived

    sources = sources if sources is not None else SourceMap()
    src = loaded if loaded is not None else load(path, free_vars, sources)
    ab = Abstractor(
        src.mapping,
        exact=exact,
        threshold=threshold,
        max_pairs=max_pairs,
        max_depth=max_depth,
        max_states=max_states,
        max_total_states=max_total_states,
        epsilon=epsilon,
    ).run()
    ab.high_path = src.high_path
    ab.written_errors = src.written_errors
    writer = _Writer(ab, src)
    tree, notes = writer.tree()
    header = [
        # (file names are input: no character of theirs may act on a terminal the file is shown on)
        f"The high-level theory derived by dsctl abstract from {printable(Path(str(path)).name)}: its low-level "
        f"theory, its mapping and the declarations of {printable(Path(src.high_path).name)}.",
    ]
    header += summary_lines(ab)
    ab.text = format_derived(tree, header, notes)
    # the text is checked as any theory is; then the mapping, pointed at it
    where = out_path or "<derived>"
    res = parse_text(ab.text, "bat", where, sources)
    derived_th: C.TheoryDef | None = None
    if res.tree is None or not isinstance(res.tree, S.TheoryFile):
        ab.check_errors = list(res.diagnostics)
    else:
        th, diags = check_theory(res.tree, free_vars, sources)
        ab.check_errors = [d for d in diags if d.is_error]
        if not ab.check_errors:
            derived_th = th
    if derived_th is None:
        return ab
    if src.written is not None:
        try:
            ab.comparison = compare(src.written.high, derived_th)
        except ModelError as exc:
            ab.written_errors = exc.diagnostics
    if verify:
        m2, diags = check_mapping(src.map_tree, derived_th, src.mapping.low, sources)
        if m2 is None:
            ab.check_errors = [d for d in diags if d.is_error]
            return ab
        ab.verification = verify_mapping(
            m2,
            exact=exact,
            threshold=threshold,
            max_pairs=max_pairs,
            max_depth=max_depth,
            max_states=max_states,
            max_total_states=max_total_states,
            epsilon=epsilon,
        )
    return ab


def summary_lines(ab: Abstraction) -> list[str]:
    """What the derived theory rests on, for the file's header comment."""
    th = "Know (θ = 1)" if ab.threshold == 1 else f"θ = {ab.threshold}"
    rep = (
        "beliefs kept as their possible worlds (the support abstraction, exact for Know-based refinements)"
        if ab.representation == "support"
        else "beliefs with weights"
    )
    out = [f"Read through the mapping with {th}; {len(ab.states)} high-level states, {ab.pairs} pairs, {rep}."]
    if ab.bounds:
        out.append("Bounded (" + ", ".join(ab.bounds) + "): correct on the pairs explored, not proved for all.")
    for i in ab.issues:
        out.append(issue_text(ab, i))
    return out


def issue_text(ab: Abstraction, i: Issue) -> str:
    st = state_text(ab.states[i.state])
    if i.kind == "undetermined":
        where = "initially" if i.action is None else f"after {i.action.pretty()}"
        return f"Undetermined {where} (neither believed true nor false, taken as false): {', '.join(i.atoms)}."
    assert i.action is not None
    c = ab.cell(i.state, i.action)
    outs = "; ".join(outcome_text(ab, o) for o in c.outcome_list()) if c is not None else ""
    if i.kind == "not deterministic":
        return f"Not deterministic: {i.action.pretty()} in {st} ends in {outs}."
    if i.kind == "not almost surely":
        return (
            f"{i.action.pretty()} in {st} terminates, but not with probability 1 from every possible world ({outs}): "
            "written as possible, so the mapping is not complete there, and no theory makes it both sound and complete."
        )
    return f"{i.kind}: {i.action.pretty()} in {st}."


__all__ = [
    "Abstraction",
    "Abstractor",
    "Cell",
    "Comparison",
    "Difference",
    "HLState",
    "Issue",
    "Outcome",
    "abstract",
    "behaviour",
    "compare",
    "learn",
    "load",
]
