"""The initial belief of a theory: each alternative of its initially axiom read as a closed world
(its facts and definitions, checked against its formula), for every value of its generators,
with its weight.

The initial belief is bounded: an initially axiom that describes more worlds than the model's bound
(``Model.bound_initial``, the command's ``--max-states`` where it has one) is refused (E901) before a
single world is built, so a uniform prior over a million worlds is a located error, not minutes of
work and gigabytes of memory."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import TYPE_CHECKING

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import ZERO, Rational, rational
from .evaluate import Env
from .world import Atom, World, atom_str

MAX_INITIAL = 100_000  # the initial worlds a model builds unless told otherwise (Model.bound_initial)

if TYPE_CHECKING:
    from .model import Model


def initial_count(theory: C.TheoryDef) -> int:
    """How many initial worlds the initially axiom describes: one per value of each alternative's
    generators (equal worlds counted as often as they are described). Nothing is built."""
    total = 0
    for alt in theory.initial:
        n = 1
        for _, vals in alt.generators:
            n *= len(vals)
        total += n
    return total


def check_initial_count(model: Model) -> None:
    """E901 when the initially axiom describes more worlds than the model may build."""
    th = model.theory
    n = initial_count(th)
    limit, option = model.max_initial
    if n <= limit:
        return
    raise ModelError(
        error(
            "E901",
            f"the initial belief has {n} worlds, more than the bound of {limit}"
            + (f" ({option} {limit})" if option else ""),
            th.initial[0].span if th.initial else None,
            notes=("every initial world is built and followed, so the work and memory grow with their number",),
            hint=(f"raise {option}, or " if option else "")
            + "describe fewer initial worlds (smaller sorts or generators)",
        )
    )


def iter_initial(model: Model) -> Iterator[tuple[C.InitialAlternative, World, Rational]]:
    """The initial worlds one by one, as described (an equal world may come twice), with their
    weight as written (an alternative without one weighs 1). Not bounded: the caller stops."""
    for alt in model.theory.initial:
        doms = [vals for _, vals in alt.generators]
        for combo in itertools.product(*doms):
            env: Env = {v: x for (v, _), x in zip(alt.generators, combo)}
            w = _initial_world(model, alt, env)
            weight: C.Value = 1
            if alt.weight is not None:
                weight = model.ev.ev(alt.weight, env, model.empty_world)
            if isinstance(weight, bool) or not isinstance(weight, (int, Rational)) or weight < 0:
                raise ModelError(
                    error("E307", f"an initial weight must be a number >= 0, got {C.format_value(weight)}", alt.span)
                )
            yield alt, w, rational(weight)


def initial_weights(model: Model) -> dict[World, Rational]:
    """The initial worlds with their weights as written (an alternative without one weighs 1);
    E901 before any is built when there are more than the model's bound."""
    th = model.theory
    check_initial_count(model)
    acc: dict[World, Rational] = {}
    tick = model.progress
    for i, (_, w, weight) in enumerate(iter_initial(model)):
        acc[w] = acc.get(w, ZERO) + weight
        if tick is not None and i % 1024 == 0:
            tick(i)
    total = sum(acc.values(), ZERO)
    if total == 0:
        raise ModelError(
            error(
                "E308",
                "the initial belief has no world of positive weight",
                th.initial[0].span if th.initial else None,
            )
        )
    return acc


def _initial_world(model: Model, alt: C.InitialAlternative, env: Env) -> World:
    atoms: set[Atom] = set()
    for fact in alt.facts:
        atoms.add((fact.fluent.name, tuple(model.ev.ev(a, env, model.empty_world) for a in fact.args)))
    facts_world = model.world(atoms)
    for f, vs, psi in alt.defs:
        for t in model.ev.solutions(psi, vs, dict(env), facts_world):
            atoms.add((f.name, t))
    for name, args in atoms:
        f = model.theory.fluents[name]
        sorts = list(f.params) + ([f.result] if f.result is not None else [])
        for v, s in zip(args, sorts):
            if v not in s:
                raise ModelError(
                    error(
                        "E306",
                        f"initially {atom_str((name, args))}, but {C.format_value(v)} is not in {s.describe()}",
                        alt.span,
                    )
                )
    w = model.world(atoms)
    if not model.ev.holds(alt.formula, dict(env), w):
        gen = ", ".join(f"{v.name} = {C.format_value(x)}" for v, x in env.items())
        raise ModelError(
            error(
                "E306",
                f"the initial state is not true in its closed-world reading {w}" + (f" (for {gen})" if gen else ""),
                alt.span,
                hint="state the true atoms as a conjunction of atoms or of  forall x (F(x) <-> ...);  "
                "for several possible worlds write  initially uniform { ... }",
                notes=("every atom the formula does not make true is false",),
            )
        )
    for f in model.theory.fluents.values():
        if f.functional:
            for combo in itertools.product(*[s.values for s in f.params]):
                w.value_of(f, combo, alt.span)
    return w
