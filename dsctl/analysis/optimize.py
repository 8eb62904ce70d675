"""``dsctl optimize``: a cheaper program, or a cheaper refinement mapping, that still means what the
original means (issue 22, item 3).

The search works on syntax trees (``dsctl.lang.syntax``). Each candidate is a rewrite of the
original, printed (``dsctl.lang.printer``) into a private temporary folder, loaded and checked as
any file is, and kept only when

* its chain (the refined high-level program's, for a mapping) is closed, has no choices and
  terminates with probability 1, decided on the chain's graph (every reachable state reaches the
  end; exact, no rounding);
* for a mapping, ``verify-mapping`` proves it sound and complete at the same θ, with no bound cut;
* its expected number of low-level actions (the cost, ``run --enumerate``) is smaller than the best
  so far.

The rewrites, enumerated in a fixed order (so the result is deterministic):

1. drop a sensing action (an action all of whose arguments are nature's, as ``sonar()``);
2. move a sensing action that comes just before an ``if`` into one of its branches only;
3. inside a loop whose body ends with a sensing action, act without sensing while Know(ψ):
   ``while c do A; s done`` becomes ``while c do if Know(ψ) then A else A; s fi done``, for ψ of the
   shape of the program's own atoms ``∃x (F(x) ∧ x op c)`` with op ≤ or ≥ and every constant c of
   F's sort, nearest to the program's own constants first.

A local search applies the best rewrite of a round and starts the next round from it, until no
rewrite is cheaper, the time budget or the candidate cap is spent, or it is interrupted (Ctrl-C):
then the best found so far is the answer.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import core as C
from ..diagnostics import DsctlError
from ..lang import syntax as S
from ..lang.printer import format_expr, format_file
from ..lang.syntax.base import node_fields
from ..numbers import ONE, Num

# ---------------------------------------------------------------- results


@dataclass
class Candidate:
    """A program or mapping the search evaluated and kept."""

    text: str  # the file, as written to -o
    rewrites: tuple[str, ...]  # what was done to the original, in order
    cost: float  # expected low-level actions (floating point, as the search compares them)
    exact: Num | None = None  # the same, in exact rationals (computed for the original and the answer)

    @property
    def value(self) -> float:
        """The cost shown: the exact one where it is known."""
        return float(self.exact) if self.exact is not None else self.cost


@dataclass
class LowerBound:
    """A lower bound on the expected actions of any program reaching the goal (Storm's POMDP module)."""

    value: float | None  # None: not computed (``note`` says why)
    note: str
    target: str = ""  # the goal condition, as a formula over the low-level fluents
    states: int = 0  # POMDP states


@dataclass
class Optimization:
    kind: str  # "program" | "mapping"
    source: str  # the file rewritten (the program, or the mapping of a high-level program)
    program: str  # the program whose cost is measured
    original: Candidate
    best: Candidate
    threshold: Num = ONE
    tried: int = 0  # candidates evaluated
    rejected: dict[str, int] = field(default_factory=dict)  # why candidates were not kept
    rounds: int = 0
    stopped: str | None = None  # None: no rewrite of the best is cheaper; else what cut the search
    lower_bound: LowerBound | None = None

    @property
    def improved(self) -> bool:
        if self.best.exact is not None and self.original.exact is not None:
            return bool(self.best.exact < self.original.exact)
        return self.best.cost < self.original.cost


class NotOptimizable(Exception):
    """The original cannot be the start of a search (it does not terminate, verify, ...)."""


# ---------------------------------------------------------------- rewrites


def replace(n: Any, **changes: Any) -> Any:
    """A copy of the syntax node ``n`` with some fields changed (nodes are frozen)."""
    kw = {f.name: getattr(n, f.name) for f in node_fields(n)}
    kw.update(changes)
    return type(n)(**kw)


def _sensing_actions(theory: C.TheoryDef) -> set[str]:
    """Actions all of whose (at least one) arguments are nature's: the program writes them as ``a()``."""
    return {n for n, a in theory.actions.items() if a.params and all(p.nature for p in a.params)}


def _is_sensing(p: S.Program, sensing: set[str]) -> bool:
    return isinstance(p, S.Call) and p.name in sensing and not p.args


def _seq(parts: list[S.Program]) -> S.Program:
    if not parts:
        return S.Nil()
    return parts[0] if len(parts) == 1 else S.Seq(tuple(parts))


def _prepend(a: S.Program, p: S.Program) -> S.Program:
    return S.Seq((a, *p.parts)) if isinstance(p, S.Seq) else S.Seq((a, p))


@dataclass(frozen=True)
class Atom:
    """The shape ``∃v (F(v) ∧ v op c)`` of a condition of the program: F, v and the integer range of
    F's argument."""

    fluent: str
    var: str
    lo: int
    hi: int


def _atom_of(e: S.Expr, theory: C.TheoryDef) -> tuple[Atom, int] | None:
    if not (isinstance(e, S.Quant) and e.kind == "exists" and len(e.vars) == 1):
        return None
    v = e.vars[0].name
    body = e.body
    if not (isinstance(body, S.And) and len(body.parts) == 2):
        return None
    f, cmp = body.parts
    if not (isinstance(f, S.App) and len(f.args) == 1 and f.args[0] == S.Name(v)):
        return None
    if not (isinstance(cmp, S.Compare) and cmp.left == S.Name(v) and isinstance(cmp.right, S.Num)):
        return None
    sig = theory.fluents.get(f.name)
    if sig is None or len(sig.params) != 1 or not isinstance(cmp.right.value, int):
        return None
    sort = sig.params[0]
    if sort.kind != "int" or sort.lo > sort.hi:
        return None
    return Atom(f.name, v, sort.lo, sort.hi), cmp.right.value


def _walk_exprs(n: Any) -> Iterator[S.Expr]:
    if isinstance(n, tuple):
        for x in n:
            yield from _walk_exprs(x)
        return
    if not isinstance(n, S.Node):
        return
    if isinstance(n, (S.Quant, S.App, S.Compare, S.And, S.Or, S.Not)):
        yield n
    for f in node_fields(n):
        if f.name != "span" and not f.name.endswith("_span"):
            yield from _walk_exprs(getattr(n, f.name))


class Guards:
    """The ψ to try, made as they are asked for (a sort may be large): every ``∃v (F(v) ∧ v ≤ c)``
    and ``∃v (F(v) ∧ v ≥ c)`` for the shapes of the program's own atoms, c over F's sort, nearest to
    the atoms' own constants first, then the smaller first (``spread``: only constants at most that
    far)."""

    def __init__(self, shapes: dict[Atom, set[int]], spread: int | None):
        self.shapes, self.spread = shapes, spread

    def __iter__(self) -> Iterator[S.Expr]:
        seen: set[tuple[str, str, str, int]] = set()
        for atom, consts in self.shapes.items():
            far = atom.hi - atom.lo if self.spread is None else self.spread
            for d in range(far + 1):
                for c in sorted({k + s for k in consts for s in (-d, d)}):
                    if not atom.lo <= c <= atom.hi or min(abs(c - k) for k in consts) != d:
                        continue
                    for op in ("<=", ">="):
                        key = (atom.fluent, atom.var, op, c)
                        if key in seen:
                            continue
                        seen.add(key)
                        v = S.Name(atom.var)
                        yield S.Quant(
                            "exists",
                            (S.VarDecl(atom.var),),
                            S.And((S.App(atom.fluent, (v,)), S.Compare(op, v, S.Num(c, str(c))))),
                        )


def guard_formulas(tree: S.Node, theory: C.TheoryDef, spread: int | None = None) -> Guards:
    """The ψ to try for the atoms of ``tree`` (see :class:`Guards`)."""
    shapes: dict[Atom, set[int]] = {}
    for e in _walk_exprs(tree):
        got = _atom_of(e, theory)
        if got is not None:
            shapes.setdefault(got[0], set()).add(got[1])
    return Guards(shapes, spread)


Rewrite = tuple[S.Program, str]


def _local(p: S.Program, sensing: set[str], guards: Iterable[S.Expr]) -> Iterator[Rewrite]:
    """The rewrites at the node ``p`` itself."""
    if isinstance(p, S.Seq):
        parts = list(p.parts)
        for i, q in enumerate(parts):
            if _is_sensing(q, sensing):
                yield _seq(parts[:i] + parts[i + 1 :]), f"drop {q.name}()"  # type: ignore[union-attr]
        for i in range(len(parts) - 1):
            a, nxt = parts[i], parts[i + 1]
            if _is_sensing(a, sensing) and isinstance(nxt, S.If):
                labels = [format_expr(c) for c, _ in nxt.branches] + (["else"] if nxt.otherwise is not None else [])
                for j, label in enumerate(labels):
                    branches = tuple((c, _prepend(a, b) if k == j else b) for k, (c, b) in enumerate(nxt.branches))
                    otherwise = nxt.otherwise
                    if j == len(nxt.branches) and otherwise is not None:
                        otherwise = _prepend(a, otherwise)
                    new = S.If(branches, otherwise)
                    name = a.name  # type: ignore[union-attr]
                    yield _seq(parts[:i] + [new] + parts[i + 2 :]), f"move {name}() into the branch {label} only"
    if isinstance(p, S.While) and isinstance(p.body, S.Seq) and len(p.body.parts) >= 2:
        *act, last = p.body.parts
        if _is_sensing(last, sensing) and not any(_is_sensing(a, sensing) for a in act):
            for psi in guards:
                know = S.App("Know", (psi,))
                body = S.If(((know, _seq(list(act))),), p.body)
                yield (
                    S.While(p.cond, body),
                    f"in the loop while {format_expr(p.cond)}: act without {last.name}() "  # type: ignore[union-attr]
                    f"while {format_expr(know)}",
                )


def rewrites(p: S.Program, sensing: set[str], guards: Iterable[S.Expr]) -> Iterator[Rewrite]:
    """Every single rewrite of ``p``, outermost first, then inside its parts in order."""
    yield from _local(p, sensing, guards)
    if isinstance(p, (S.Seq, S.Choice)):
        for i, q in enumerate(p.parts):
            for new, what in rewrites(q, sensing, guards):
                yield replace(p, parts=p.parts[:i] + (new,) + p.parts[i + 1 :]), what
    elif isinstance(p, (S.Star, S.Pi, S.While)):
        for new, what in rewrites(p.body, sensing, guards):
            yield replace(p, body=new), what
    elif isinstance(p, S.If):
        for i, (c, b) in enumerate(p.branches):
            for new, what in rewrites(b, sensing, guards):
                yield replace(p, branches=p.branches[:i] + ((c, new),) + p.branches[i + 1 :]), what
        if p.otherwise is not None:
            for new, what in rewrites(p.otherwise, sensing, guards):
                yield replace(p, otherwise=new), what


def file_rewrites(tree: S.Node, sensing: set[str], guards: Iterable[S.Expr]) -> Iterator[tuple[S.Node, str]]:
    """Every single rewrite of a program file's main program and procedures, or of each action entry
    of a mapping."""
    if isinstance(tree, S.ProgramFile):
        if tree.main is not None:
            for new, what in rewrites(tree.main, sensing, guards):
                yield replace(tree, main=new), what
        for i, proc in enumerate(tree.procs):
            for new, what in rewrites(proc.body, sensing, guards):
                entry = replace(proc, body=new)
                yield replace(tree, procs=tree.procs[:i] + (entry,) + tree.procs[i + 1 :]), f"proc {proc.name}: {what}"
    elif isinstance(tree, S.MappingFile):
        for i, am in enumerate(tree.actions):
            for new, what in rewrites(am.program, sensing, guards):
                entry = replace(am, program=new)
                yield replace(tree, actions=tree.actions[:i] + (entry,) + tree.actions[i + 1 :]), f"{am.name}: {what}"


# ---------------------------------------------------------------- evaluation


def terminates_surely(chain: Any) -> bool:
    """The closed chain of a program without choices ends (terminates, not stuck) with probability 1:
    every state reachable from the start reaches the terminal state (exact: a graph property)."""
    n = len(chain.trans)
    succ: list[set[int]] = [set() for _ in range(n)]
    for s, ts in enumerate(chain.trans):
        for tr in ts:
            for t, prob, _ in tr.outcomes:
                if prob:
                    succ[s].add(t)
    reach, todo = {0}, [0]
    while todo:
        s = todo.pop()
        for t in succ[s]:
            if t not in reach:
                reach.add(t)
                todo.append(t)
    if chain.stuck in reach:
        return False
    pred: list[set[int]] = [set() for _ in range(n)]
    for s in range(n):
        for t in succ[s]:
            pred[t].add(s)
    good, todo = {chain.term}, [chain.term]
    while todo:
        s = todo.pop()
        for t in pred[s]:
            if t not in good:
                good.add(t)
                todo.append(t)
    return reach <= good


class Evaluator:
    """Prints a candidate into a private folder, loads, checks and measures it."""

    def __init__(self, program: C.ProgramDef, max_states: int, threshold: Num):
        from ..lang.parse import parse_file

        self.program = program
        self.kind = "mapping" if program.mapping is not None else "program"
        self.max_states, self.threshold = max_states, threshold
        self.dir = tempfile.TemporaryDirectory(prefix="dsctl-optimize-")
        self.count = 0
        self.loader: Any = None
        self.last: tuple[str, C.ProgramDef] | None = None  # the candidate loaded last
        prog_tree = parse_file(program.path).tree
        assert isinstance(prog_tree, S.ProgramFile)
        self.prog_tree = prog_tree
        if program.mapping is not None:
            m = program.mapping
            tree = parse_file(m.path).tree
            assert isinstance(tree, S.MappingFile)
            dirs = {"high": os.path.abspath(m.high.path), "low": os.path.abspath(m.low.path)}
            self.tree: S.Node = replace(
                tree, directives=tuple(replace(d, target=dirs.get(d.kind, d.target)) for d in tree.directives)
            )
            self.theory = m.low
        else:
            self.tree = replace(
                prog_tree,
                directives=tuple(
                    replace(d, target=os.path.abspath(program.theory.path)) if d.kind == "theory" else d
                    for d in prog_tree.directives
                ),
            )
            self.theory = program.theory
        self.source = program.mapping.path if program.mapping is not None else program.path

    def close(self) -> None:
        self.dir.cleanup()

    def text(self, tree: S.Node) -> str:
        return format_file(tree)  # type: ignore[arg-type]

    def output_text(self, tree: S.Node) -> str:
        """The file as written to -o: with the original's theory lines (relative, as in the original)."""
        from ..lang.parse import parse_file

        orig = parse_file(self.source).tree
        return format_file(replace(tree, directives=orig.directives))  # type: ignore[union-attr]

    def exact_cost(self, tree: S.Node) -> Num | None:
        """The expected actions in exact rationals (None: the exact chain did not close)."""
        return self.evaluate(tree, exact=True)[2]

    def evaluate(self, tree: S.Node, exact: bool = False) -> tuple[float | None, str, Num | None]:
        """The candidate's cost, or None and why it was not kept."""
        from ..analysis.chain import explore
        from ..analysis.markov import INF, expected_reward
        from ..lang.loader import Loader
        from ..semantics.engine import Engine

        self.count += 1
        folder = Path(self.dir.name)
        if self.loader is None:
            self.loader = Loader()  # one for the whole search: the theories are read once
        loader = self.loader
        try:
            if self.kind == "mapping":
                mpath = folder / f"candidate{self.count}.map"
                mpath.write_text(self.text(tree), encoding="utf-8")
                ppath = folder / f"candidate{self.count}.golog"
                # the program refined through the candidate (its own mapping line, if any, replaced:
                # the mapping may also have come from --map)
                kept = tuple(d for d in self.prog_tree.directives if d.kind not in ("mapping", "theory"))
                ptree = replace(self.prog_tree, directives=(*kept, S.Directive("mapping", str(mpath))))
                ppath.write_text(format_file(ptree), encoding="utf-8")
            else:
                ppath = folder / f"candidate{self.count}.golog"
                ppath.write_text(self.text(tree), encoding="utf-8")
            prog = loader.program(ppath)
            self.last = (self.text(tree), prog)
        except DsctlError:
            return None, "did not check", None
        try:
            engine = Engine(prog, exact=exact)
            if not exact and not engine.rep.support_only:
                # beliefs with weights in floating point could merge states that differ only by
                # rounding, and so close a chain that does not close: explored in rationals instead
                engine = Engine(prog, exact=True)
            chain = explore(engine, max_states=self.max_states)
        except DsctlError:
            return None, "broke a rule of the semantics", None
        if chain.frontier or chain.bound_hit or chain.partial:
            return None, "did not close its chain within --max-states", None
        if not chain.deterministic:
            return None, "had choices", None
        if not terminates_surely(chain):
            return None, "may not terminate", None
        # what run --enumerate reports as the expected number of actions (statistics.analyse), without
        # the rest of its analysis: the chain is closed and ends surely, so the expectation is finite
        cost = expected_reward(chain.mdp(), {chain.term, chain.stuck}, "dtmc", engine.exact)[0]
        if cost == INF:
            return None, "had no expected length", None
        return float(cost), "", cost

    def verifies(self, tree: S.Node) -> tuple[bool, str]:
        if self.kind != "mapping":
            return True, ""
        from ..analysis.verify import verify_mapping
        from ..lang.loader import Loader

        text = self.text(tree)
        try:
            if self.last is not None and self.last[0] == text and self.last[1].mapping is not None:
                m = self.last[1].mapping  # the mapping the cost was measured with
            else:
                self.count += 1
                path = Path(self.dir.name) / f"verify{self.count}.map"
                path.write_text(text, encoding="utf-8")
                m = Loader().mapping(path)
            v = verify_mapping(m, threshold=self.threshold)
        except DsctlError:
            return False, "did not verify"
        if v.bounded:
            return False, "had its verification cut by a bound"
        if not v.ok:
            return False, "was not sound" if not v.sound else "was not complete"
        return True, ""


# ---------------------------------------------------------------- the search


def optimize(
    program: C.ProgramDef,
    *,
    max_seconds: float = 600,
    max_candidates: int | None = None,
    max_states: int = 200_000,
    threshold: Num = ONE,
    spread: int | None = None,
    progress: Callable[[str], None] | None = None,
    clock: Callable[[], float] = time.monotonic,
) -> Optimization:
    """The cheapest rewrite of ``program`` (of its mapping, for a high-level program) that the local
    search finds. Ctrl-C stops the search: the answer is the best so far (``stopped`` says so)."""
    ev = Evaluator(program, max_states, threshold)
    try:
        return _search(ev, program, max_seconds, max_candidates, spread, progress or (lambda _: None), clock)
    finally:
        ev.close()


def _search(
    ev: Evaluator,
    program: C.ProgramDef,
    max_seconds: float,
    max_candidates: int | None,
    spread: int | None,
    say: Callable[[str], None],
    clock: Callable[[], float],
) -> Optimization:
    start = clock()
    cost, why, _ = ev.evaluate(ev.tree)
    if cost is None:
        raise NotOptimizable(f"the original {ev.kind} cannot be the start of a search: it {why}")
    ok, why = ev.verifies(ev.tree)
    if not ok:
        raise NotOptimizable(f"the original mapping {why} at θ = {ev.threshold}: there is no meaning to keep")
    sensing = _sensing_actions(ev.theory)
    guards = guard_formulas(ev.tree, ev.theory, spread)
    original = Candidate(ev.output_text(ev.tree), (), cost)
    res = Optimization(ev.kind, ev.source, program.path, original, original, ev.threshold)
    best_tree, seen = ev.tree, {ev.text(ev.tree)}
    say(f"original: {cost:.4f} expected low-level actions")
    round_best: tuple[float, S.Node, str] | None = None
    try:
        while True:
            res.rounds += 1
            round_best = None
            for tree, what in file_rewrites(best_tree, sensing, guards):
                if clock() - start > max_seconds:
                    res.stopped = f"the time budget (--max-seconds {max_seconds:g})"
                    break
                if max_candidates is not None and res.tried >= max_candidates:
                    res.stopped = f"the candidate cap ({max_candidates})"
                    break
                text = ev.text(tree)
                if text in seen:
                    continue
                seen.add(text)
                res.tried += 1
                c, why, _ = ev.evaluate(tree)
                bar = round_best[0] if round_best is not None else res.best.cost
                if c is not None and c >= bar - 1e-9:
                    c, why = None, "not cheaper"
                if c is not None:
                    ok, why = ev.verifies(tree)
                    if not ok:
                        c = None
                if c is None:
                    res.rejected[why] = res.rejected.get(why, 0) + 1
                    continue
                round_best = (c, tree, what)
                say(f"round {res.rounds}, candidate {res.tried}: {c:.4f} ({what})")
            if round_best is None:
                break
            best_tree = _take(res, ev, round_best)
            round_best = None
            if res.stopped is not None:
                break
    except KeyboardInterrupt:
        res.stopped = "an interrupt (Ctrl-C)"
        if round_best is not None:  # the best of the round so far is kept and checked
            best_tree = _take(res, ev, round_best)
    try:
        res.original.exact = ev.exact_cost(ev.tree)
        res.best.exact = res.original.exact if res.best is res.original else ev.exact_cost(best_tree)
    except KeyboardInterrupt:
        pass  # the floating-point costs stand
    return res


def relocate(text: str, source: str, out: str | os.PathLike[str]) -> str:
    """``text`` (a file printed with ``source``'s theory lines) with each relative theory or mapping
    path rewritten so that it names the same file from where ``out`` is written."""
    from ..lang.parse import kind_of, parse_text

    tree = parse_text(text, kind_of(source) or "golog", source).tree
    assert tree is not None  # (the printer's output parses back)
    here = os.path.dirname(os.path.abspath(source))
    there = os.path.dirname(os.path.abspath(out))

    def moved(target: str) -> str:
        if os.path.isabs(target):
            return target
        return os.path.relpath(os.path.join(here, target), there)

    dirs = tuple(replace(d, target=moved(d.target)) for d in tree.directives)  # type: ignore[union-attr]
    return format_file(replace(tree, directives=dirs))


def _take(res: Optimization, ev: Evaluator, found: tuple[float, S.Node, str]) -> S.Node:
    c, tree, what = found
    res.best = Candidate(ev.output_text(tree), (*res.best.rewrites, what), c)
    return tree


__all__ = [
    "Candidate",
    "LowerBound",
    "NotOptimizable",
    "Optimization",
    "guard_formulas",
    "optimize",
    "relocate",
    "rewrites",
]
