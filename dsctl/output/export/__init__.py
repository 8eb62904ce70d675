"""Writing an explored chain for other tools: the PRISM language and Storm's explicit DRN format (to
cross-check the analysis with a probabilistic model checker), and Graphviz DOT (to look at it).

Every format numbers the states as the chain does: state 0 is the start (its one choice picks the
true initial world), ``chain.term`` and ``chain.stuck`` are absorbing, and so are the states of
``chain.frontier`` (not expanded because a bound was hit). PRISM and Storm want every state to have
a choice, so absorbing states get a self-loop without reward. Labels: "terminated", "stuck",
"unexplored"; the reward structure "actions" gives 1 to each choice that performs an action (the
rewards of ``Chain.mdp``). Probabilities are written exactly: fractions as ``p/q``, floats with
``repr`` (which reads back as the same double); outcomes of a choice that share a successor (nature's
instances often do) are merged, a float sum rounded once. Storm keeps DRN's state numbers; from PRISM
it numbers the reachable states itself (the variable ``s`` is the chain's number).

The package: ``explicit`` (the form PRISM and DRN are written from, and the numbers), one module
per format (``prism``, ``drn``, ``dot``), and here the choice between them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...diagnostics import printable
from .dot import to_dot
from .drn import mdp_to_drn, to_drn
from .explicit import number
from .prism import mdp_to_prism, to_prism

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain

FORMATS = ("prism", "drn", "dot")


def export(chain: Chain, fmt: str) -> str:
    """The chain in ``fmt``: "prism", "drn" or "dot"."""
    # the only text from input is in comments and quoted DOT strings: shown, never acted on
    if fmt == "prism":
        return printable(to_prism(chain), lines=True)
    if fmt == "drn":
        return printable(to_drn(chain), lines=True)
    if fmt == "dot":
        return printable(to_dot(chain), lines=True)
    raise ValueError(f"unknown export format {fmt!r} (expected one of {', '.join(FORMATS)})")


__all__ = ["FORMATS", "export", "to_prism", "to_drn", "to_dot", "mdp_to_prism", "mdp_to_drn", "number"]
