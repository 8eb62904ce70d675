"""verify-mapping: is a refinement mapping a sound and complete θ-abstraction? (DESIGN.md 1.4)

The pairs (high-level state s_h, low-level belief b) reachable from the two initial states by
high-level actions and their refinements are explored. For every pair and every ground high-level
action A:
  1. s_h and b are θ-isomorphic: s_h |= F(n) implies B(m(F(n))) >= θ, and s_h |/= F(n) implies
     B(¬m(F(n))) >= θ (θ = 1: Know, decided from the support);
  2. soundness: if a run of m(A) from b terminates (for some true world in its support), Poss(A)
     holds in s_h and every terminating run ends in a belief θ-isomorphic to do(A, s_h);
  3. completeness: if Poss(A) holds in s_h, m(A) terminates with probability 1 and never gets stuck,
     from every true world in the support of b.
Beside the verdict, the abstraction error of A: the largest probability, over the pairs explored,
that a run of m(A) ends in a true world where a mapped atom disagrees with do(A, s_h).

The modules: ``results`` (the verdict and the violations with their reasons, as data),
``isomorphism`` (θ-isomorphism of a pair), ``refinement`` (one high-level action from one pair:
soundness and completeness), ``error`` (the abstraction error), ``pairs`` (the exploration of the
pairs, and the violations grouped).
"""

from .isomorphism import ground_hl_atoms
from .isomorphism import ground_hl_atoms as _ground_hl_atoms  # the name explain and queries import
from .pairs import Verifier, verify_mapping
from .results import (
    KINDS,
    ActionError,
    EffectNotIsomorphic,
    LoopsSilently,
    Mismatch,
    NeverEnds,
    NotAlmostSurely,
    NotIsomorphic,
    PossFalse,
    Progress,
    Reason,
    Stuck,
    Verification,
    Violation,
    ViolationKind,
)

__all__ = [
    "KINDS",
    "ActionError",
    "EffectNotIsomorphic",
    "LoopsSilently",
    "Mismatch",
    "NeverEnds",
    "NotAlmostSurely",
    "NotIsomorphic",
    "PossFalse",
    "Progress",
    "Reason",
    "Stuck",
    "Verification",
    "Verifier",
    "Violation",
    "ViolationKind",
    "_ground_hl_atoms",
    "ground_hl_atoms",
    "verify_mapping",
]
