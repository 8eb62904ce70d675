"""Where a thing stands in a source file. The base layer, beside diagnostics.py and sources.py: every
stage names places (syntax nodes, core forms, the program machine, diagnostics), and none of them needs
the front end for it."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Span:
    """A region of a source file: 1-based line and column of its start and end (end exclusive)."""

    path: str
    line: int
    column: int
    end_line: int
    end_column: int
    start: int = 0
    end: int = 0

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.column}"
