"""Temporal properties of a program's runs (``check-property``): PCTL over the explored chain, whose
states carry the true world and the agent's belief.

A state formula is judged in a chain state: its objective parts (fluents) in the true world, its
Know/B/E parts in the agent's belief, the labels "terminated" and "stuck" in the state a run ends in
and "diverged" where no run can end any more; with a mapping, high-level atoms read through it.
Every state of a run is judged, the initial one included; a run that ends stays in its final state
(the end is a copy of its last state, with a self-loop and the label "terminated" or "stuck").
``X φ`` is judged after the next action; step bounds count actions (stopping takes none).

Values are computed on that model as PCTL's algorithms do: reachability and until by the linear
solver or policy iteration of ``markov`` (the target states made absorbing, and for until the states
where neither formula holds), bounded operators by backward induction over k actions, expected
actions by ``markov.expected_reward``. Where exploration stopped early every value is an interval:
the unexplored states count as failing for the lower end, as satisfying for the upper one.

For a program with choices the agent's strategy sees what it knows, not the true world. A property
may depend on the true world at every step, so the agent's decision state is the distribution of
the chain states it may be in given what it observed and given that the property is not yet
decided (a point of the belief-MDP of the partially observed process): ``decision_model`` builds
it from the chain's own probabilities. Its minimum and maximum are those over every strategy that
sees the agent's observations; where the property depends on the belief only, this is the chain's
``quotient`` again."""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Union

from .. import core as C
from ..diagnostics import InputError, ModelError, error
from ..lang.property import LABELS, PropertySyntax, StateText, parse_property
from ..numbers import one_of, rational, zero_of
from ..semantics.belief import Belief, View
from ..semantics.world import World
from ..span import Span
from .chain import Chain, Num
from .markov import INF, MDP, expected_reward, reach
from .statistics import Interval

# ---------------------------------------------------------------- state formulas


@dataclass(frozen=True)
class SLabel:
    name: str


@dataclass(frozen=True)
class SCore:
    formula: C.Expr


@dataclass(frozen=True)
class SNot:
    arg: StateFormula


@dataclass(frozen=True)
class SAnd:
    parts: tuple[StateFormula, ...]


@dataclass(frozen=True)
class SOr:
    parts: tuple[StateFormula, ...]


@dataclass(frozen=True)
class SIff:
    left: StateFormula
    right: StateFormula


StateFormula = Union[SLabel, SCore, SNot, SAnd, SOr, SIff]


@dataclass(frozen=True)
class Property:
    text: str
    syntax: PropertySyntax
    left: StateFormula | None
    right: StateFormula | None

    @property
    def needs_weights(self) -> bool:
        return any(_weights(f) for f in (self.left, self.right) if f is not None)

    @property
    def bounded(self) -> bool:
        return self.syntax.op is not None


def _weights(f: StateFormula) -> bool:
    match f:
        case SCore(e):
            return _degree(e)
        case SNot(a):
            return _weights(a)
        case SAnd(ps) | SOr(ps):
            return any(_weights(p) for p in ps)
        case SIff(a, b):
            return _weights(a) or _weights(b)
    return False


def _degree(e: C.Expr) -> bool:
    return isinstance(e, (C.Bel, C.Expect)) or any(_degree(c) for c in C.children(e))


def _placeholder(name: str) -> str:
    return f"Q{name}Q"  # as long as '"name"', so that columns stay where they were


def parse(text: str, theory: C.TheoryDef, mapping: C.MappingDef | None = None, path: str = "<property>") -> Property:
    """One property, its state formulas checked against ``theory`` (or, with ``mapping``, the high
    level's names read through it). Errors are ``InputError`` located on line 1 of ``text``."""
    syn = parse_property(text, path)
    left = _state(syn.left, text, theory, mapping, path) if syn.left is not None else None
    right = _state(syn.right, text, theory, mapping, path) if syn.right is not None else None
    return Property(text, syn, left, right)


def _state(st: StateText, text: str, theory: C.TheoryDef, mapping: C.MappingDef | None, path: str) -> StateFormula:
    from ..lang import syntax as S
    from ..lang.parse import parse_text

    src = st.text
    for m in re.finditer(r'"([^"]*)"', src):
        if m.group(1) not in LABELS:
            at = st.offset + m.start()
            raise InputError(
                error(
                    "E024",
                    f"unknown label {m.group(0)}: the labels are " + ", ".join(f'"{x}"' for x in LABELS),
                    Span(path, 1, at + 1, 1, at + len(m.group(0)) + 1, at, at + len(m.group(0))),
                )
            )
    src = re.sub(r'"([a-z]+)"', lambda m: _placeholder(m.group(1)), src)
    # the formula at its own columns: diagnostics point into the property's text
    padded = " " * (st.offset - 2) + "?(" + src + ")"
    res = parse_text(padded, "golog", path)
    if res.tree is None:
        raise InputError(res.diagnostics)
    tree = res.tree
    assert isinstance(tree, S.ProgramFile)
    if tree.procs or not isinstance(tree.main, S.Test):
        at = st.offset
        raise InputError(
            error("E024", f"a state formula is one formula: {st.text!r}", Span(path, 1, at + 1, 1, at + 2, at, at + 1))
        )
    labels = {_placeholder(x): x for x in LABELS}

    def has_label(n: Any) -> bool:
        if isinstance(n, S.Name):
            return n.id in labels
        if isinstance(n, (S.Not,)):
            return has_label(n.arg)
        if isinstance(n, (S.And, S.Or)):
            return any(has_label(p) for p in n.parts)
        if isinstance(n, (S.Implies, S.Iff)):
            return has_label(n.left) or has_label(n.right)
        return False

    def hidden(n: Any) -> Any:
        """A label inside something other than a connective (B, Know, a comparison), if any."""
        if isinstance(n, S.Name) and n.id in labels:
            return n
        if isinstance(n, (list, tuple)):
            return next((h for x in n if (h := hidden(x)) is not None), None)
        fields = getattr(n, "_fields", None)  # a syntax node's (lang/syntax/base.py)
        if not isinstance(fields, tuple):
            return None
        return next((h for f in fields if f.name != "span" and (h := hidden(getattr(n, f.name))) is not None), None)

    def walk(n: Any) -> StateFormula:
        if isinstance(n, S.Name) and n.id in labels:
            return SLabel(labels[n.id])
        if has_label(n):
            if isinstance(n, S.Not):
                return SNot(walk(n.arg))
            if isinstance(n, S.And):
                return SAnd(tuple(walk(p) for p in n.parts))
            if isinstance(n, S.Or):
                return SOr(tuple(walk(p) for p in n.parts))
            if isinstance(n, S.Implies):
                return SOr((SNot(walk(n.left)), walk(n.right)))
            if isinstance(n, S.Iff):
                return SIff(walk(n.left), walk(n.right))
        h = hidden(n)
        if h is not None:
            raise InputError(
                error(
                    "E024",
                    f'the label "{labels[h.id]}" is a state of the run, not a fact the agent can believe or '
                    "compare: join it with ~, &, |, -> or <-> only",
                    h.span,
                )
            )
        return SCore(_check(n, theory, mapping, path))

    return walk(tree.main.cond)


def _check(node: Any, theory: C.TheoryDef, mapping: C.MappingDef | None, path: str) -> C.Expr:
    """A formula without labels, checked as a condition is: against the high level through the
    mapping when it reads there, else against the low-level theory."""
    from ..lang.check.checker import Checker
    from ..lang.check.scope import Ctx, Scope

    def attempt(th: C.TheoryDef) -> tuple[C.Expr | None, Any]:
        ck = Checker(path)
        f = ck.condition(node, Scope(), th, Ctx("the property", subjective=True, objective_ok=True))
        ck.settle_sorts(th)
        return (None if ck.failed else f), ck.diags

    if mapping is not None:
        f, _ = attempt(mapping.high)
        if f is not None:
            from ..semantics.translate import map_formula

            try:
                return _split(map_formula(f, mapping))
            except ModelError as exc:
                raise InputError(exc.diagnostics) from None
    f, diags = attempt(theory)
    if f is None:
        raise InputError(diags)
    return _split(f)


def _split(e: C.Expr) -> C.Expr:
    """``e`` if each of its parts that mixes the true world and the belief is a connective (judged
    part by part); an ``InputError`` for a mix inside one atom, comparison or quantifier."""

    def mixed(x: C.Expr) -> bool:
        return C.is_subjective(x) and any(True for _ in C.objective_parts(x))

    def check(x: C.Expr) -> None:
        if not mixed(x):
            return
        if isinstance(x, (C.NotF, C.AndF, C.OrF, C.IffF)):
            for c in C.children(x):
                check(c)
            return
        raise InputError(
            error(
                "E025",
                "this part of the state formula mixes the true world with the agent's belief inside one "
                "comparison or quantifier",
                getattr(x, "span", None),
                hint="join the two with a connective: ~Open -> B(Open) < 0.9",
            )
        )

    check(e)
    return e


# ---------------------------------------------------------------- judging states


class Judge:
    """State formulas judged in (true world, belief) pairs; each pair and formula once."""

    def __init__(self, chain: Chain):
        self.model = chain.engine.model
        self._views: dict[int, View] = {}

    def core(self, e: C.Expr, w: World, b: Belief) -> bool:
        if not C.is_subjective(e):
            return self.model.ev.holds(e, {}, w)
        if not any(True for _ in C.objective_parts(e)):
            v = self._views.get(id(b))
            if v is None:
                v = self._views[id(b)] = View(self.model, b)
            return v.holds(e, {})
        match e:
            case C.NotF(a):
                return not self.core(a, w, b)
            case C.AndF(ps):
                return all(self.core(p, w, b) for p in ps)
            case C.OrF(ps):
                return any(self.core(p, w, b) for p in ps)
            case C.IffF(a, c):
                return self.core(a, w, b) == self.core(c, w, b)
        raise AssertionError("mixed formulas are split when parsed")  # pragma: no cover

    def state(self, f: StateFormula, w: World, b: Belief, labels: frozenset[str]) -> bool:
        match f:
            case SLabel(name):
                return name in labels
            case SCore(e):
                return self.core(e, w, b)
            case SNot(a):
                return not self.state(a, w, b, labels)
            case SAnd(ps):
                return all(self.state(p, w, b, labels) for p in ps)
            case SOr(ps):
                return any(self.state(p, w, b, labels) for p in ps)
            case SIff(a, c):
                return self.state(a, w, b, labels) == self.state(c, w, b, labels)
        raise AssertionError(f)  # pragma: no cover


# ---------------------------------------------------------------- the model a property is judged on

Outcome = tuple[int, Num, bool]  # successor, probability, whether it takes an action


@dataclass
class Base:
    """The chain as PCTL sees it: state 0 is the start (its one choice picks the true initial world),
    every other state a program state or the end of a run (a copy of its last state, absorbing); a
    state without choices is absorbing. ``frontier`` states were not explored."""

    choices: list[list[list[Outcome]]]
    where: list[tuple[World, Belief] | None]
    labels: list[frozenset[str]]
    obs: list[object]  # what the agent knows in a program state that goes on (None: an end, unexplored)
    frontier: set[int]
    exact: bool
    # the ground action of each outcome (None: the start's pick, an end)
    actions: list[list[list[C.GroundAction | None]]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return len(self.choices)

    @property
    def deterministic(self) -> bool:
        return all(len(c) <= 1 for c in self.choices)


def base_model(chain: Chain) -> Base:
    exact = chain.exact
    one = one_of(exact)
    n0 = len(chain.states)
    choices: list[list[list[Outcome]]] = [[] for _ in range(n0)]
    actions: list[list[list[C.GroundAction | None]]] = [[] for _ in range(n0)]
    where: list[tuple[World, Belief] | None] = [None] * n0
    labels: list[frozenset[str]] = [frozenset()] * n0
    obs: list[object] = [None] * n0
    frontier = set(chain.frontier)
    copies: dict[tuple[int, str], int] = {}

    def copy(s: int, label: str) -> int:
        k = copies.get((s, label))
        if k is None:
            k = copies[(s, label)] = len(choices)
            choices.append([])
            actions.append([])
            where.append(where[s])
            labels.append(frozenset({label}))
            obs.append(None)
        return k

    for s in range(3, n0):
        st = chain.states[s]
        if st is not None:
            where[s] = (st[1], st[2])
    total = sum((p for _, p, _ in chain.trans[0][0].outcomes), zero_of(exact))
    choices[0] = [[(t, p / total, False) for t, p, _ in chain.trans[0][0].outcomes]]
    actions[0] = [[None for _ in chain.trans[0][0].outcomes]]
    for s in range(3, n0):
        if s in frontier or chain.states[s] is None:
            frontier.add(s)
            continue
        ts = chain.trans[s]
        if len(ts) == 1 and ts[0].outcomes == [(s, one, None)] or not ts:
            continue  # loops for ever without acting: it stays where it is
        out = []
        acts = []
        for tr in ts:
            row: list[Outcome] = []
            acts.append([a for _, _, a in tr.outcomes])
            for t, p, a in tr.outcomes:
                if t == chain.term:
                    t = copy(s, "terminated")
                elif t == chain.stuck:
                    t = copy(s, "stuck")
                row.append((t, p, a is not None))
            out.append(row)
        choices[s] = out
        actions[s] = acts
        st = chain.states[s]
        assert st is not None
        obs[s] = (st[0], st[2].key())
    # "diverged": no run from here can end (nor reach the unexplored part, where it might)
    ends = {k for k in copies.values()} | frontier
    pre: list[set[int]] = [set() for _ in choices]
    for s, chs in enumerate(choices):
        for row in chs:
            for t, p, _ in row:
                if p:
                    pre[t].add(s)
    from .mdp import backward_closure

    live = backward_closure(pre, ends)
    for s in range(3, len(choices)):
        if where[s] is not None and s not in live:
            labels[s] = labels[s] | {"diverged"}
    return Base(choices, where, labels, obs, frontier, exact, actions)


@dataclass
class Decision:
    """The process the values are computed on: state 0 the start; ``kind[s]`` is "live" (it has
    choices), "yes" / "no" (absorbing, the property decided), "frontier" (unexplored: counted as
    failing for the lower bound and satisfying for the upper one); ``choices`` as in ``Base``."""

    choices: list[list[list[Outcome]]]
    kind: list[str]
    exact: bool
    members: list[tuple[tuple[int, Num], ...]]  # the chain states of each point, with their chances

    @property
    def n(self) -> int:
        return len(self.choices)

    def states(self, k: str) -> set[int]:
        return {s for s, x in enumerate(self.kind) if x == k}

    def mdp(self) -> MDP:
        zero = zero_of(self.exact)
        return MDP(
            [
                [([(t, p) for t, p, _ in row], sum((p for _, p, a in row if a), zero)) for row in chs]  # type: ignore[misc]
                for chs in self.choices
            ]
        )


MAX_DECISION_STATES = 1_000_000


def decision_model(base: Base, yes: set[int], no: set[int]) -> Decision:
    """The process on which the agent decides, ``yes`` and ``no`` states absorbing: where no state
    chooses it is ``base`` itself; else each point is the distribution of the chain states the
    agent may be in given what it observed (the states where it chooses merged by what it knows,
    weighted by the chain's own probabilities, given that the property is not yet decided)."""
    exact = base.exact
    zero = zero_of(exact)

    def kind_of(s: int) -> str:
        if s in yes:
            return "yes"
        if s in no:
            return "no"
        if s in base.frontier:
            return "frontier"
        return "live" if base.choices[s] else "no"

    if base.deterministic:
        kinds = [kind_of(s) for s in range(base.n)]
        kinds[0] = "live"
        chs = [c if k == "live" else [] for c, k in zip(base.choices, kinds)]
        return Decision(chs, kinds, exact, [((s, one_of(exact)),) for s in range(base.n)])
    index: dict[object, int] = {}
    choices: list[list[list[Outcome]]] = []
    kind: list[str] = []
    members: list[tuple[tuple[int, Num], ...]] = []
    todo: list[int] = []

    def point(dist: tuple[tuple[int, Num], ...]) -> int:
        key: object = dist
        k = index.get(key)
        if k is None:
            if len(choices) >= MAX_DECISION_STATES:
                raise ModelError(
                    error(
                        "E745",
                        f"the agent's decision process for this property has more than {MAX_DECISION_STATES:,} states",
                        hint="a property judged in the true world splits what the agent knows by what it has not "
                        "yet seen; bound the exploration (--max-actions) or ask about the belief",
                    )
                )
            k = index[key] = len(choices)
            choices.append([])
            s0 = dist[0][0]
            kind.append(kind_of(s0) if len(dist) == 1 else "live")
            members.append(dist)
            if kind[k] == "live":
                todo.append(k)
        return k

    def successors(outs: list[tuple[int, Num, bool]]) -> list[Outcome]:
        alone: dict[tuple[int, bool], Num] = {}
        groups: dict[tuple[object, bool], dict[int, Num]] = {}
        for t, p, a in outs:
            if not p:
                continue
            if kind_of(t) == "live" and base.obs[t] is not None:
                g = groups.setdefault((base.obs[t], a), {})
                g[t] = g.get(t, zero) + p
            else:
                alone[(t, a)] = alone.get((t, a), zero) + p
        row: list[Outcome] = [(point(((t, one_of(exact)),)), p, a) for (t, a), p in alone.items()]
        for (_, a), g in groups.items():
            q = sum(g.values(), zero)
            dist = tuple(sorted((t, p / q) for t, p in g.items()))
            row.append((point(dist), q, a))
        return row

    choices.append([])
    kind.append("live")
    members.append(((0, one_of(exact)),))
    choices[0] = [successors(base.choices[0][0])]
    while todo:
        k = todo.pop()
        dist = members[k]
        nch = len(base.choices[dist[0][0]])
        out = []
        for c in range(nch):
            outs: list[tuple[int, Num, bool]] = []
            for s, mu in dist:
                outs += [(t, mu * p, a) for t, p, a in base.choices[s][c]]
            out.append(successors(outs))
        choices[k] = out
    return Decision(choices, kind, exact, members)


# ---------------------------------------------------------------- values


@dataclass
class PropertyResult:
    property: Property
    value: Any  # a number, or an Interval (min, max) for a program with choices
    at_most: Any  # the upper bound(s) of ``value`` (None where none is proven: R with unexplored runs)
    holds: bool | None  # for a bounded property: holds, fails, or undecided within the bounds
    has_choices: bool
    exact: bool
    unexplored: bool  # the value is an interval because exploration stopped early
    infinite: bool = False  # R: some run never reaches the target
    witness: Witness | None = None
    tied: bool = False  # undecided because a float comparison was decided by the TIE rule (DESIGN.md 2)


@dataclass
class Witness:
    """The most probable run (or beginning of one, up to where the property is decided) that
    satisfies or violates a property: its ground actions, its probability, and how it ends."""

    trace: list[C.GroundAction]
    probability: Num
    satisfies: bool
    ends: str  # "terminated" | "stuck" | "decided" (the property is decided before the run ends)


def check(chain: Chain, props: list[Property]) -> list[PropertyResult]:
    from ..semantics.belief import ties

    before = ties()
    base = base_model(chain)
    judge = Judge(chain)
    out = [_check_one(base, judge, p) for p in props]
    if not chain.exact and (chain.ties or ties() > before):
        # a float degree of belief came within 1e-9 of a number it was compared with, and the TIE rule
        # took it as equal: the chain or the labels may differ in exact arithmetic, so no bound is
        # decided (--exact decides)
        for r in out:
            r.holds = None
            r.tied = True
    return out


def _labels(base: Base, judge: Judge, f: StateFormula) -> set[int]:
    out = set()
    for s in range(1, base.n):
        wb = base.where[s]
        if wb is None or s in base.frontier:
            continue
        if judge.state(f, wb[0], wb[1], base.labels[s]):
            out.add(s)
    return out


def _check_one(base: Base, judge: Judge, prop: Property) -> PropertyResult:
    syn = prop.syntax
    exact = base.exact
    one, zero = one_of(exact), zero_of(exact)
    choices = not base.deterministic
    modes = ["min", "max"] if choices else ["dtmc"]
    if syn.opt is not None:
        modes = [syn.opt] if choices else ["dtmc"]
    program_states = {s for s in range(1, base.n) if base.where[s] is not None and s not in base.frontier}
    neg = False
    kind = syn.path
    yes: set[int]
    no: set[int]
    if kind == "G":  # G φ = ¬F¬φ
        bad = program_states - _labels(base, judge, prop.right)  # type: ignore[arg-type]
        yes, no = bad, set()
        neg = True
        kind = "F"
    elif kind in ("F", "X"):
        yes, no = _labels(base, judge, prop.right), set()  # type: ignore[arg-type]
    elif kind == "U":
        yes = _labels(base, judge, prop.right)  # type: ignore[arg-type]
        no = program_states - yes - _labels(base, judge, prop.left)  # type: ignore[arg-type]
    else:  # C<=k
        yes, no = set(), set()
    if kind == "X":
        yes, no = set(), set()
    dm = decision_model(base, yes, no)
    lo_hi: dict[str, tuple[Num, Any]] = {}
    infinite = False
    unexplored = bool(dm.states("frontier"))
    for mode in modes:
        m = {"min": "max", "max": "min"}.get(mode, mode) if neg else mode
        if syn.kind == "P" and kind == "X":
            phi = _labels(base, judge, prop.right)  # type: ignore[arg-type]
            lo, hi = _next(dm, base, phi, m, exact)
        elif syn.kind == "P" and syn.steps is None:
            targets, fr = dm.states("yes"), dm.states("frontier")
            mdp = dm.mdp()
            lo = reach(mdp, targets, m, exact)[0]
            hi = min(reach(mdp, targets | fr, m, exact)[0], one) if fr else lo
        elif syn.kind == "P":
            lo = _bounded(dm, syn.steps or 0, m, exact, frontier_value=zero, reward=False)
            hi = _bounded(dm, syn.steps or 0, m, exact, frontier_value=one, reward=False) if unexplored else lo
        elif kind == "C":
            lo = _bounded(dm, syn.steps or 0, m, exact, frontier_value=zero, reward=True)
            hi = _bounded(dm, syn.steps or 0, m, exact, frontier_value=None, reward=True) if unexplored else lo
        else:  # R [F φ]
            targets, fr = dm.states("yes"), dm.states("frontier")
            mdp = dm.mdp()
            lo = expected_reward(mdp, targets | fr, m, exact)[0]
            hi = None if fr else lo  # type: ignore[assignment]
            infinite = infinite or lo == INF
        if neg:
            lo, hi = one - hi, one - lo
        lo_hi[mode] = (lo, hi)
    if choices and syn.opt is None:
        value: Any = Interval(lo_hi["min"][0], lo_hi["max"][0])
        at_most: Any = Interval(lo_hi["min"][1], lo_hi["max"][1])
    else:
        value, at_most = lo_hi[modes[0]]
    holds = _verdict(syn, lo_hi, choices, exact) if syn.op is not None else None
    wit = None
    if syn.kind == "P" and kind != "X" and syn.steps is None and not choices:
        # the counterexample of a failed bound, else the most probable run that satisfies it
        sat = not (holds is False and syn.op in (">=", ">"))
        if syn.op is None or holds is False:
            wit = _witness(base, dm, sat != neg, sat)
    return PropertyResult(prop, value, at_most, holds, choices, exact, unexplored, infinite, wit)


def _witness(base: Base, dm: Decision, to_yes: bool, satisfies: bool) -> Witness | None:
    """The most probable path of the chain from the start into the "yes" states (``to_yes``) or
    into the "no" ones: Dijkstra's algorithm on the products of the probabilities (compared in
    floats, the probability kept in the chain's numbers)."""
    import heapq
    import math

    goal = dm.states("yes" if to_yes else "no")
    if not goal:
        return None
    best: dict[int, float] = {0: 0.0}
    back: dict[int, tuple[int, int, int]] = {}
    heap = [(0.0, 0)]
    done: set[int] = set()
    end = -1
    while heap:
        d, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        if s in goal:
            end = s
            break
        for c, row in enumerate(dm.choices[s]):
            for k, (t, p, _) in enumerate(row):
                if not p:
                    continue
                nd = d - math.log(float(p)) if float(p) > 0 else math.inf
                if nd < best.get(t, math.inf):
                    best[t] = nd
                    back[t] = (s, c, k)
                    heapq.heappush(heap, (nd, t))
    if end < 0:
        return None
    trace: list[C.GroundAction] = []
    prob: Num = one_of(base.exact)
    s = end
    while s != 0:
        u, c, k = back[s]
        prob = prob * dm.choices[u][c][k][1]
        a = base.actions[u][c][k]
        if a is not None:
            trace.append(a)
        s = u
    trace.reverse()
    labels = base.labels[end]
    ends = "terminated" if "terminated" in labels else "stuck" if "stuck" in labels else "decided"
    return Witness(trace, prob, satisfies, ends)


# how far from a bound a float value must be for the verdict to hold in exact arithmetic too
FLOAT_MARGIN = 1e-9


def _verdict(syn: PropertySyntax, lo_hi: dict[str, tuple[Num, Any]], choices: bool, exact: bool) -> bool | None:
    """Whether ``value op bound`` holds for every value the bounds allow (True), for none (False),
    or the bounds leave it open (None). With choices a bound must hold under every strategy: the
    minimum is compared for >= and >, the maximum for <= and <."""
    assert syn.op is not None and syn.bound is not None
    if choices and syn.opt is None:
        lo, hi = lo_hi["min" if syn.op in (">=", ">") else "max"]
    else:
        lo, hi = next(iter(lo_hi.values()))
    hi = INF if hi is None else hi
    p: Any = rational(syn.bound) if exact else float(syn.bound)
    if not exact:
        # a float value is right to about 1e-12, not to the last bit: within FLOAT_MARGIN of the bound
        # it decides nothing (undecided, exit 3: --exact decides), so no verdict comes from rounding
        margin = FLOAT_MARGIN * max(1.0, abs(p))
        lo, hi = lo - margin, hi + margin
    cmp: Callable[[Any, Any], bool] = {
        ">=": lambda a, b: a >= b,
        ">": lambda a, b: a > b,
        "<=": lambda a, b: a <= b,
        "<": lambda a, b: a < b,
    }[syn.op]
    if syn.op in (">=", ">"):
        if cmp(lo, p):
            return True
        if not cmp(hi, p):
            return False
        return None
    if cmp(hi, p):
        return True
    if not cmp(lo, p):
        return False
    return None


def _pick(vals: list[Num], mode: str) -> Num:
    return min(vals) if mode == "min" else max(vals)


def _next(dm: Decision, base: Base, phi: set[int], mode: str, exact: bool) -> tuple[Num, Num]:
    """``X φ`` from the initial states: over the agent's first choice, the chance that the state
    after the next action satisfies φ (a run that ends without one stays in its final state).
    Unexplored states count as failing, then as satisfying. ``dm`` has nothing decided: each of its
    points is the distribution of the chain states the agent may be in."""
    zero, one = zero_of(exact), one_of(exact)

    def sat(t: int, top: bool) -> Num:
        if t in base.frontier:
            return one if top else zero
        return one if t in phi else zero

    def value(x: int, top: bool) -> Num:
        if dm.kind[x] == "frontier":
            return one if top else zero
        dist = dm.members[x]
        if not base.choices[dist[0][0]]:
            return sat(dist[0][0], top)  # an end, or a state that loops without acting: it stays
        vals = []
        for c in range(len(base.choices[dist[0][0]])):
            v = zero
            for s, mu in dist:
                for t, p, _ in base.choices[s][c]:
                    v += mu * p * sat(t, top)
            vals.append(v)
        return vals[0] if mode == "dtmc" else _pick(vals, mode)

    (row,) = dm.choices[0]
    lo = sum((p * value(t, False) for t, p, _ in row), zero)
    hi = sum((p * value(t, True) for t, p, _ in row), zero)
    return lo, hi


def _bounded(dm: Decision, k: int, mode: str, exact: bool, *, frontier_value: Num | None, reward: bool) -> Num:
    """Backward induction over ``k`` actions: the chance of reaching a "yes" state (``reward``
    False), or the expected number of actions taken (``reward`` True). An unexplored state is worth
    ``frontier_value``; None: as many actions as remain (the most it can take)."""
    zero, one = zero_of(exact), one_of(exact)
    n = dm.n
    fixed: list[Num | None] = [None] * n
    for s, kd in enumerate(dm.kind):
        if kd == "yes":
            fixed[s] = zero if reward else one
        elif kd == "no":
            fixed[s] = zero
    fr = dm.states("frontier")
    # the start last: its pick of the true world takes no action and leads to live states
    live = [s for s in range(1, n) if dm.kind[s] == "live"] + [0]
    prev: list[Num] = [zero] * n  # the values with one action fewer
    cur: list[Num] = [zero] * n
    for i in range(k + 1):
        cur = [zero] * n
        for s in range(n):
            f = fixed[s]
            if f is not None:
                cur[s] = f
            elif s in fr:
                cur[s] = frontier_value if frontier_value is not None else (rational(i) if exact else float(i))
        for s in live:
            vals = []
            for row in dm.choices[s]:
                v = zero
                for t, p, acts in row:
                    if acts:
                        if i > 0:
                            v += p * ((one + prev[t]) if reward else prev[t])
                    else:
                        v += p * cur[t]  # the start's pick, or an end: no action taken
                vals.append(v)
            cur[s] = vals[0] if mode == "dtmc" else _pick(vals, mode)
        prev = cur
    return cur[0]


# ---------------------------------------------------------------- the labelled model, for other checkers


def labelled_model(chain: Chain, prop: Property) -> tuple[MDP, dict[str, set[int]], list[tuple[int, Num]]]:
    """The model a property is judged on, for another checker (Storm, through ``export``'s DRN):
    the chain with each end a copy of its last state (with a self-loop), the reward "actions", and
    the labels "phi" (φ of φ U ψ), "psi" (the one formula of F, G, X; ψ of U), "terminated",
    "stuck", "diverged" and "unexplored"; with the initial states and their probabilities (state 0
    is the start, which picks one of them)."""
    base = base_model(chain)
    judge = Judge(chain)
    zero = zero_of(base.exact)
    mdp = MDP(
        [[([(t, p) for t, p, _ in row], 1 if any(a for _, _, a in row) else 0) for row in chs] for chs in base.choices]
    )
    labels: dict[str, set[int]] = {}
    if prop.left is not None:
        labels["phi"] = _labels(base, judge, prop.left)
    if prop.right is not None:
        labels["psi"] = _labels(base, judge, prop.right)
    for name in LABELS:
        labels[name] = {s for s in range(base.n) if name in base.labels[s]}
    labels["unexplored"] = set(base.frontier)
    init = [(t, p) for t, p, _ in base.choices[0][0] if p != zero]
    return mdp, labels, init
