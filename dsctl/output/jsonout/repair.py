"""The ``--json`` of ``verify-mapping --repair`` (schema 1): the answer, the edits and their diff,
the verdicts before and after, the work done, and why what remains was not repaired."""

from __future__ import annotations

from ...analysis.repair import Repair
from .. import repair as words
from . import SCHEMA_VERSION
from .verification import verification_json


def repair_json(r: Repair, name: str, written: str | None) -> dict[str, object]:
    return {
        "schema": SCHEMA_VERSION,
        "mapping": r.mapping,
        "repair": words.outcome(r),
        "headline": words.headline(r),
        "complete": r.complete,
        "size": r.size,
        "edits": [{"where": e.where, "what": e.what, "family": e.family, "size": e.size} for e in r.edits],
        "diff": r.diff(name),
        "written": written,
        "original": verification_json(r.original),
        "repaired": verification_json(r.verification) if r.verification is not None else None,
        "candidates": {
            "generated": r.generated,
            "tried": r.tried,
            "ill_formed": r.ill_formed,
            "verified": r.verified,
            "largest_size": r.largest,
        },
        "work": words.work_line(r),
        "out_of_time": r.out_of_time,
        "max_seconds": r.max_seconds,
        "fluent_edits": r.fluent_edits,
        "targets": list(r.targets),
        "reasons": [{"kind": k, "action": a or None, "why": words.why(r, k, a)} for k, a in r.reasons()],
    }
