"""The ``--json`` output: the same result values the terminal shows, as a documented, stable schema.

Ground actions and atoms are written without spaces (``move(-1,0)``, ``Loc(3)``); with ``--exact``
numbers are strings ``"p/q"``; an infinite expected value is ``null``.

Here: the encoding and the pieces every result shares. Each kind of result builds its object in a
module of its own: runs, analysis, explanation, verification.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence

from ... import core as C
from ...diagnostics import Diagnostic
from ...numbers import long_numbers, to_json
from ...semantics.belief import Belief

SCHEMA_VERSION = 1


# json escapes the C0 controls itself; these others a terminal would act on too (DEL, C1 controls,
# bidirectional overrides, zero-width marks): written as \\u escapes, which read back the same
_JSON_ACTIVE = {
    c: f"\\u{c:04x}"
    for c in (0x7F, *range(0x80, 0xA0), 0x061C, *range(0x200B, 0x2010), *range(0x2028, 0x202F), *range(0x2066, 0x206A))
} | {0xFEFF: "\\ufeff"}


def dumps(obj: object) -> str:
    """Indented for reading; very large results (long traces) on one line, which is much faster.
    Numbers of any size; no character that a terminal would act on."""
    with long_numbers():
        text = json.dumps(obj, ensure_ascii=False, separators=(",", ":"))
        if len(text) <= 2_000_000:
            text = json.dumps(obj, indent=2, ensure_ascii=False)
    return text.translate(_JSON_ACTIVE)


def line(obj: object) -> str:
    """One JSON object on one line (for JSON-lines streams), with no character a terminal acts on
    (as ``dumps``: an executor's error text reached the terminal with its bidirectional overrides)."""
    with long_numbers():
        return json.dumps(obj, ensure_ascii=False, separators=(",", ":")).translate(_JSON_ACTIVE)


def belief_json(b: Belief) -> list[dict[str, object]]:
    out = []
    for w in b.worlds():
        entry: dict[str, object] = {"world": w.atom_list()}
        entry["probability"] = to_json(b.weights[w]) if b.weights is not None else None
        out.append(entry)
    return out


def diagnostics_json(diags: Sequence[Diagnostic], files: Iterable[str]) -> dict[str, object]:
    return {
        "schema": SCHEMA_VERSION,
        "files": list(files),
        "errors": sum(1 for d in diags if d.is_error),
        "warnings": sum(1 for d in diags if d.severity == "warning"),
        "diagnostics": [d.to_json() for d in diags],
    }


def compact(s: str) -> str:
    return s.replace(", ", ",")


def ground(a: C.GroundAction) -> str:
    return str(a)
