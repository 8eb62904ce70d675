"""The consistency checks of a theory's axioms, with their errors: exactly one likelihood in [0, 1]
(E711, E712), a functional fluent with exactly one value (E714), and an axiom whose free variables,
quantified universally around it, must all give the same answer (E710, E717)."""

from __future__ import annotations

import itertools
from collections.abc import Callable

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational, rational
from .evaluate import Env
from .world import World, atom_str


def check_likelihood(a: C.GroundAction, w: World, vals: set[C.Value], span: object) -> Rational:
    """The likelihood of ``a`` in ``w`` from the values the axiom gives it: exactly one, a number in [0, 1]."""
    if len(vals) != 1:
        if not vals:
            msg = f"the likelihood axiom gives {a.pretty()} no likelihood in world {w}"
        else:
            shown = ", ".join(sorted(C.format_value(v) for v in vals))
            msg = f"the likelihood axiom gives {a.pretty()} several likelihoods in world {w}: {shown}"
        raise ModelError(
            error(
                "E711",
                msg,
                span,  # type: ignore[arg-type]
                hint="the likelihood axiom must define exactly one u for every action and world",
            )
        )
    (v,) = vals
    if isinstance(v, bool) or not isinstance(v, (int, Rational)):
        raise ModelError(
            error("E712", f"the likelihood of {a.pretty()} in world {w} is {C.format_value(v)}, not a number", span)  # type: ignore[arg-type]
        )
    v = rational(v)
    if not 0 <= v <= 1:
        raise ModelError(
            error(
                "E712",
                f"the likelihood of {a.pretty()} in world {w} is {C.format_value(v)}, outside [0, 1]",
                span,  # type: ignore[arg-type]
            )
        )
    return v


def check_functional(f: C.FluentSig, a: C.GroundAction, w: World, sols: set[tuple[C.Value, ...]], ssa: C.SSA) -> None:
    """A functional fluent has exactly one value for every argument after ``a`` in ``w``."""
    seen: dict[tuple[C.Value, ...], C.Value] = {}
    for t in sols:
        k = t[:-1]
        if k in seen and seen[k] != t[-1]:
            raise ModelError(
                error(
                    "E714",
                    f"after {a.pretty()} in world {w}, {f.name} has two values: "
                    f"{C.format_value(seen[k])} and {C.format_value(t[-1])}",
                    ssa.span,
                )
            )
        seen[k] = t[-1]
    for combo in itertools.product(*[s.values for s in f.params]):
        if combo not in seen:
            what = f"{f.name}({', '.join(C.format_value(c) for c in combo)})" if combo else f.name
            raise ModelError(error("E714", f"after {a.pretty()} in world {w}, {what} has no value", ssa.span))


def per_outer(outer: tuple[C.VarInfo, ...], run: object, env: Env) -> list[tuple[tuple[C.Value, ...], object]]:
    """``run`` for every value of the free variables ``outer`` (bound in a copy of ``env``)."""
    doms = [finite(v.sort, f"the free variable {v.name}") if v.sort is not None else no_sort(v) for v in outer]
    out = []
    for combo in itertools.product(*doms):
        e = dict(env)
        e.update(zip(outer, combo))
        out.append((combo, run(e)))  # type: ignore[operator]
    return out


def agree(
    results: list[tuple[tuple[C.Value, ...], object]],
    outer: tuple[C.VarInfo, ...],
    what: str | Callable[[], str],
    a: C.GroundAction | None,
    w: World,
    span: object,
    show: object,
) -> object:
    """The one result every value of the free variables gives, or E710 naming two that differ."""
    distinct: dict[object, tuple[C.Value, ...]] = {}
    for combo, r in results:
        distinct.setdefault(r, combo)
    if len(distinct) == 1:
        return results[0][1]
    (r1, c1), (r2, c2) = list(distinct.items())[:2]

    def binding(c: tuple[C.Value, ...]) -> str:
        return ", ".join(f"{v.name} = {C.format_value(x)}" for v, x in zip(outer, c))

    names = ", ".join(v.name for v in outer)
    msg = (
        f"{what() if callable(what) else what} is inconsistent in world {w}: its right-hand side depends on the free variable {names} "
        f"(with {binding(c1)}: {show(r1)}; with {binding(c2)}: {show(r2)})"  # type: ignore[operator]
    )
    raise ModelError(
        error(
            "E710",
            msg,
            span,  # type: ignore[arg-type]
            hint=f"bind {names} on the right with exists, where it is used",
            notes=("free variables of an axiom are quantified universally around the whole axiom",),
        )
    )


def finite(sort: C.Sort, what: str) -> tuple[C.Value, ...]:
    """The values of a finite sort (E717 for an infinite one)."""
    if not sort.finite:
        raise ModelError(error("E717", f"{what} ranges over {sort.name}, which is not finite"))
    return sort.values


def no_sort(v: C.VarInfo) -> tuple[C.Value, ...]:
    """E717 for a free variable without a sort."""
    raise ModelError(
        error(
            "E717",
            f"the free variable {v.name} has no sort that dsctl could infer",
            v.span,
            hint=f"bind {v.name} with exists where it is used",
        )
    )


def show_atoms(name: str, r: object) -> str:
    """A set of tuples of fluent ``name`` as atoms, the first four of them."""
    tuples = sorted(r, key=lambda t: tuple(str(x) for x in t))  # type: ignore[call-overload]
    if not tuples:
        return f"no {name} atom holds"
    verb = " holds" if len(tuples) == 1 else " hold"
    return ", ".join(atom_str((name, t)) for t in tuples[:4]) + (" …" if len(tuples) > 4 else "") + verb
