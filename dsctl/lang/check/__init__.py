"""Syntax trees to checked definitions: names resolved, sorts inferred, and every diagnostic collected.

The checker never stops at the first problem: it records a diagnostic, substitutes something
harmless, and goes on, so that one run of ``dsctl check`` shows everything that is wrong.
"""

from .mapping import check_mapping
from .program import check_program
from .scope import suggest
from .theory import check_theory, oi_is_identity, theory_is_deterministic
from .trace import check_trace

__all__ = [
    "check_mapping",
    "check_program",
    "check_theory",
    "check_trace",
    "oi_is_identity",
    "suggest",
    "theory_is_deterministic",
]
