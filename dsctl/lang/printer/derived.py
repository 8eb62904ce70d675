"""A theory derived by ``dsctl abstract`` back to text: the theory as ``dsctl show`` prints it, with
comment lines (a header, and notes before some of its items)."""

from __future__ import annotations

from .. import syntax as S
from .expr import WIDTH
from .files import _GROUPED, _theory_item


def comment(text: str, width: int = WIDTH) -> list[str]:
    """``text`` as ``//`` comment lines no longer than ``width`` where its words allow (a line break
    in the text starts a new line: nothing after ``//`` can end the comment)."""
    out: list[str] = []
    for para in text.splitlines() or [""]:
        line = "//"
        for word in para.split():
            if len(line) > 2 and len(line) + 1 + len(word) > width:
                out.append(line)
                line = "//"
            line += " " + word
        out.append(line)
    return out


def format_derived(tree: S.TheoryFile, header: list[str], notes: dict[int, list[str]]) -> str:
    """The theory, its ``header`` comments first and each item's ``notes`` before it; ends in a newline."""
    lines: list[str] = []
    for h in header:
        lines.extend(comment(h))
    prev: S.TheoryItem | None = None
    for k, item in enumerate(tree.items):
        grouped = prev is not None and type(item) is type(prev) and isinstance(item, _GROUPED)
        if lines and not grouped:
            lines.append("")
        for n in notes.get(k, []):
            lines.extend(comment(n))
        lines.append(_theory_item(item))
        prev = item
    return "\n".join(lines) + "\n"
