"""The words for an explanation's reasons (plain text, no markup): a decided condition, what the
program would do instead, why a trace fails or is not explained, why a step is noise and what caused
a misreading. The terminal, JSON ("reason", "details", "why", "next", "noise", "cause") and HTML
output all say them so."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from .. import core as C
from ..numbers import prob, short

if TYPE_CHECKING:  # only the types: phrasing needs none of the analysis loaded
    from ..analysis.explain.reasons import Alternative, DecisionReason, Noise, WorldWeight
    from ..analysis.explain.result import Failure, Misread
    from ..semantics.world import World

WORLDS_SHOWN = 4  # the worlds named where Know(phi) fails


def atoms(w: World) -> str:
    """A world as its true atoms: 'Loc(2), Door'."""
    return ", ".join(w.atom_list())


def world_weight(x: WorldWeight) -> str:
    """A possible world with its degree of belief: 'Loc(2) (.600)'; '{}' when no atom is true."""
    label = atoms(x.world) or "{}"
    return label if x.weight is None else f"{label} ({prob(x.weight)})"


def decision(d: DecisionReason) -> str:
    """'Know(Loc(1)) is false: Know(Loc(1)) fails (B = .2): it is false in Loc(2) (.600), ...'."""
    out = f"{d.condition} is {'true' if d.value else 'false'}"
    parts = []
    for k in d.knows:
        deg = f"B = {short(k.belief)}" if k.belief is not None else "possible worlds only"
        if k.holds:
            parts.append(f"Know({k.formula}) holds ({deg})")
        else:
            shown = ", ".join(world_weight(w) for w in k.false_in[:WORLDS_SHOWN])
            more = " …" if len(k.false_in) > WORLDS_SHOWN else ""
            parts.append(f"Know({k.formula}) fails ({deg}): it is false in {shown}{more}")
    parts.extend(f"{g.kind}({g.formula}) = {short(g.value)}" for g in d.degrees)
    if parts:
        out += ": " + "; ".join(parts)
    return out


def alternative(a: Alternative) -> str:
    """'move(1)', 'terminate', 'nothing (the test Loc(1)? fails)'."""
    if a.kind == "terminate":
        return "terminate"
    if a.kind == "nothing":
        return f"nothing ({'; '.join(a.blocked)})" if a.blocked else "nothing"
    return f"{a.action}({', '.join(C.format_value(v) for v in a.args)})"


def alternatives(xs: Iterable[Alternative]) -> list[str]:
    """Each alternative's words, each once."""
    return list(dict.fromkeys(alternative(a) for a in xs))


def instead(xs: Iterable[Alternative], stop: str = "terminate") -> str:
    """What a program would do instead: 'do move(1)', 'do one of sonar(), move(1)', 'terminate'."""
    items = alternatives(xs)
    acts = [i for i in items if i != "terminate"]
    shown = acts[:6]
    more = f" (or {len(acts) - 6} more)" if len(acts) > 6 else ""
    parts = []
    if shown:
        parts.append(("do " if len(shown) == 1 else "do one of ") + ", ".join(shown) + more)
    if len(acts) < len(items):
        parts.append(stop)
    return " or ".join(parts) if parts else "nothing"


def reason(f: Failure) -> str:
    """Why a trace cannot go on at step ``f.index``, in one sentence."""
    a = f.action.pretty()
    match f.kind:
        case "program" | "refinement":
            return f"the program does not allow {a} here: it would {instead(f.instead)}"
        case "belief":
            return f"the belief would become empty: {a} has probability 0 in every world the agent considers possible"
        case "likelihood":
            if f.agent_too:
                listed = ", ".join(atoms(w.world) for w in f.considered)
                return f"{a} has likelihood 0 in every world the agent considers possible ({listed})"
            return (
                f"{a} has likelihood 0 in every world where the trace so far can have happened "
                f"({', '.join(atoms(w) for w in f.where)}), though the agent, not seeing nature's choices, "
                "still thinks it possible"
            )


def unexplained(f: Failure) -> str:
    """Why no refinement explains step ``f.index``."""
    return (
        f"no refinement explains {f.action.pretty()} here: the refinements would "
        f"{instead(f.instead, 'end the high-level trace here')}"
    )


def details(f: Failure) -> list[str]:
    """What backs the reason: the conditions decided (to be read after 'because'), the worlds the
    agent considered possible, or the action's likelihood in each world."""
    a = f.action.pretty()
    match f.kind:
        case "program" | "refinement":
            return [decision(d) for d in f.decisions]
        case "belief":
            return [f"the agent considered possible: {', '.join(world_weight(w) for w in f.considered)}"]
        case "likelihood":
            return [
                f"in {atoms(x.world)}: l({a}) = {short(x.likelihood)}"
                if x.possible
                else f"in {atoms(x.world)}: {a} is not possible"
                for x in f.likelihoods
            ]


def because(f: Failure) -> bool:
    """Whether the details are the conditions decided (read after 'because')."""
    return f.kind in ("program", "refinement")


def noise(n: Noise) -> str:
    """'went off (in the actual world Loc(2): move(-1, -1): .6, this one: .2)'."""
    there = f"{n.likeliest.pretty()}: {short(n.likeliest_probability)}, this one: {short(n.probability)}"
    if n.actual:
        where = f"the actual world {atoms(n.world) or '{} (no atom true)'}"
    else:
        where = f"the most likely world {atoms(n.world)}"
    match n.kind:
        case "unlikely":
            return f"unlikely in {where} (there {there})"
        case "disagrees":
            return f"disagrees with {where} (there {there})"
        case "went off":
            return f"went off (in {where}: {there})"


def cause(m: Misread) -> str:
    """The noisy step that explains a misreading ('' when none does)."""
    if m.cause is None or m.cause_action is None:
        return ""
    if m.cause == "went off":
        return f"step {m.cause_step} ({m.cause_action.pretty()}) went off"
    return f"the reading at step {m.cause_step} ({m.cause_action.pretty()}) was a {m.cause}"
