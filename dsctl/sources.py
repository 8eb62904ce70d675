"""Source texts by path, owned by whoever reads the files and passed to whoever quotes them."""

from __future__ import annotations

from .span import Span


class SourceMap:
    """The text of every file one reader (a Loader, a command) has read, by path, so that diagnostics
    can quote their source line and explanations the conditions as written."""

    def __init__(self) -> None:
        self._texts: dict[str, str] = {}

    def add(self, path: str, text: str) -> None:
        self._texts[path] = text

    def paths(self) -> list[str]:
        """The path of every text read (inline text has a name in angle brackets: ``<trace>``)."""
        return list(self._texts)

    def text_of(self, path: str) -> str | None:
        """The whole text read from ``path``."""
        return self._texts.get(path)

    def text(self, span: Span | None) -> str | None:
        """The source text a span covers, blanks folded."""
        if span is None:
            return None
        text = self._texts.get(span.path)
        if text is None or span.end <= span.start:
            return None
        return " ".join(text[span.start : span.end].split())

    def line(self, path: str, line: int) -> str | None:
        text = self._texts.get(path)
        if text is None:
            return None
        lines = text.split("\n")  # the parser counts lines by '\n' alone
        if 1 <= line <= len(lines):
            return lines[line - 1].rstrip("\r")
        return None

    def end(self, path: str) -> Span:
        """A span just after the last thing in a file (where something missing would go)."""
        text = self._texts.get(path, "")
        stripped = text.rstrip()
        line = stripped.count("\n") + 1
        col = len(stripped) - (stripped.rfind("\n") + 1) + 1
        return Span(path, line, col, line, col + 1, len(stripped), len(stripped) + 1)
