"""The sentences of ``verify-mapping --repair`` (issue 22, item 1), said alike by the terminal and
the JSON: what the search found, the work it did, and why the violations that remain were not
repaired."""

from __future__ import annotations

from ..analysis.repair import Repair
from ..analysis.verify import Verification


def outcome(r: Repair) -> str:
    """One word for the answer: "not needed", "repaired", "partial" or "none"."""
    if r.nothing_to_repair:
        return "not needed"
    if r.complete:
        return "repaired"
    if r.bounded:
        return "bounded"
    if r.unproved:
        return "unproved"
    return "partial" if r.edits else "none"


def headline(r: Repair) -> str:
    if r.nothing_to_repair:
        return "nothing to repair: the mapping is already sound and complete"
    if r.original.errors:
        return "no repair searched: the theories break a rule of the semantics (see verify-mapping)"
    if r.unproved:
        return "no repair searched: the mapping has no violation within the bounds (not proved)"
    nodes = "node" if r.size == 1 else "nodes"
    if r.complete:
        return f"repaired with {r.size} edited {nodes}: the repaired mapping is sound and complete"
    if r.bounded:
        assert r.verification is not None
        cut = ", ".join(r.verification.bounds)
        return (
            f"repaired with {r.size} edited {nodes}, not proved: the repaired mapping has no violation within "
            f"the bounds ({cut})"
        )
    if r.edits:
        before, after = len(_groups(r.original)), len(_groups(r.remaining()))
        return (
            f"no complete repair found; the best partial one ({r.size} edited {nodes}) leaves {after} of "
            f"the {before} violation groups, and adds none"
        )
    return "no repair found"


def edit_lines(r: Repair) -> list[str]:
    return [f"{e.where}: {e.what}" for e in r.edits]


def work_line(r: Repair) -> str:
    """What the search did (candidates are distinct mappings, by their printed text)."""
    if r.nothing_to_repair or r.original.errors or r.unproved or not r.targets:
        return "no candidates tried"
    where = ", ".join(r.targets) if r.targets else "nothing"
    stop = (
        f"; stopped after {r.max_seconds:g} s (--max-seconds): not every candidate was tried" if r.out_of_time else ""
    )
    return (
        f"edits of {where}: {r.generated} candidates of at most {r.largest} edited nodes, {r.tried} tried "
        f"({r.ill_formed} rejected by the checker, {r.verified} verified){stop}"
    )


def why(r: Repair, kind: str, action: str) -> str:
    """Why a violation group that remains was not repaired."""
    if r.out_of_time:
        return f"{kind} ({action or 'initial pair'}): the time budget ran out before the search ended"
    if kind == "initial state":
        if not r.fluent_edits:
            return (
                "initial state: the initial pair is fixed by the two theories' initial states and the fluent "
                "mapping, so no edit of an action refinement can change it; the high-level theory's initial "
                "state may be stated wrongly (--allow-fluent-edits also tries edits of the fluents' formulas, "
                "which change what the high level means)"
            )
        return (
            "initial state: no edit of a fluent's formula tried makes the initial pair isomorphic; the "
            "high-level theory's initial state may be stated wrongly"
        )
    if kind == "precondition":
        return (
            f"precondition ({action}): m({action}) terminates where the high-level theory says Poss({action}) "
            "is false, and no edit tried stops it there without breaking the rest; the high-level "
            f"precondition of {action} may be stated wrongly"
        )
    if kind in ("effect", "isomorphism"):
        more = "" if r.fluent_edits else " (--allow-fluent-edits also tries edits of the fluents' formulas)"
        return (
            f"{kind} ({action}): m({action}) ends knowing the mapped atoms otherwise than the high-level "
            f"effect says, and no edit tried changes that; the high-level effect of {action} may be stated "
            f"wrongly, or the repair needs a larger edit{more}"
        )
    return (
        f"{kind} ({action}): no edit of at most {r.largest} edited nodes among those tried makes "
        f"m({action}) always terminate without getting stuck; the refinement needs a larger change"
    )


def reasons(r: Repair) -> list[str]:
    return [why(r, k, a) for k, a in r.reasons()]


def _groups(v: Verification) -> set[tuple[str, str, str]]:
    from ..analysis.repair import groups

    return groups(v)
