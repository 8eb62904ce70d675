"""Explaining a low-level trace z_l: its verdict against a program (complete, incomplete, impossible
and exactly why), the belief after every step, the noise in it, and its reading as high-level actions
z_h through a mapping (DESIGN.md 1.4). The reasons are kept as data (:mod:`.reasons`); output
phrases them.

- :mod:`.result`: the :class:`Explanation` and its parts (steps, segments, failures, misreadings);
- :mod:`.reasons`: decided conditions, alternatives, likelihoods, noise, as data;
- :mod:`.trace`: :func:`explain_trace`, the verdict;
- :mod:`.parse`: the trace parsed against a program;
- :mod:`.noise`: which steps are noise;
- :mod:`.segments`: the high-level reading (segmentations, intents, readings, misreadings).
"""

from .noise import noise_of
from .reasons import (
    Alternative,
    DecisionReason,
    DegreeValue,
    KnowCheck,
    Likelihood,
    Noise,
    WorldWeight,
    cond_text,
    decision_reason,
    decisions,
)
from .result import (
    ExplainStep,
    Explanation,
    ExplanationStatus,
    Failure,
    FailureKind,
    HLBlocked,
    Misread,
    Reading,
    Segment,
)
from .segments import MAX_SEGMENTATIONS, any_refinement, refinement_intents
from .trace import explain_trace, likelihood_failure

__all__ = [
    "MAX_SEGMENTATIONS",
    "Alternative",
    "DecisionReason",
    "DegreeValue",
    "ExplainStep",
    "Explanation",
    "ExplanationStatus",
    "Failure",
    "FailureKind",
    "KnowCheck",
    "Likelihood",
    "HLBlocked",
    "Misread",
    "Noise",
    "Reading",
    "Segment",
    "WorldWeight",
    "any_refinement",
    "cond_text",
    "decision_reason",
    "decisions",
    "explain_trace",
    "likelihood_failure",
    "noise_of",
    "refinement_intents",
]
