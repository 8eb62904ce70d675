"""What parsing returns: a syntax tree, or none, and the diagnostics found on the way."""

from __future__ import annotations

from ...diagnostics import Diagnostic
from .. import syntax as S


class ParseResult:
    """A parsed file and the warnings or errors found on the way."""

    def __init__(self, tree: S.SourceFile | None, diagnostics: list[Diagnostic]):
        self.tree = tree
        self.diagnostics = diagnostics

    @property
    def ok(self) -> bool:
        return self.tree is not None and not any(d.is_error for d in self.diagnostics)
