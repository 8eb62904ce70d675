"""Worlds, beliefs and traces as short text: the atoms in which worlds differ, the most likely
worlds with their degrees of belief."""

from __future__ import annotations

from collections.abc import Sequence

from ... import core as C
from ...numbers import Rational, prob
from ...semantics.belief import Belief
from ...semantics.world import World, atom_str


def world_labels(worlds: Sequence[World]) -> dict[World, str]:
    """Short names for worlds shown together: only the atoms in which they differ."""
    if not worlds:
        return {}
    common = frozenset.intersection(*[w.atoms for w in worlds]) if len(worlds) > 1 else frozenset()
    out = {}
    for w in worlds:
        atoms = sorted(w.atoms - common, key=lambda a: (a[0], tuple(str(x) for x in a[1])))
        if not atoms:
            out[w] = (
                "{" + ", ".join(atom_str(a, True, w.functional) for a in sorted(w.atoms)) + "}" if w.atoms else "{}"
            )
        else:
            out[w] = ", ".join(atom_str(a, True, w.functional) for a in _ordered(atoms))
    return out


def _ordered(atoms: list[tuple[str, tuple[C.Value, ...]]]) -> list[tuple[str, tuple[C.Value, ...]]]:
    def key(a: tuple[str, tuple[C.Value, ...]]) -> tuple[object, ...]:
        return (a[0],) + tuple((0, v) if isinstance(v, (int, Rational)) else (1, str(v)) for v in a[1])

    return sorted(atoms, key=key)


def world_str(w: World) -> str:
    atoms = w.atom_list()
    return ", ".join(atoms) if atoms else "{} (no atom true)"


def certain_atoms(worlds: Sequence[World]) -> list[str]:
    """The atoms true in every one of several worlds: those ``world_labels`` leaves out."""
    if len(worlds) < 2:
        return []
    common = frozenset.intersection(*[w.atoms for w in worlds])
    return [atom_str(a, True, worlds[0].functional) for a in _ordered(list(common))]


def belief_inline(b: Belief, limit: int = 3, labels: dict[World, str] | None = None) -> str:
    """The most likely worlds with their degrees of belief, then the atoms true in all of them
    (certain, so left out of the worlds' names): ``Loc(2) .60  Loc(3) .27  +2  certain: Holding``."""
    ws = b.worlds()
    labels = labels or world_labels(ws)
    parts = []
    for w in ws[:limit]:
        if b.weights is None:
            parts.append(labels[w])
        else:
            parts.append(f"{labels[w]} {prob(b.weights[w], 2)}")
    if len(ws) > limit:
        parts.append(f"+{len(ws) - limit}")
    certain = certain_atoms(ws)
    if certain:
        parts.append("certain: " + ", ".join(certain))
    return "  ".join(parts)


def trace_str(trace: Sequence[C.GroundAction], pretty: bool = True) -> str:
    return ", ".join(a.pretty() if pretty else str(a) for a in trace)
