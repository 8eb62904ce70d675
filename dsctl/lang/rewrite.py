"""Small edits of a mapping's syntax tree, for ``verify-mapping --repair`` (issue 22, item 1).

An edit changes one node of an action refinement (insert a primitive action before or after a
statement, delete one, replace one by another, turn a comparison strict or not, move a number by one,
drop one part of a conjunction or disjunction in a condition) or, when fluent edits are allowed, of a
fluent's formula (the same expression edits). A guard prefixes a refinement with a test that the
agent knows the high-level precondition read through the mapping. A uniform edit inserts the same action beside every
occurrence of another in one refinement and counts one edited node per place. Edits come out in a
fixed order (the tree's order, the vocabulary sorted by its text), so that a search over them is
deterministic. The theories are never touched: only a :class:`~dsctl.lang.syntax.MappingFile`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from itertools import product
from typing import TypeVar

from ..numbers import Rational
from . import syntax as S
from .printer import format_expr, format_program
from .printer.expr import decimal_text

Numbers = tuple[Rational, ...]

# the comparisons an edit may turn strict or not strict (what a threshold "at most" / "less than" is)
_FLIP = {"<": "<=", "<=": "<", ">": ">=", ">=": ">"}


@dataclass(frozen=True)
class Edit:
    """One candidate: the edited mapping, how many nodes it edits, its family and what it does."""

    size: int
    family: str  # "insert", "delete", "replace", "condition", "guard", "fluent"
    where: str  # the action or fluent mapping edited, as "pick(o)" or "fluent In(o, r)"
    what: str  # a sentence: "insert feel(o) after grasp(o)"
    tree: S.MappingFile
    in_loop: bool = False  # the edit lies inside a loop's body


# ---------------------------------------------------------------- expressions


def expr_variants(e: S.Expr, numbers: Numbers = ()) -> Iterator[tuple[str, S.Expr]]:
    """Every expression one node away from ``e``: a comparison turned strict or not strict, a whole
    number moved by one, another number set to one of ``numbers`` (a belief threshold set to θ), one
    part of a conjunction or disjunction dropped (in the tree's order)."""
    match e:
        case S.Compare(op, left, right):
            if op in _FLIP:
                yield f"{_op(op)} → {_op(_FLIP[op])} in {format_expr(e)}", S.Compare(_FLIP[op], left, right)
            for d, x in expr_variants(left, numbers):
                yield d, S.Compare(op, x, right)
            for d, x in expr_variants(right, numbers):
                yield d, S.Compare(op, left, x)
        case S.Num(value) if isinstance(value, int):
            for v in (value - 1, value + 1):
                yield f"{format_expr(e)} → {v}", S.Num(v, str(v))
        case S.Num(value):
            for t in numbers:
                text = decimal_text(t)
                if t != value and "/" not in text:
                    yield f"{format_expr(e)} → {text}", S.Num(t, text)
        case S.Neg(arg):
            for d, x in expr_variants(arg, numbers):
                yield d, _negate(x)
        case S.And(parts) | S.Or(parts):
            cls = type(e)
            for i in range(len(parts)):
                rest = parts[:i] + parts[i + 1 :]
                yield f"drop {format_expr(parts[i])} from {format_expr(e)}", rest[0] if len(rest) == 1 else cls(rest)
            for i, p in enumerate(parts):
                for d, x in expr_variants(p, numbers):
                    yield d, cls(parts[:i] + (x,) + parts[i + 1 :])
        case S.Not(arg):
            for d, x in expr_variants(arg, numbers):
                yield d, S.Not(x)
        case S.App(name, args):
            for i, a in enumerate(args):
                for d, x in expr_variants(a, numbers):
                    yield d, S.App(name, args[:i] + (x,) + args[i + 1 :])
        case S.Quant(kind, vs, body):
            for d, x in expr_variants(body, numbers):
                yield d, S.Quant(kind, vs, x)
        case S.Implies(left, right) | S.Iff(left, right):
            two = type(e)
            for d, x in expr_variants(left, numbers):
                yield d, two(x, right)
            for d, x in expr_variants(right, numbers):
                yield d, two(left, x)
        case _:
            return


def _negate(x: S.Expr) -> S.Expr:
    """``-x`` for an edited argument of a unary minus (-(-1) is written 1)."""
    if isinstance(x, S.Neg):
        return x.arg
    if isinstance(x, S.Num) and isinstance(x.value, int) and x.value <= 0:
        return S.Num(-x.value, str(-x.value))
    return S.Neg(x)


def _op(op: str) -> str:
    return {"<=": "≤", ">=": "≥", "!=": "≠"}.get(op, op)


# ---------------------------------------------------------------- programs

Vocabulary = tuple[S.Call, ...]
# each low-level action: its name, and for each of the agent's arguments the values of its sort that
# an inserted action may give it besides the refinement's parameters (those of a small sort)
LowActions = list[tuple[str, list[list[S.Expr]]]]


def _text(p: S.Program) -> str:
    return " ".join(format_program(p).split())


def program_variants(
    p: S.Program, vocab: Vocabulary, in_seq: bool = False, loop: bool = False, numbers: Numbers = ()
) -> Iterator[tuple[str, str, S.Program, bool]]:
    """Every program one node away from ``p``, as (family, sentence, program), in the tree's order:
    statements inserted, deleted or replaced, and conditions edited (see :func:`expr_variants`); the
    last element says whether the edit lies inside a loop's body."""
    if isinstance(p, S.Seq):
        parts = p.parts
        for i in range(len(parts) + 1):
            for c in vocab:
                where = f"before {_text(parts[i])}" if i < len(parts) else f"after {_text(parts[-1])}"
                yield "insert", f"insert {_text(c)} {where}", S.Seq(parts[:i] + (c,) + parts[i:]), loop
        for i, part in enumerate(parts):
            if isinstance(part, S.Call) and len(parts) > 1:
                rest = parts[:i] + parts[i + 1 :]
                yield "delete", f"delete {_text(part)}", rest[0] if len(rest) == 1 else S.Seq(rest), loop
            for fam, d, x, lp in program_variants(part, vocab, True, loop, numbers):
                yield fam, d, S.Seq(parts[:i] + (x,) + parts[i + 1 :]), lp
        return
    if not in_seq:
        for c in vocab:
            yield "insert", f"insert {_text(c)} before {_text(p)}", S.Seq((c, p)), loop
            yield "insert", f"insert {_text(c)} after {_text(p)}", S.Seq((p, c)), loop
    match p:
        case S.Call():
            for other in vocab:
                if other != p:
                    yield "replace", f"replace {_text(p)} by {_text(other)}", other, loop
            for i, a in enumerate(p.args):
                for d, ex in expr_variants(a, numbers):
                    yield "condition", f"{d} in {_text(p)}", S.Call(p.name, p.args[:i] + (ex,) + p.args[i + 1 :]), loop
        case S.Test(cond):
            for d, ex in expr_variants(cond, numbers):
                yield "condition", f"{d} in the test", S.Test(ex), loop
        case S.While(cond, body):
            for d, ex in expr_variants(cond, numbers):
                yield "condition", f"{d} in the loop guard", S.While(ex, body), loop
            for fam, d, y, lp in program_variants(body, vocab, loop=True, numbers=numbers):
                yield fam, d, S.While(cond, y), lp
        case S.If(branches, otherwise):
            for i, (cond_i, b) in enumerate(branches):
                for d, ex in expr_variants(cond_i, numbers):
                    yield "condition", f"{d} in the test", S.If(_put(branches, i, (ex, b)), otherwise), loop
                for fam, d, y, lp in program_variants(b, vocab, loop=loop, numbers=numbers):
                    yield fam, d, S.If(_put(branches, i, (cond_i, y)), otherwise), lp
            if otherwise is not None:
                for fam, d, y, lp in program_variants(otherwise, vocab, loop=loop, numbers=numbers):
                    yield fam, d, S.If(branches, y), lp
        case S.Star(body):
            for fam, d, y, lp in program_variants(body, vocab, loop=loop, numbers=numbers):
                yield fam, d, S.Star(y), lp
        case S.Choice(parts):
            for i, part in enumerate(parts):
                for fam, d, y, lp in program_variants(part, vocab, loop=loop, numbers=numbers):
                    yield fam, d, S.Choice(_put(parts, i, y)), lp
        case S.Pi(vs, body):
            for fam, d, y, lp in program_variants(body, vocab, loop=loop, numbers=numbers):
                yield fam, d, S.Pi(vs, y), lp
        case _:
            return


_T = TypeVar("_T")


def _put(xs: tuple[_T, ...], i: int, x: _T) -> tuple[_T, ...]:
    return xs[:i] + (x,) + xs[i + 1 :]


def calls_in(p: S.Program) -> list[S.Call]:
    """The primitive actions and procedure calls of ``p``, in the tree's order."""
    out: list[S.Call] = []

    def walk(q: S.Program) -> None:
        match q:
            case S.Call():
                out.append(q)
            case S.Seq(parts) | S.Choice(parts):
                for x in parts:
                    walk(x)
            case S.While(_, body) | S.Star(body) | S.Pi(_, body):
                walk(body)
            case S.If(branches, otherwise):
                for _, b in branches:
                    walk(b)
                if otherwise is not None:
                    walk(otherwise)

    walk(p)
    return out


def insert_beside_all(p: S.Program, after: S.Call, new: S.Call, before: bool) -> tuple[S.Program, int]:
    """``p`` with ``new`` inserted beside (after, or before) every occurrence of ``after``; how many."""
    count = 0

    def go(q: S.Program) -> S.Program:
        nonlocal count
        match q:
            case S.Call() if q == after:
                count += 1
                return S.Seq((new, q) if before else (q, new))
            case S.Seq(parts):
                flat: list[S.Program] = []
                for x in parts:
                    y = go(x)
                    flat.extend(y.parts if isinstance(y, S.Seq) and not isinstance(x, S.Seq) else (y,))
                return S.Seq(tuple(flat))
            case S.While(cond, body):
                return S.While(cond, go(body))
            case S.If(branches, otherwise):
                return S.If(tuple((c, go(b)) for c, b in branches), go(otherwise) if otherwise is not None else None)
            case S.Star(body):
                return S.Star(go(body))
            case S.Choice(parts):
                return S.Choice(tuple(go(x) for x in parts))
            case S.Pi(vs, body):
                return S.Pi(vs, go(body))
        return q

    return go(p), count


# ---------------------------------------------------------------- whole mappings


def vocabulary(tree: S.MappingFile, low_actions: LowActions, am: S.ActionMapping) -> Vocabulary:
    """The primitive actions an edit of ``am`` may insert: those the mapping's refinements use, and
    every low-level action (``low_actions``: name and number of agent's arguments) applied to the
    refinement's own parameters or to the values of a small sort; each once, sorted by its text (the checker rejects the ill-sorted)."""
    found: dict[str, S.Call] = {}
    for a in tree.actions:
        for c in calls_in(a.program):
            found.setdefault(_text(c), S.Call(c.name, c.args))
    names = [S.Name(v.name) for v in am.params]
    for name, values in low_actions:
        for args in product(*[names + list(vs) for vs in values]):
            c = S.Call(name, tuple(args))
            found.setdefault(_text(c), c)
    return tuple(found[k] for k in sorted(found))


def signature(name: str, params: tuple[S.VarDecl, ...]) -> str:
    return f"{name}({', '.join(v.name for v in params)})" if params else name


def single_edits(
    tree: S.MappingFile,
    actions: set[str],
    fluents: set[str],
    low_actions: LowActions,
    numbers: Numbers = (),
) -> Iterator[Edit]:
    """Every mapping one node away from ``tree``: edits of the refinements of ``actions`` and of the
    formulas of ``fluents`` (empty: none), in the mapping's order."""
    for i, am in enumerate(tree.actions):
        if am.name not in actions:
            continue
        vocab = vocabulary(tree, low_actions, am)
        for fam, d, prog, loop in program_variants(am.program, vocab, numbers=numbers):
            new = S.ActionMapping(am.name, am.params, prog)
            yield Edit(1, fam, signature(am.name, am.params), d, _with_action(tree, i, new), loop)
    for i, fm in enumerate(tree.fluents):
        if fm.name not in fluents:
            continue
        for d, f in expr_variants(fm.formula, numbers):
            new_f = S.FluentMapping(fm.name, fm.params, f)
            yield Edit(1, "fluent", f"fluent {signature(fm.name, fm.params)}", d, _with_fluent(tree, i, new_f))


def uniform_edits(tree: S.MappingFile, actions: set[str], low_actions: LowActions) -> Iterator[Edit]:
    """The same action inserted beside every occurrence of another, where it occurs more than once in
    a refinement: one edited node per place (a sensing action after every attempt, say)."""
    for i, am in enumerate(tree.actions):
        if am.name not in actions:
            continue
        vocab = vocabulary(tree, low_actions, am)
        seen: dict[str, S.Call] = {}
        for c in calls_in(am.program):
            seen.setdefault(_text(c), c)
        for key in sorted(seen):
            for new in vocab:
                for before in (False, True):
                    prog, n = insert_beside_all(am.program, seen[key], new, before)
                    if n < 2:
                        continue
                    side = "before" if before else "after"
                    yield Edit(
                        n,
                        "insert",
                        signature(am.name, am.params),
                        f"insert {_text(new)} {side} every {key}",
                        _with_action(tree, i, S.ActionMapping(am.name, am.params, prog)),
                    )


def _with_action(tree: S.MappingFile, i: int, am: S.ActionMapping) -> S.MappingFile:
    return S.MappingFile(tree.path, tree.directives, tree.fluents, _put(tree.actions, i, am))


def _with_fluent(tree: S.MappingFile, i: int, fm: S.FluentMapping) -> S.MappingFile:
    return S.MappingFile(tree.path, tree.directives, _put(tree.fluents, i, fm), tree.actions)


def with_directives(tree: S.MappingFile, target: Callable[[S.Directive], str]) -> S.MappingFile:
    """``tree`` with each directive naming ``target(d)`` instead (the theories read from elsewhere)."""
    ds = tuple(S.Directive(d.kind, target(d)) for d in tree.directives)
    return S.MappingFile(tree.path, ds, tree.fluents, tree.actions)


# ---------------------------------------------------------------- the high-level precondition, through m


class _Unreadable(Exception):
    """The precondition cannot be read through the mapping as a formula (a name it cannot place)."""


def precondition_through(
    poss: S.PreconditionAxiom, am: S.ActionMapping, fluents: tuple[S.FluentMapping, ...]
) -> S.Expr | None:
    """m(Poss(A(x̄))) for the action ``am`` maps: the high-level precondition axiom with ``a`` set to
    A(x̄) (an equation ``a = B(t̄)`` is x̄ = t̄ for B = A and false otherwise), each high-level fluent
    replaced by the formula it is mapped to; None when that is not a formula over the mapping's terms
    (``a`` used otherwise, a definition, a capture of a variable)."""
    used = _names(poss.body) | {v.name for v in am.params}
    for fm in fluents:
        used |= _names(fm.formula) | {v.name for v in fm.params}
    try:
        body = _fresh(poss.body, {}, used)
        body = _action_set(body, poss.action_var, am)
        body = _fluents_read(body, {fm.name: fm for fm in fluents})
    except _Unreadable:
        return None
    return _simplified(body)


def guard_edits(tree: S.MappingFile, actions: set[str], poss: S.PreconditionAxiom | None) -> Iterator[Edit]:
    """Each refinement of ``actions`` guarded by a test that the agent knows m(Poss(A)): where the
    high level forbids A the refinement then has no run at all."""
    if poss is None:
        return
    for i, am in enumerate(tree.actions):
        if am.name not in actions:
            continue
        phi = precondition_through(poss, am, tree.fluents)
        if phi is None or isinstance(phi, S.Bool):
            continue
        guard = S.Test(S.App("Know", (phi,)))
        prog = am.program
        new = S.Seq((guard, *prog.parts)) if isinstance(prog, S.Seq) else S.Seq((guard, prog))
        yield Edit(
            1,
            "guard",
            signature(am.name, am.params),
            f"guard with ?(Know({format_expr(phi)}))",
            _with_action(tree, i, S.ActionMapping(am.name, am.params, new)),
        )


def _names(e: S.Expr) -> set[str]:
    out: set[str] = set()

    def walk(x: object) -> None:
        if isinstance(x, S.Name):
            out.add(x.id)
        elif isinstance(x, S.VarDecl):
            out.add(x.name)
        elif isinstance(x, S.Node):
            for f in x._fields:
                walk(getattr(x, f.name))
        elif isinstance(x, tuple):
            for y in x:
                walk(y)

    walk(e)
    return out


def _map(e: S.Expr, fn: Callable[[S.Expr], S.Expr | None]) -> S.Expr:
    """``e`` rebuilt bottom-up, each node replaced by ``fn(node)`` where that is not None."""
    got = fn(e)
    if got is not None:
        return got
    match e:
        case S.Compare(op, left, right):
            return S.Compare(op, _map(left, fn), _map(right, fn))
        case S.BinOp(op, left, right):
            return S.BinOp(op, _map(left, fn), _map(right, fn))
        case S.Not(arg):
            return S.Not(_map(arg, fn))
        case S.Neg(arg):
            return S.Neg(_map(arg, fn))
        case S.And(parts):
            return S.And(tuple(_map(p, fn) for p in parts))
        case S.Or(parts):
            return S.Or(tuple(_map(p, fn) for p in parts))
        case S.Implies(left, right):
            return S.Implies(_map(left, fn), _map(right, fn))
        case S.Iff(left, right):
            return S.Iff(_map(left, fn), _map(right, fn))
        case S.App(name, args):
            return S.App(name, tuple(_map(a, fn) for a in args))
        case S.Quant(kind, vs, body):
            return S.Quant(kind, vs, _map(body, fn))
        case S.Cond():
            raise _Unreadable
    return e


def _fresh(e: S.Expr, ren: dict[str, str], used: set[str]) -> S.Expr:
    """``e`` with every bound variable renamed to a name used nowhere (no capture when substituting)."""

    def fn(x: S.Expr) -> S.Expr | None:
        if isinstance(x, S.Name) and x.id in ren:
            return S.Name(ren[x.id])
        if isinstance(x, S.Quant):
            inner = dict(ren)
            vs = []
            for v in x.vars:
                k = 1
                while f"{v.name}{k}" in used:
                    k += 1
                used.add(f"{v.name}{k}")
                inner[v.name] = f"{v.name}{k}"
                vs.append(S.VarDecl(f"{v.name}{k}", v.sort))
            return S.Quant(x.kind, tuple(vs), _fresh(x.body, inner, used))
        return None

    return _map(e, fn)


def _action_set(e: S.Expr, var: str, am: S.ActionMapping) -> S.Expr:
    params = tuple(S.Name(v.name) for v in am.params)

    def fn(x: S.Expr) -> S.Expr | None:
        if isinstance(x, S.Compare) and x.op in ("=", "!=") and S.Name(var) in (x.left, x.right):
            other = x.right if x.left == S.Name(var) else x.left
            if not isinstance(other, S.App):
                raise _Unreadable
            if other.name != am.name or len(other.args) != len(params):
                same: S.Expr = S.Bool(False)
            else:
                eqs = tuple(S.Compare("=", p, a) for p, a in zip(params, other.args))
                same = S.Bool(True) if not eqs else eqs[0] if len(eqs) == 1 else S.And(eqs)
            return same if x.op == "=" else S.Not(same)
        if isinstance(x, S.Name) and x.id == var:
            raise _Unreadable
        return None

    return _map(e, fn)


def _fluents_read(e: S.Expr, fluents: dict[str, S.FluentMapping]) -> S.Expr:
    def fn(x: S.Expr) -> S.Expr | None:
        if isinstance(x, S.App) and x.name in fluents:
            fm = fluents[x.name]
            if len(fm.params) != len(x.args):
                raise _Unreadable
            sub = {v.name: a for v, a in zip(fm.params, x.args)}
            free = set().union(*(_names(a) for a in x.args)) if x.args else set()
            return _substituted(fm.formula, sub, free)
        if isinstance(x, S.App) and x.name in ("Know", "B", "E", "Poss"):
            raise _Unreadable
        return None

    return _map(e, fn)


def _substituted(e: S.Expr, sub: dict[str, S.Expr], free: set[str]) -> S.Expr:
    def fn(x: S.Expr) -> S.Expr | None:
        if isinstance(x, S.Name) and x.id in sub:
            return sub[x.id]
        if isinstance(x, S.Quant):
            bound = {v.name for v in x.vars}
            inner = {k: v for k, v in sub.items() if k not in bound}
            if inner and bound & free and _names(x.body) & set(inner):
                raise _Unreadable  # a variable of the arguments would be captured
            return S.Quant(x.kind, x.vars, _substituted(x.body, inner, free))
        return None

    return _map(e, fn)


def _simplified(e: S.Expr) -> S.Expr:
    """``e`` with ⊤ and ⊥ worked out (in conjunctions, disjunctions, negations and quantifiers)."""
    match e:
        case S.Not(arg):
            a = _simplified(arg)
            return S.Bool(not a.value) if isinstance(a, S.Bool) else S.Not(a)
        case S.And(parts) | S.Or(parts):
            unit = isinstance(e, S.And)  # the value a part may be dropped for
            kept: list[S.Expr] = []
            for p in parts:
                q = _simplified(p)
                if isinstance(q, S.Bool):
                    if q.value != unit:
                        return S.Bool(not unit)
                    continue
                kept.append(q)
            if not kept:
                return S.Bool(unit)
            return kept[0] if len(kept) == 1 else type(e)(tuple(kept))
        case S.Quant(kind, vs, body):
            b = _simplified(body)
            return b if isinstance(b, S.Bool) else S.Quant(kind, vs, b)
        case _:
            return e
