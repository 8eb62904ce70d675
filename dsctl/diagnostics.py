"""Diagnostics as data (severity, stable code, message, span, notes, hint) and the one root exception."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

from .lang.syntax import Span

Severity = Literal["error", "warning", "note"]
ERROR: Severity = "error"
WARNING: Severity = "warning"
NOTE: Severity = "note"


@dataclass(frozen=True)
class Diagnostic:
    """One finding about an input file, with a stable code such as ``E203``."""

    severity: Severity
    code: str
    message: str
    span: Span | None = None
    notes: tuple[str, ...] = ()
    hint: str | None = None
    context: tuple[str, ...] = field(default=(), compare=False)

    @property
    def is_error(self) -> bool:
        return self.severity == ERROR

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {"severity": self.severity, "code": self.code, "message": self.message}
        if self.span is not None:
            out.update(
                path=self.span.path,
                line=self.span.line,
                column=self.span.column,
                end_line=self.span.end_line,
                end_column=self.span.end_column,
            )
        if self.notes:
            out["notes"] = list(self.notes)
        if self.hint:
            out["hint"] = self.hint
        if self.context:
            out["context"] = list(self.context)
        return out


class DsctlError(Exception):
    """The root of dsctl's exceptions: it carries diagnostics that the CLI renders."""

    exit_code = 1

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic]):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("; ".join(d.message for d in self.diagnostics))


class InputError(DsctlError):
    """A file that cannot be read, or a usage error: exit status 2."""

    exit_code = 2


class ModelError(DsctlError):
    """The model breaks a rule of the semantics while running (a likelihood that is not unique,
    likelihoods that do not sum to 1, a value that leaves its sort, an empty belief)."""


def error(
    code: str,
    message: str,
    span: Span | None = None,
    *,
    hint: str | None = None,
    notes: Iterable[str] = (),
    context: Iterable[str] = (),
) -> Diagnostic:
    return Diagnostic(ERROR, code, message, span, tuple(notes), hint, tuple(context))


def warning(
    code: str,
    message: str,
    span: Span | None = None,
    *,
    hint: str | None = None,
    notes: Iterable[str] = (),
    context: Iterable[str] = (),
) -> Diagnostic:
    return Diagnostic(WARNING, code, message, span, tuple(notes), hint, tuple(context))


class Sources:
    """The text of every file read, so that diagnostics can quote their source line."""

    def __init__(self) -> None:
        self._texts: dict[str, str] = {}

    def add(self, path: str, text: str) -> None:
        self._texts[path] = text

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


SOURCES = Sources()


_INVISIBLE = dict.fromkeys(map(ord, "\t\r\f\v\x1c\x1d\x1e\x85\u2028\u2029"), " ")


def visible(line: str) -> str:
    """A source line as it can be quoted on one terminal line: tabs and other breaks become blanks
    (one column each, so that the caret stays under the right character)."""
    return line.translate(_INVISIBLE)


def format_diagnostic(d: Diagnostic, display_path: str | None = None) -> str:
    """``path:line:col: severity[CODE]: message``, the source line, a caret, hint and notes."""
    out: list[str] = []
    if d.span is not None:
        path = display_path or d.span.path
        out.append(f"{path}:{d.span.line}:{d.span.column}: {d.severity}[{d.code}]: {d.message}")
        src = SOURCES.line(d.span.path, d.span.line)
        if src is not None:
            src = visible(src)
            gutter = f"{d.span.line:>4} | "
            out.append(gutter + src)
            start = max(d.span.column - 1, 0)
            if d.span.end_line == d.span.line and d.span.end_column > d.span.column:
                width = d.span.end_column - d.span.column
            else:
                width = max(len(src) - start, 1)
            width = max(1, min(width, max(len(src) - start, 1)))
            out.append(" " * (len(gutter) - 2) + "| " + " " * start + "^" + "~" * (width - 1))
    else:
        out.append(f"{d.severity}[{d.code}]: {d.message}")
    for c in d.context:
        out.append(f"     = {c}")
    for n in d.notes:
        out.append(f"     = note: {n}")
    if d.hint:
        out.append(f"     = hint: {d.hint}")
    return "\n".join(out)
