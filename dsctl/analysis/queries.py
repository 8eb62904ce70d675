"""Outcome queries: with what probability a formula holds when a run ends.

An objective formula (fluents only) is judged in the true world the run ends in; a formula about the
agent's belief (Know, B, E) in its final belief. A run counts when it terminates and the formula
holds there; stuck runs and runs that never end do not. Where exploration stopped early the value is
an interval: what the explored part proves, and that plus the probability of the unexplored runs."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

from .. import core as C
from ..diagnostics import InputError, error
from ..numbers import one_of, zero_of
from ..semantics.belief import Belief, View
from ..semantics.world import World
from .chain import BLOCKED, Chain, Num, Transition, quotient
from .markov import reach
from .statistics import Interval, Value


@dataclass(frozen=True)
class Query:
    text: str
    formula: C.Expr
    about: str  # "world" (objective: the true final world) | "belief" (the final belief)

    @property
    def needs_weights(self) -> bool:
        return _has_degree(self.formula)


@dataclass
class QueryResult:
    text: str
    about: str
    probability: Value  # the explored part's value (an Interval, min and max, over the agent's choices)
    # what it may grow to with the unexplored runs (for a program with choices an Interval: the upper
    # bound of the minimum and that of the maximum); equal to ``probability`` when nothing is unexplored
    at_most: Value


def parse_query(text: str, theory: C.TheoryDef) -> Query:
    """A query over ``theory``'s fluents, checked as a condition is (sorts, names, arities)."""
    from ..lang import syntax as S
    from ..lang.check.checker import Checker
    from ..lang.check.scope import Ctx, Scope
    from ..lang.parse import parse_text

    path = "<query>"
    res = parse_text(f"?({text})", "golog", path)
    if res.tree is None:
        raise InputError(res.diagnostics)
    tree = res.tree
    assert isinstance(tree, S.ProgramFile)
    if tree.procs or not isinstance(tree.main, S.Test):
        raise InputError(error("E017", f"a query is one formula, not a program: {text!r}"))
    ck = Checker(path)
    f = ck.condition(tree.main.cond, Scope(), theory, Ctx("the query", subjective=True, objective_ok=True))
    ck.settle_sorts(theory)
    if ck.failed:
        raise InputError(ck.diags)
    if C.is_subjective(f) and any(True for _ in C.objective_parts(f)):
        raise InputError(
            error(
                "E018",
                f"the query {text!r} mixes the true world with the agent's belief",
                hint="ask about the world (fluents only) or about the belief (Know, B, E), one per --query",
            )
        )
    return Query(text, f, "belief" if C.is_subjective(f) else "world")


def _has_degree(e: C.Expr) -> bool:
    return isinstance(e, (C.Bel, C.Expect)) or any(_has_degree(c) for c in C.children(e))


def query_probability(chain: Chain, q: Query) -> QueryResult:
    model = chain.engine.model

    def holds(s: int) -> bool:
        st = chain.states[s]
        assert st is not None
        _, w, b = st
        if q.about == "world":
            return model.ev.holds(q.formula, {}, w)
        return View(model, b).holds(q.formula, {})

    yes = len(chain.states)
    trans: list[list[Transition]] = []
    for s, ts in enumerate(chain.trans):
        out = []
        for tr in ts:
            if any(t == chain.term for t, _, _ in tr.outcomes) and s >= 3 and holds(s):
                out.append(Transition(tr.option, [(yes if t == chain.term else t, p, a) for t, p, a in tr.outcomes]))
            else:
                out.append(tr)
        trans.append(out)
    trans.append([])
    c = replace(
        chain,
        states=chain.states + [None],
        trans=trans,
        depth=chain.depth + [0],
        parents=chain.parents + [(0, None)],
    )
    exact = chain.exact
    one = one_of(exact)
    if chain.deterministic:
        m, target, cut = c.mdp(), yes, set(chain.frontier)
        v: Value = reach(m, {target}, "dtmc", exact)[0]
        top: Value = min(reach(m, {target} | cut, "dtmc", exact)[0], one) if cut else v
    else:
        # the agent's strategies see its belief, not the true world (``quotient``); each of the
        # minimum and the maximum is proven to lie between what the explored part gives (every
        # unexplored run ends otherwise) and that strategy's chance of the formula or the unexplored
        # part (every unexplored run ends with the formula true)
        m, group, cut = quotient(c)
        target = group[yes]
        v = Interval(reach(m, {target}, "min", exact)[0], reach(m, {target}, "max", exact)[0])
        if cut:
            top = Interval(
                min(reach(m, {target} | cut, "min", exact)[0], one),
                min(reach(m, {target} | cut, "max", exact)[0], one),
            )
        else:
            top = v
    return QueryResult(q.text, q.about, v, top)


@dataclass
class MisreadResult:
    probability: Value  # in the explored part (for a program with choices: an Interval, min and max)
    at_most: Value  # plus the unexplored runs (for a program with choices: the bound of each of min and max)


def misread_probability(chain: Chain) -> MisreadResult | None:
    """The probability that z_h misreads the true world at the end of some high-level step: that some
    mapped atom is true in the high-level state z_h leads to and its mapped formula false in the true
    world (or the other way round). None for a program without a mapping.

    The chain does not keep the high-level state (runs with different z_h may meet in one state), so
    this walks the product of the chain with it; for a program with choices, the minimum and
    maximum over the agent's strategies."""
    from ..numbers import one_of, rational
    from .markov import MDP
    from .misread import Misreads

    engine = chain.engine
    mapping = engine.mapping
    if mapping is None or engine.hl_model is None:
        return None
    exact = chain.exact
    zero = zero_of(exact)
    h0 = engine.hl_initial()
    assert h0 is not None
    judge = Misreads(mapping, engine.model)

    def misreads(h: object, s: int) -> bool:
        st = chain.states[s]
        assert st is not None
        return bool(judge.of(h, st[1]))  # type: ignore[arg-type]

    if not chain.deterministic:
        return _misread_over_strategies(chain, h0, misreads)
    # product states: 0 start, 1 misread (target), 2 unexplored, 3 a run that ended without one
    index: dict[tuple[int, object], int] = {}
    choices: list[list[tuple[list[tuple[int, Num]], int]]] = [[], [], [], []]
    todo: deque[tuple[int, object]] = deque()

    def node(s: int, h: object) -> int:
        if s in chain.frontier:
            return 2
        if s in (chain.term, chain.stuck):
            return 3
        k = index.get((s, h))
        if k is None:
            k = index[(s, h)] = len(choices)
            choices.append([])
            todo.append((s, h))
        return k

    total = sum((p for _, p, _ in chain.trans[0][0].outcomes), zero)
    choices[0] = [([(node(t, h0), p / total) for t, p, _ in chain.trans[0][0].outcomes], 0)]
    while todo:
        s, h = todo.popleft()
        ts = chain.trans[s]
        if not ts:
            choices[index[(s, h)]] = [([(3, one_of(exact))], 0)]
            continue
        share: Num = rational(1, len(ts)) if exact else 1.0 / len(ts)
        succ: dict[int, Num] = {}
        for tr in ts:
            h2 = h
            bad = False
            for ev in tr.option.events:
                if ev.kind == "end":
                    h2 = engine.hl_do(ev.hl, h2)  # type: ignore[arg-type]
                    bad = bad or misreads(h2, s)
            for t, p, _ in tr.outcomes:
                k = 1 if bad else node(t, h2)
                succ[k] = succ.get(k, zero) + share * p
        choices[index[(s, h)]] = [(list(succ.items()), 0)]
    m = MDP(choices)
    v = reach(m, {1}, "dtmc", exact)[0]
    u = reach(m, {2}, "dtmc", exact)[0]
    return MisreadResult(v, min(v + u, one_of(exact)))


def _misread_over_strategies(chain: Chain, h0: object, misreads: Callable[[object, int], bool]) -> MisreadResult:
    """The misread probability of a program with choices: its minimum and maximum over the agent's
    strategies. The product of the chain with z_h's state is a chain of its own (a state's
    configuration is the program's with z_h's state: the agent knows which high-level actions it
    has done), and its decision process is the quotient by what the agent knows, as for every
    other value."""
    engine = chain.engine
    exact = chain.exact
    one = one_of(exact)
    # product states: 0 start, 1 misread (the target), 2 a run that ended without one, 3 unexplored
    states: list[tuple[object, World, Belief] | None] = [None, None, None, None]
    trans: list[list[Transition]] = [[], [], [], []]
    index: dict[tuple[int, object], int] = {}
    todo: deque[tuple[int, object]] = deque()

    def node(s: int, h: object) -> int:
        if s in chain.frontier:
            return 3
        if s in (chain.term, chain.stuck):
            return 2
        k = index.get((s, h))
        if k is None:
            st = chain.states[s]
            assert st is not None
            k = index[(s, h)] = len(states)
            states.append(((st[0], h), st[1], st[2]))
            trans.append([])
            todo.append((s, h))
        return k

    trans[0] = [Transition(chain.trans[0][0].option, [(node(t, h0), p, a) for t, p, a in chain.trans[0][0].outcomes])]
    while todo:
        s, h = todo.popleft()
        k = index[(s, h)]
        ts = chain.trans[s]
        if not ts:
            trans[k] = [Transition(BLOCKED, [(2, one, None)])]
            continue
        out = []
        for tr in ts:
            h2 = h
            bad = False
            for ev in tr.option.events:
                if ev.kind == "end":
                    h2 = engine.hl_do(ev.hl, h2)  # type: ignore[arg-type]
                    bad = bad or misreads(h2, s)
            out.append(Transition(tr.option, [(1 if bad else node(t, h2), p, a) for t, p, a in tr.outcomes]))
        trans[k] = out
    n = len(states)
    product = Chain(engine, states, trans, 1, 2, {3}, {}, [0] * n, exact)  # type: ignore[arg-type]
    m, group, cut = quotient(product)
    target = {group[1]}
    v = Interval(reach(m, target, "min", exact)[0], reach(m, target, "max", exact)[0])
    top = Interval(min(reach(m, target | cut, "min", exact)[0], one), min(reach(m, target | cut, "max", exact)[0], one))
    return MisreadResult(v, top)
