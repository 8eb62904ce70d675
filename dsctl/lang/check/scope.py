"""Names and scopes while checking: reserved words, 'did you mean', variable scopes, and what a place allows."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass, field

from ... import core as C

RESERVED = {"Know", "B", "E", "Poss", "l", "oi", "abs", "min", "max"}
BUILTINS = {"abs": (1, 1), "min": (2, 99), "max": (2, 99)}


def suggest(name: str, candidates: Iterable[str]) -> str | None:
    """The nearest known name, for 'did you mean ...?'."""
    cands = [c for c in set(candidates) if c != name]
    close = difflib.get_close_matches(name, cands, n=1, cutoff=0.6)
    if not close:
        lowered = {c.lower(): c for c in cands}
        if name.lower() in lowered:
            return lowered[name.lower()]
        return None
    return close[0]


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    s = suggest(name, candidates)
    return f"did you mean '{s}'?" if s else None


# ---------------------------------------------------------------- scopes


@dataclass
class Scope:
    """Variables in scope, innermost last; ``free`` collects an axiom's free variables when allowed."""

    vars: dict[str, C.VarInfo] = field(default_factory=dict)
    parent: Scope | None = None
    allow_free: bool = False
    free: dict[str, C.VarInfo] | None = None

    def lookup(self, name: str) -> C.VarInfo | None:
        s: Scope | None = self
        while s is not None:
            if name in s.vars:
                return s.vars[name]
            s = s.parent
        return None

    def child(self, vars: dict[str, C.VarInfo]) -> Scope:
        return Scope(vars, self, self.allow_free, self.free)

    def names(self) -> set[str]:
        out: set[str] = set()
        s: Scope | None = self
        while s is not None:
            out |= set(s.vars)
            s = s.parent
        return out


@dataclass
class Ctx:
    """What a formula may mention where it stands."""

    what: str  # for messages: "the successor state axiom of Loc", "a program condition", ...
    fluents: bool = True  # fluent atoms allowed
    subjective: bool = False  # Know / B / E allowed
    objective_ok: bool = True  # fluents allowed outside Know/B (else: an error, belief programs)
    rigid_only: bool = False  # definitions: no fluents at all
    actions: bool = True
