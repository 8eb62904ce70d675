"""Misreadings (DESIGN.md 1.4): at the end of a high-level step, z_h's state and the true world
disagree on a mapped atom (z_h says ``F``, the world ``¬m(F)``, or the reverse). One judgement for
every place that looks for them: the explanation of a trace, sampled runs, the monitor, and the
exact misread probability."""

from __future__ import annotations

from dataclasses import dataclass

from .. import core as C
from ..semantics.model import Model
from ..semantics.world import World


@dataclass(frozen=True)
class MappedAtom:
    """A ground high-level atom with the low-level formula the mapping gives it."""

    name: str  # as written: Holding, At(near)
    fluent: str
    args: tuple[C.Value, ...]
    formula: C.Expr
    env: dict[C.VarInfo, C.Value]

    def reads(self, s_h: World) -> bool:
        """Whether z_h's state ``s_h`` has the atom."""
        return self.args in s_h.ext(self.fluent)

    def actual(self, model: Model, w: World) -> bool:
        """Whether the mapped formula holds in the low-level world ``w``."""
        return model.ev.holds(self.formula, self.env, w)


def mapped_atoms(mapping: C.MappingDef, limit: int | None = None) -> list[MappedAtom]:
    """Every ground atom of the high-level theory (the first ``limit``), with its mapped formula."""
    from .verify.isomorphism import ground_hl_atoms

    out = []
    for f, args in ground_hl_atoms(mapping.high)[:limit]:
        entry = mapping.fluents[f.name]
        name = f"{f.name}({', '.join(C.format_value(a) for a in args)})" if args else f.name
        out.append(MappedAtom(name, f.name, args, entry.formula, dict(zip(entry.params, args))))
    return out


class Misreads:
    """The misreadings of z_h's states against true worlds, for one mapping and low-level model;
    each pair of states is judged once."""

    def __init__(self, mapping: C.MappingDef, model: Model):
        self.model = model
        self.atoms = mapped_atoms(mapping)
        self._seen: dict[tuple[World, World], tuple[tuple[MappedAtom, bool], ...]] = {}

    def of(self, s_h: World, w: World) -> tuple[tuple[MappedAtom, bool], ...]:
        """The atoms on which ``s_h`` and the true world ``w`` disagree, each with z_h's reading."""
        key = (s_h, w)
        got = self._seen.get(key)
        if got is None:
            got = self._seen[key] = tuple(
                (atom, z) for atom in self.atoms if (z := atom.reads(s_h)) != atom.actual(self.model, w)
            )
        return got


@dataclass(frozen=True)
class RunMisread:
    """A misreading in a run: the high-level action whose end it follows, the actions done by then,
    the atom, and z_h's reading of it (the true world has the opposite)."""

    hl_action: C.GroundAction
    after: int  # actions done when the high-level step ended
    atom: str
    z_h: bool

    def describe(self) -> str:
        said, truth = (self.atom, f"¬{self.atom}") if self.z_h else (f"¬{self.atom}", self.atom)
        done = f"{self.after} action{'' if self.after == 1 else 's'}"
        return f"at the end of {self.hl_action.pretty()} (after {done}): z_h says {said}, the true world {truth}"
