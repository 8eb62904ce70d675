"""The parts an explanation's reasons are made of, as data: a condition the program decided (its
value, for each Know(phi) in it the degree of belief and the worlds where phi is false with their
weights, the degrees of belief it compares), what the program could do instead, the likelihood of an
action in a world, and why a step counts as noise. Output phrases them (dsctl.output.explain_text);
nothing here is prose."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal, Union

from ... import core as C
from ...diagnostics import ModelError
from ...numbers import Rational, zero_of
from ...semantics.belief import Belief, View
from ...semantics.engine import Engine
from ...semantics.machine import Blocked, Config, Decision, Option
from ...semantics.model import Model
from ...semantics.world import World
from ...sources import SourceMap

Num = Union[Rational, float]
KNOWS_KEPT = 2  # the Know(phi) of a condition judged, in the order they appear
DEGREES_KEPT = 3  # the degrees of belief B(phi), E(t) of a condition valued
DECISIONS_OF = 3  # the configurations whose decisions are kept, of those the program may be in


@dataclass(frozen=True)
class WorldWeight:
    """A world the agent considers possible, with its degree of belief (None: only the support is kept)."""

    world: World
    weight: Num | None


@dataclass(frozen=True)
class KnowCheck:
    """Know(phi) inside a decided condition: whether it holds, B(phi) (None: only the support is
    kept), and every possible world where phi is false, most likely first."""

    formula: str  # phi as its author wrote it
    holds: bool
    belief: Num | None
    false_in: tuple[WorldWeight, ...]


@dataclass(frozen=True)
class DegreeValue:
    """A degree of belief a condition compares: B(phi) or E(t), and its value."""

    kind: Literal["B", "E"]
    formula: str
    value: Num


@dataclass(frozen=True)
class DecisionReason:
    """A condition decided on the way to the program's next steps: as written, its value, and what
    made it so."""

    condition: str
    value: bool
    knows: tuple[KnowCheck, ...] = ()
    degrees: tuple[DegreeValue, ...] = ()


AlternativeKind = Literal["action", "terminate", "nothing"]


@dataclass(frozen=True)
class Alternative:
    """What a program could do at a point: an action (with the agent's arguments; nature fills in
    the rest), terminate, or nothing (with the reasons it cannot go on: a test that fails, ...)."""

    kind: AlternativeKind
    action: str | None = None
    args: tuple[C.Value, ...] = ()
    blocked: tuple[str, ...] = ()


@dataclass(frozen=True)
class Likelihood:
    """An action in one world: whether it is possible there, and its likelihood l(a) (None: not possible)."""

    world: World
    possible: bool
    likelihood: Num | None


NoiseKind = Literal["unlikely", "went off", "disagrees"]


@dataclass(frozen=True)
class Noise:
    """Why a step is noisy: nature's choice is not the most likely one in ``world``, the actual world
    (``actual``) or, when the trace does not determine it, the agent's most likely world. ``kind``:
    a reading the actual world makes unlikely, an effect that went off, or (judged in the most likely
    world, an action without arguments of the agent's) a choice that disagrees with it."""

    kind: NoiseKind
    actual: bool
    world: World
    likeliest: C.GroundAction  # nature's most likely choice there
    likeliest_probability: Num
    probability: Num  # of the choice in the trace


# ---------------------------------------------------------------- building them


def cond_text(e: C.Expr, sources: SourceMap | None = None) -> str:
    """A condition as its author wrote it (from ``sources``), or a short description."""
    t = sources.text(e.span) if sources is not None else None
    if t:
        return t
    if isinstance(e, C.Know):
        return f"Know({cond_text(e.arg, sources)})"
    if isinstance(e, C.NotF):
        return f"¬{cond_text(e.arg, sources)}"
    if isinstance(e, C.Mapped):
        return f"m({e.entry.fluent.name}(…))"
    return "a condition"


def weighed(b: Belief, ws: Iterable[World]) -> tuple[WorldWeight, ...]:
    """The worlds ``ws`` with their weights in ``b``."""
    return tuple(WorldWeight(w, b.weights[w] if b.weights is not None else None) for w in ws)


def decision_reason(d: Decision, view: View, sources: SourceMap | None = None) -> DecisionReason:
    """A decided condition with its value, for Know(phi) the degree of belief and the worlds where phi
    fails, and the degrees of belief it compares."""
    knows: list[KnowCheck] = []
    for k in _knows(d.cond)[:KNOWS_KEPT]:
        ws = view.belief.worlds()
        failing = [w for w in ws if not view.model.ev.holds(k.arg, d.env, w)]
        out = set(failing)
        weights = view.belief.weights
        b = sum((weights[w] for w in ws if w not in out), zero_of(view.belief.exact)) if weights is not None else None
        knows.append(KnowCheck(cond_text(k.arg, sources), not failing, b, weighed(view.belief, failing)))
    degrees: list[DegreeValue] = []
    for node in _degrees(d.cond)[:DEGREES_KEPT]:  # the degrees of belief the condition compares: B(phi) = .31
        try:
            v = view.value(node, d.env)
        except (ModelError, KeyError, TypeError):
            continue  # mentions a variable bound inside the condition
        if isinstance(v, (int, Rational, float)) and not isinstance(v, bool):
            degrees.append(DegreeValue("B" if isinstance(node, C.Bel) else "E", cond_text(node.arg, sources), v))
    return DecisionReason(cond_text(d.cond, sources), d.value, tuple(knows), tuple(degrees))


def decisions(engine: Engine, layer: Iterable[Config], b: Belief) -> list[DecisionReason]:
    """The conditions decided on the way to the next steps of (up to three of) the configurations
    ``layer``, each once."""
    view = View(engine.model, b)
    out: list[DecisionReason] = []
    for cfg in list(layer)[:DECISIONS_OF]:
        log: list[Decision] = []
        engine.machine.options(cfg, view, log)
        for d in log:
            r = decision_reason(d, view, engine.sources)
            if r not in out:
                out.append(r)
    return out


def alternative(o: Option) -> Alternative:
    """An option of the program as what it could do."""
    if o.final:
        return Alternative("terminate")
    if o.action is None:
        return Alternative("nothing", blocked=("the program cannot go on",))
    return Alternative("action", o.action.name, o.args)


def stuck(blocked: Iterable[Blocked]) -> Alternative:
    """Doing nothing, for the reasons of ``blocked`` (each once)."""
    return Alternative("nothing", blocked=tuple(dict.fromkeys(x.reason for x in blocked)))


def likelihoods(model: Model, a: C.GroundAction, ws: Iterable[World]) -> list[Likelihood]:
    """``a`` in each of the worlds ``ws``: possible or not, and its likelihood."""
    return [Likelihood(w, True, model.likelihood(a, w)) if model.poss(a, w) else Likelihood(w, False, None) for w in ws]


def _degrees(e: C.Expr) -> list[C.Bel | C.Expect]:
    if isinstance(e, (C.Bel, C.Expect)):
        return [e]
    return [k for c in C.children(e) for k in _degrees(c)]


def _knows(e: C.Expr) -> list[C.Know]:
    if isinstance(e, C.Know):
        return [e]
    return [k for c in C.children(e) for k in _knows(c)]
