"""What explaining a trace finds (an :class:`Explanation`): the verdict, the belief after every step,
the noise, the high-level reading, and the reasons, kept as data (see :mod:`.reasons`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Union

from ... import core as C
from ...numbers import Rational
from ...semantics.belief import Belief
from ...semantics.world import World
from .reasons import Alternative, DecisionReason, Likelihood, Noise, WorldWeight

Num = Union[Rational, float]


@dataclass
class ExplainStep:
    index: int
    action: C.GroundAction
    belief: Belief  # after the action
    worlds: Belief | None  # where the trace so far can have happened (objectively), after the action
    noise: Noise | None = None
    tag: C.GroundAction | None = None


@dataclass
class Reading:
    """One ground high-level atom at the end of a high-level step."""

    atom: str
    z_h: bool  # true in the high-level state z_h leads to
    belief: Num  # the agent's degree of belief in its mapped formula
    actual: bool | None  # its mapped formula in the actual world (None: the trace does not determine it)


@dataclass
class Segment:
    """Steps ``start`` (inclusive) to ``end`` (exclusive) refine ``hl_action``."""

    hl_action: C.GroundAction
    start: int
    end: int
    complete: bool
    intent: list[str] = field(default_factory=list)
    # at the segment's end: what z_h reads, what the agent believes and what the actual world says of
    # each mapped high-level atom
    readings: list[Reading] = field(default_factory=list)

    @property
    def actual_agrees(self) -> bool | None:
        """Whether the actual world agrees with z_h on every mapped atom (None: not determined)."""
        if not self.readings or any(r.actual is None for r in self.readings):
            return None
        return all(r.actual == r.z_h for r in self.readings)


MisreadCause = Literal["false positive", "false negative", "went off"]


@dataclass
class Misread:
    """z_h reads an atom one way at the end of a high-level step, and the actual world says otherwise.
    The cause is the last noisy step before it (none: ``cause`` is None): a reading that was a false
    positive (z_h reads the atom true) or a false negative, or another step that went off."""

    segment: int  # index of the high-level step in z_h
    hl_action: C.GroundAction
    step: int  # the last low-level step of the segment (-1: before any)
    atom: str
    z_h: bool
    belief: Num
    cause: MisreadCause | None = None
    cause_step: int | None = None
    cause_action: C.GroundAction | None = None


@dataclass
class HLBlocked:
    """A high-level action of z_h that is not possible (Poss false) in the high-level state z_h has
    reached when it begins: z_h is then not executable at the high level."""

    index: int  # its position in z_h (the action in progress: len(z_h))
    hl_action: C.GroundAction
    state: World
    complete: bool  # False: the action in progress at the end of the trace

    def describe(self) -> str:
        where = ", ".join(self.state.atom_list()) or "the initial state"
        which = "in progress" if not self.complete else f"action {self.index + 1} of z_h"
        return (
            f"z_h is not executable: {self.hl_action.pretty()} is not possible at the high level in {where} ({which})"
        )


FailureKind = Literal["program", "belief", "likelihood", "refinement"]
ExplanationStatus = Literal["complete", "incomplete", "impossible"]


@dataclass
class Failure:
    """Why a trace cannot go on (or no refinement explains it) at step ``index``, by ``kind``:

    - ``program``, ``refinement``: the program (the refinements) does not allow ``action`` there;
      ``instead`` is what it would do, ``decisions`` the conditions it decided on the way;
    - ``belief``: the belief would become empty; ``considered`` are the worlds the agent considered
      possible (up to six, most likely first);
    - ``likelihood``: ``action`` has likelihood 0 in every world where the trace so far can have
      happened, ``where`` (up to four); ``likelihoods`` is the action in those worlds, and
      ``agent_too`` says the agent also finds it impossible in every world it considers possible
      (``considered``, up to four); otherwise the agent, not seeing nature's choices, still thinks
      it possible.
    """

    index: int
    kind: FailureKind
    action: C.GroundAction
    instead: list[Alternative] = field(default_factory=list)
    decisions: list[DecisionReason] = field(default_factory=list)
    considered: list[WorldWeight] = field(default_factory=list)
    where: list[World] = field(default_factory=list)
    likelihoods: list[Likelihood] = field(default_factory=list)
    agent_too: bool = False


@dataclass
class Explanation:
    status: ExplanationStatus
    trace: list[C.GroundAction]
    initial_belief: Belief
    steps: list[ExplainStep]
    program: str | None
    mapping: str | None
    probability: Num
    failure: Failure | None = None
    # for an incomplete trace: what the program would do next, and the conditions it decided on the way
    next_steps: list[Alternative] = field(default_factory=list)
    why: list[DecisionReason] = field(default_factory=list)
    # for an incomplete trace where the program cannot go on at all: "stuck" (a test fails) or
    # "diverged" (it loops for ever without acting); None when it would act next
    stopped: Literal["stuck", "diverged"] | None = None
    hl_trace: list[C.GroundAction] = field(default_factory=list)
    segments: list[Segment] = field(default_factory=list)
    segmentations: int = 0
    alternatives: list[list[Segment]] = field(default_factory=list)
    unexplained: Failure | None = None
    hl_states: list[World] = field(default_factory=list)
    hl_initial: World | None = None
    notes: list[str] = field(default_factory=list)
    # whether the trace determines the actual world (one world where it can have happened, at every
    # step): then noise is judged against it, otherwise against the agent's most likely world
    actual_known: bool = True
    misread: list[Misread] = field(default_factory=list)
    # z_h is not executable at the high level: the first of its actions (the one in progress too)
    # whose precondition fails in the high-level state it is done in
    hl_blocked: HLBlocked | None = None
