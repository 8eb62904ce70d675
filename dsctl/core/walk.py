"""Passes over resolved formulas and programs: children, rewriting, free variables, and properties."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import assert_never

from .expr import (
    ActionTerm,
    AndF,
    Arith,
    Atom,
    Bel,
    Builtin,
    Cmp,
    Const,
    DefCall,
    Exists,
    Expect,
    Expr,
    FluentValue,
    IffF,
    IfTerm,
    Know,
    Mapped,
    Negate,
    NotF,
    OrF,
    Var,
)
from .symbols import VarInfo


def children(e: Expr) -> Iterator[Expr]:
    match e:
        case Arith(_, a, b) | Cmp(_, a, b) | IffF(a, b):
            yield a
            yield b
        case Negate(a) | NotF(a) | Know(a) | Bel(a) | Expect(a):
            yield a
        case (
            Builtin(_, args)
            | DefCall(_, args)
            | ActionTerm(_, args)
            | FluentValue(_, args)
            | Atom(_, args)
            | Mapped(_, args)
        ):
            yield from args
        case AndF(parts) | OrF(parts):
            yield from parts
        case IfTerm(branches, otherwise):
            for c, t in branches:
                yield c
                yield t
            yield otherwise
        case Exists(_, body):
            yield body
        case Const() | Var():
            return
        case _:
            assert_never(e)


def map_children(e: Expr, fn: Callable[[Expr], Expr]) -> Expr:
    """The same node with ``fn`` applied to each child (for passes that rewrite formulas)."""
    match e:
        case Arith(op, a, b):
            return Arith(op, fn(a), fn(b), e.span)
        case Cmp(op, a, b):
            return Cmp(op, fn(a), fn(b), e.span)
        case IffF(a, b):
            return IffF(fn(a), fn(b), e.span)
        case Negate(a):
            return Negate(fn(a), e.span)
        case NotF(a):
            return NotF(fn(a), e.span)
        case Know(a):
            return Know(fn(a), e.span)
        case Bel(a):
            return Bel(fn(a), e.span)
        case Expect(a):
            return Expect(fn(a), e.span)
        case AndF(parts):
            return AndF(tuple(fn(p) for p in parts), e.span)
        case OrF(parts):
            return OrF(tuple(fn(p) for p in parts), e.span)
        case Exists(vs, body):
            return Exists(vs, fn(body), e.span)
        case Builtin(name, args):
            return Builtin(name, tuple(fn(a) for a in args), e.span)
        case DefCall(d, args):
            return DefCall(d, tuple(fn(a) for a in args), e.span)
        case ActionTerm(act, args):
            return ActionTerm(act, tuple(fn(a) for a in args), e.span)
        case FluentValue(f, args):
            return FluentValue(f, tuple(fn(a) for a in args), e.span)
        case Atom(f, args):
            return Atom(f, tuple(fn(a) for a in args), e.span)
        case Mapped(entry, args):
            return Mapped(entry, tuple(fn(a) for a in args), e.span)
        case IfTerm(branches, otherwise):
            return IfTerm(tuple((fn(c), fn(t)) for c, t in branches), fn(otherwise), e.span)
        case Const() | Var():
            return e
    assert_never(e)


def free_vars(e: Expr) -> frozenset[VarInfo]:
    """The variables of ``e`` bound outside it (memoised per node)."""
    memo = _memo(e)
    got = memo.get("free_vars")
    if got is not None:
        return got  # type: ignore[return-value]
    match e:
        case Var(v):
            out = frozenset((v,))
        case Exists(vs, body):
            out = free_vars(body) - frozenset(vs)
        case _:
            acc: set[VarInfo] = set()
            for c in children(e):
                acc |= free_vars(c)
            out = frozenset(acc)
    memo["free_vars"] = out
    return out


def _memo(e: Expr) -> dict[str, object]:
    """The node's own cache (see ``core``)."""
    memo: dict[str, object] | None = getattr(e, "memo")  # noqa: B009 - set by the core decorator
    if memo is None:
        memo = {}
        object.__setattr__(e, "memo", memo)
    return memo


def is_subjective(e: Expr) -> bool:
    """Whether ``e`` speaks of the agent's belief (Know, B, E) somewhere."""
    memo = _memo(e)
    got = memo.get("subjective")
    if got is not None:
        return bool(got)
    out = isinstance(e, (Know, Bel, Expect)) or any(is_subjective(c) for c in children(e))
    memo["subjective"] = out
    return out


def mentions_fluents(e: Expr) -> bool:
    """Whether ``e`` depends on the state (a fluent atom or value, or a mapped high-level atom)."""
    memo = _memo(e)
    got = memo.get("fluents")
    if got is not None:
        return bool(got)
    out = isinstance(e, (Atom, FluentValue, Mapped)) or any(mentions_fluents(c) for c in children(e))
    memo["fluents"] = out
    return out


def support_decidable(e: Expr) -> bool:
    """Whether the value of a condition depends only on which worlds are possible, not on their
    weights: Know(...), and B(...) compared with 0 or 1."""
    match e:
        case Know():
            return True
        case Bel() | Expect():
            return False
        case Cmp(_, Bel(), Const(v)) | Cmp(_, Const(v), Bel()) if v in (0, 1) and not isinstance(v, bool):
            return True
    return all(support_decidable(c) for c in children(e))


def objective_parts(e: Expr) -> Iterator[Expr]:
    """Fluent atoms and values of ``e`` that stand outside every Know, B and E."""
    if isinstance(e, (Know, Bel, Expect)):
        return
    if isinstance(e, (Atom, FluentValue, Mapped)):
        yield e
        return
    for c in children(e):
        yield from objective_parts(c)
