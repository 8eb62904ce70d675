"""Outcome queries: with what probability a formula holds when a run ends.

An objective formula (fluents only) is judged in the true world the run ends in; a formula about the
agent's belief (Know, B, E) in its final belief. A run counts when it terminates and the formula
holds there; stuck runs and runs that never end do not. Where exploration stopped early the value is
an interval: what the explored part proves, and that plus the probability of the unexplored runs."""

from __future__ import annotations

from dataclasses import dataclass, replace

from .. import core as C
from ..diagnostics import InputError, error
from ..numbers import zero_of
from ..semantics.belief import View
from .chain import Chain, Num, Transition, quotient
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
    probability: Value  # the explored part's value (min/max over the agent's choices)
    at_most: Num  # what it may grow to with the unexplored runs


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
        raise InputError(error("E013", f"a query is one formula, not a program: {text!r}"))
    ck = Checker(path)
    f = ck.condition(tree.main.cond, Scope(), theory, Ctx("the query", subjective=True, objective_ok=True))
    ck.settle_sorts(theory)
    if ck.failed:
        raise InputError(ck.diags)
    if C.is_subjective(f) and any(True for _ in C.objective_parts(f)):
        raise InputError(
            error(
                "E014",
                f"the query {text!r} mixes the true world with the agent's belief",
                hint="ask about the world (fluents only) or about the belief (Know, B, E), one per --query",
            )
        )
    return Query(text, f, "belief" if C.is_subjective(f) else "world")


def _has_degree(e: C.Expr) -> bool:
    return isinstance(e, (C.Bel, C.Expect)) or any(_has_degree(c) for c in C.children(e))


def query_probability(chain: Chain, q: Query, unexplored: Value) -> QueryResult:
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
    if chain.deterministic:
        v: Value = reach(c.mdp(), {yes}, "dtmc", exact)[0]  # type: ignore[assignment]
        lo = hi = v
    else:
        m, group, _ = quotient(c)
        lo = reach(m, {group[yes]}, "min", exact)[0]  # type: ignore[assignment]
        hi = reach(m, {group[yes]}, "max", exact)[0]  # type: ignore[assignment]
        v = Interval(lo, hi)  # type: ignore[arg-type]
    gap = unexplored.max if isinstance(unexplored, Interval) else unexplored
    top = hi + (gap if gap is not None else zero_of(exact))  # type: ignore[operator]
    return QueryResult(q.text, q.about, v, min(top, 1))  # type: ignore[type-var]
