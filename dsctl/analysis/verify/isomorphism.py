"""θ-isomorphism of a pair (high-level state s_h, low-level belief b), DESIGN.md 1.4.

s_h |= F(n) implies B(m(F(n))) >= θ, and s_h |/= F(n) implies B(¬m(F(n))) >= θ, for every ground
high-level atom F(n); with θ = 1 by Know, decided from the support of b.
"""

from __future__ import annotations

import itertools

from ... import core as C
from ...numbers import Rational, less, one_of, to_float, zero_of
from ...semantics.belief import Belief
from ...semantics.model import Model
from ...semantics.world import World
from .results import Mismatch, Num


def ground_hl_atoms(hl: C.TheoryDef) -> list[tuple[C.FluentSig, tuple[C.Value, ...]]]:
    """Every ground atom of the high-level theory: each fluent with each combination of its arguments
    (and of its value, for a functional fluent)."""
    out = []
    for f in hl.fluents.values():
        sorts = list(f.params) + ([f.result] if f.result is not None else [])
        for combo in itertools.product(*[s.values for s in sorts]):
            out.append((f, tuple(combo)))
    return out


def atom_str(f: C.FluentSig, args: tuple[C.Value, ...]) -> str:
    return f"{f.name}({', '.join(C.format_value(a) for a in args)})" if args else f.name


def degree(b: Belief, values: dict[World, bool], want: bool) -> Num:
    """B of the worlds where ``values`` is ``want``, exactly as a condition B(...) computes it (see
    View.degree): 1 or 0 from the support, otherwise the weights summed in the belief's fixed order."""
    assert b.weights is not None
    sat = [w for w in b.ordered() if values[w] == want]
    if len(sat) == len(b.support):
        return one_of(b.exact)
    if not sat:
        return zero_of(b.exact)
    total: Num = zero_of(b.exact)
    for w in sat:
        total += b.weights[w]
    return total


class Isomorphism:
    """Decides θ-isomorphism for the pairs of one mapping, caching the mapped atoms by world, and keeps
    the smallest margin B - θ seen where it was not below θ (θ < 1 only)."""

    def __init__(self, mapping: C.MappingDef, low: Model, threshold: Rational):
        self.mapping = mapping
        self.low = low
        self.theta = threshold  # as compared: exactly, with float beliefs too
        self.know = threshold == 1
        self.atoms = ground_hl_atoms(mapping.high)
        self.margin: Num | None = None
        self._mapped: dict[tuple[str, tuple[C.Value, ...], World], bool] = {}

    def mapped_holds(self, f: C.FluentSig, args: tuple[C.Value, ...], w: World) -> bool:
        """Whether m(f(args)) holds in the low-level world ``w``."""
        key = (f.name, args, w)
        got = self._mapped.get(key)
        if got is None:
            entry = self.mapping.fluents[f.name]
            got = self.low.ev.holds(entry.formula, dict(zip(entry.params, args)), w)
            self._mapped[key] = got
        return got

    def wrong(self, s_h: World, w: World) -> bool:
        """Whether some mapped atom is, in the low-level world ``w``, not as the high-level state says."""
        return any(self.mapped_holds(f, args, w) != (args in s_h.ext(f.name)) for f, args in self.atoms)

    def mismatches(self, s_h: World, b: Belief) -> list[Mismatch]:
        """The atoms on which ``s_h`` and ``b`` are not θ-isomorphic (none: they are)."""
        out = []
        ws = b.worlds()
        for f, args in self.atoms:
            true_h = args in s_h.ext(f.name)
            values = {w: self.mapped_holds(f, args, w) for w in ws}
            n_true = sum(1 for v in values.values() if v)
            belief: Num | None = None
            agree: Num | None = None
            margin: Num | None = None
            if b.weights is not None:
                belief = degree(b, values, True)
                # B(m(F)) or B(¬m(F)), summed as a program's condition B(...) sums it
                agree = belief if true_h else degree(b, values, False)
                margin = agree - self.theta if isinstance(agree, Rational) else agree - to_float(self.theta)
            against = tuple(w for w, v in values.items() if v != true_h)
            if self.know:
                # Know, decided from the support exactly
                broken = bool(against)
            else:
                assert agree is not None and margin is not None
                broken = less(agree, self.theta)  # exactly, for a float belief too
                if not broken and (self.margin is None or margin < self.margin):
                    self.margin = margin
            if broken:
                weights = tuple(b.weights[w] for w in against) if b.weights is not None else None
                out.append(
                    Mismatch(atom_str(f, args), true_h, belief, n_true, len(ws), against, weights, agree, margin)
                )
        return out
