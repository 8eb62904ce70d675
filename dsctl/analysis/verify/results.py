"""What verify-mapping finds: the verdict, the violations and the reasons that make them, as data.

A violation keeps what makes it (the high-level action, the high-level state, the true low-level
world, the atoms that are not θ-isomorphic with their beliefs and the worlds that disagree, the loop
a refinement can go round): the output modules phrase it for a person or write it as JSON.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Union, get_args

from ... import core as C
from ...diagnostics import Diagnostic
from ...numbers import Rational
from ...semantics.world import World
from ...sources import SourceMap

Num = Union[Rational, float]

ViolationKind = Literal["initial state", "isomorphism", "precondition", "effect", "non-termination", "stuck"]
KINDS: tuple[ViolationKind, ...] = get_args(ViolationKind)


@dataclass(frozen=True)
class Mismatch:
    """One ground high-level atom on which a pair is not θ-isomorphic."""

    atom: str  # "At(near)"
    high: bool  # its truth value at the high level
    belief: Num | None  # B(m(atom)); None where only the support is kept
    holds_in: int  # possible worlds where m(atom) holds
    worlds: int  # possible worlds
    against: tuple[World, ...]  # the possible worlds that disagree with the high level
    # the weights of the worlds in ``against``, in the same order (None where only the support is kept)
    weights: tuple[Num, ...] | None = None
    # B(m(atom)) where the high level says it holds, B(¬m(atom)) where it does not (None: support only)
    agree: Num | None = None
    margin: Num | None = None  # agree - θ: below 0, by how much the belief falls short


# ---------------------------------------------------------------- the reasons, one class per kind


@dataclass(frozen=True)
class NotIsomorphic:
    """Kinds "initial state" and "isomorphism": a pair reached (the initial one, or one after a
    high-level action) is not θ-isomorphic, on the atoms of ``mismatches`` (at least one)."""

    state: World  # the high-level state of the pair
    mismatches: tuple[Mismatch, ...]


@dataclass(frozen=True)
class PossFalse:
    """Kind "precondition": m(A) can terminate, but Poss(A) is false in the high-level state."""

    action: C.GroundAction
    state: World  # the high-level state where Poss(A) is false
    world: World  # the true low-level world in which m(A) terminates


@dataclass(frozen=True)
class EffectNotIsomorphic:
    """Kind "effect": m(A) ends in a belief that is not θ-isomorphic to do(A, s_h)."""

    action: C.GroundAction
    after: World  # the high-level state do(A, s_h)
    world: World  # the true low-level world at the end of m(A)
    mismatches: tuple[Mismatch, ...]


@dataclass(frozen=True)
class Stuck:
    """Kind "stuck": m(A) reaches a point where it cannot go on, in the true world ``world``."""

    action: C.GroundAction
    world: World
    # the primitive action the program tries there, which is not possible in the true world (with the
    # arguments the program gives it); None when the program has no action to try
    attempt: C.GroundAction | None
    blocked: str | None = None  # without an attempt: the program's own account ("a test fails")


@dataclass(frozen=True)
class LoopsSilently:
    """Kind "non-termination": m(A) reaches a loop that goes round without doing any action."""

    action: C.GroundAction
    world: World  # the true world where the loop is reached
    cause: str  # the program's own account of the loop


@dataclass(frozen=True)
class NeverEnds:
    """Kind "non-termination": after the witness no run of m(A) ends, terminated or stuck."""

    action: C.GroundAction
    world: World  # the true world at the end of the witness
    # the actions one run goes on with (up to 12 steps), None when it cannot be followed
    loop: tuple[C.GroundAction, ...] | None = None
    closes: bool = False  # the run comes back to where it was: it never knows enough to stop


@dataclass(frozen=True)
class NotAlmostSurely:
    """Kind "non-termination": from the true world ``world``, m(A) terminates with probability < 1."""

    action: C.GroundAction
    world: World


Reason = Union[NotIsomorphic, PossFalse, EffectNotIsomorphic, Stuck, LoopsSilently, NeverEnds, NotAlmostSurely]


@dataclass
class Violation:
    """One violation: its kind, its witness (a high-level trace and a low-level run to where it shows),
    and its reason. ``threshold`` is θ (1: isomorphism by Know)."""

    kind: ViolationKind
    hl_trace: list[C.GroundAction]
    ll_trace: list[C.GroundAction]
    reason: Reason
    threshold: Num
    hl_action: C.GroundAction | None = None
    occurrences: int = 1  # violations of this kind and high-level action (the shortest one is shown)

    @property
    def mismatches(self) -> tuple[Mismatch, ...]:
        """The atoms that are not θ-isomorphic (kinds initial state, isomorphism and effect)."""
        r = self.reason
        return r.mismatches if isinstance(r, (NotIsomorphic, EffectNotIsomorphic)) else ()

    @property
    def know(self) -> bool:
        """θ = 1: isomorphism is decided by Know, from the possible worlds."""
        return self.threshold == 1


@dataclass
class ActionError:
    """The abstraction error of one ground high-level action: the largest probability, over the pairs
    explored, that a run of m(A) ends in a true world where a mapped atom disagrees with do(A, s_h)."""

    action: C.GroundAction
    error: Num | None  # None: not computed (beliefs kept as their support, and an effect violation)
    hl_trace: list[C.GroundAction]  # the pair where the largest error was seen
    by_construction: bool  # θ = 1 and no effect violation: 0 because known atoms are true
    unexplored: Num | None = None  # probability of the runs cut off (a bound, --epsilon) at that pair
    note: str | None = None  # why there is no number
    # the error split by the true world the runs start in (DESIGN.md 1.4): runs from a world that agrees
    # with s_h on every mapped atom (introduced) and from one that already disagrees (inherited); they
    # add up to ``error``. None where the error is not computed from runs (by construction, or none).
    introduced: Num | None = None
    inherited: Num | None = None
    # the numbers are only lower bounds: a refinement of this action was cut (a bound or --epsilon) at
    # some pair; at the pair shown the error lies in [error, error + unexplored]
    bounded: bool = False


@dataclass
class Verification:
    mapping: str
    representation: str
    sound: bool | None
    complete: bool | None
    bounded: bool
    pairs: int
    hl_actions: int
    ll_states: int
    violations: list[Violation]
    bound_reason: str | None = None
    truncated: int = 0  # groups of violations not listed
    errors: list[Diagnostic] = field(default_factory=list)  # the theories broke a rule while exploring
    threshold: Num = 1.0
    depth: int = 0  # the largest high-level depth of a pair explored (all its actions checked)
    margin: Num | None = None  # smallest B(m(F)) - θ (or B(¬m(F)) - θ) seen where it was >= 0
    action_errors: list[ActionError] = field(default_factory=list)
    all_violations: list[Violation] | None = None  # every violation (with --all)
    queued: int = 0  # pairs found but not explored when a bound was hit
    expanded: int = 0  # pairs whose actions were all checked
    found: int = 0  # violations found (each group counts its occurrences)
    sources: SourceMap | None = None  # the texts the mapping was read from, for quoting the errors
    # every bound that cut the exploration, in the order first hit: those that left pairs unexplored
    # first (``bound_reason`` is the first), then those that cut a refinement short (--epsilon, ...)
    bounds: list[str] = field(default_factory=list)
    epsilon: float | None = None  # where each refinement's exploration stopped (None: breadth-first)

    @property
    def ok(self) -> bool:
        return bool(self.sound) and bool(self.complete)


@dataclass
class Progress:
    """What the exploration has done so far, for a progress display."""

    pairs: int
    explored: int
    queued: int
    depth: int
    violations: int
    margin: Num | None
    ll_states: int
