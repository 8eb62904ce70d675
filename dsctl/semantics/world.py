"""A world: the set of its true ground atoms (closed world), interned by the model."""

from __future__ import annotations

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational

Atom = tuple[str, tuple[C.Value, ...]]
_EMPTY: frozenset[tuple[C.Value, ...]] = frozenset()


class World:
    """A state: the set of its true ground atoms (closed world). Interned by the model, so worlds
    compare by identity."""

    __slots__ = ("atoms", "_ext", "index", "_str", "functional", "order", "__weakref__")

    def __init__(self, atoms: frozenset[Atom], index: int, functional: frozenset[str] = frozenset()):
        self.atoms = atoms
        self.functional = functional  # names of functional fluents, written  loc = 3
        ext: dict[str, set[tuple[C.Value, ...]]] = {}
        for name, args in atoms:
            ext.setdefault(name, set()).add(args)
        self._ext = {k: frozenset(v) for k, v in ext.items()}
        self.index = index
        self._str = ", ".join(atom_str(a, functional=functional) for a in sorted(atoms, key=atom_key))
        # a key that orders worlds by their atoms: the same in every process, unlike hashes, so that
        # sums over worlds are added up in the same order every time
        self.order = tuple(atom_key(a) for a in sorted(atoms, key=atom_key))

    def ext(self, fluent: str) -> frozenset[tuple[C.Value, ...]]:
        return self._ext.get(fluent, _EMPTY)

    def value_of(self, f: C.FluentSig, key: tuple[C.Value, ...], span: object = None) -> C.Value:
        vals = [t[-1] for t in self.ext(f.name) if t[:-1] == key]
        if len(vals) != 1:
            what = f"{f.name}({', '.join(C.format_value(k) for k in key)})" if key else f.name
            msg = (
                f"{what} has no value in world {{{self._str}}}"
                if not vals
                else f"{what} has several values in world {{{self._str}}}"
            )
            raise ModelError(error("E714", msg, span))  # type: ignore[arg-type]
        return vals[0]

    def atom_list(self) -> list[str]:
        """The true atoms, written ``Loc(3)``, in a stable order."""
        return [atom_str(a, compact=True, functional=self.functional) for a in sorted(self.atoms, key=atom_key)]

    def __str__(self) -> str:
        return "{" + self._str + "}"

    def __repr__(self) -> str:
        return f"World{{{self._str}}}"

    def sort_key(self) -> tuple[object, ...]:
        return self.order


def atom_key(a: Atom) -> tuple[object, ...]:
    return (
        a[0],
        tuple((0, v) if isinstance(v, (int, Rational)) and not isinstance(v, bool) else (1, str(v)) for v in a[1]),
    )


def atom_str(a: Atom, compact: bool = False, functional: frozenset[str] = frozenset()) -> str:
    """``Loc(3)``, or for a functional fluent ``loc=3`` (``loc = 3`` when not compact)."""
    name, args = a
    sep = "," if compact else ", "
    if name in functional:
        key, value = args[:-1], args[-1]
        head = f"{name}({sep.join(C.format_value(v) for v in key)})" if key else name
        return f"{head}={C.format_value(value)}" if compact else f"{head} = {C.format_value(value)}"
    if not args:
        return name
    return f"{name}({sep.join(C.format_value(v) for v in args)})"
