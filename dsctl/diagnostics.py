"""Diagnostics as data (severity, stable code, message, span, notes, hint) and the one root exception."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

from .sources import SourceMap
from .span import Span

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


_INVISIBLE = dict.fromkeys(map(ord, "\t\r\f\v\x1c\x1d\x1e\x85\u2028\u2029"), " ")


def _escape(c: str) -> str:
    n = ord(c)
    return f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}"


# Characters a terminal would act on instead of showing: C0 and C1 controls and DEL (escape
# sequences, bells, carriage returns), and the invisible format characters that reorder or hide
# text (bidirectional overrides and isolates, zero-width marks, the byte order mark).
_ACTIVE = [chr(c) for c in (*range(0x20), 0x7F, *range(0x80, 0xA0))] + list(
    "\u061c\u200b\u200c\u200d\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2028\u2029\u2066\u2067\u2068\u2069\ufeff"
)
_PRINTABLE = {ord(c): _escape(c) for c in _ACTIVE}
_PRINTABLE_LINES = {k: v for k, v in _PRINTABLE.items() if k not in (0x0A, 0x09)}


def printable(text: str, *, lines: bool = False) -> str:
    """``text`` with every character a terminal would act on shown as a visible escape (``\\x1b``,
    ``\\u202e``): what came from input can never clear a screen, set a title or reorder a line.
    With ``lines``, line breaks and tabs are kept."""
    return text.translate(_PRINTABLE_LINES if lines else _PRINTABLE)


def visible(line: str) -> str:
    """A source line as it can be quoted on one terminal line: tabs and other breaks become blanks
    (one column each, so that the caret stays under the right character)."""
    return line.translate(_INVISIBLE)


_QUOTE_WIDTH = 160  # the most of a source line a diagnostic quotes


def format_diagnostic(d: Diagnostic, display_path: str | None = None, sources: SourceMap | None = None) -> str:
    """``path:line:col: severity[CODE]: message``, the source line (when ``sources`` has the file), a
    caret, hint and notes."""
    out: list[str] = []
    if d.span is not None:
        path = printable(display_path or d.span.path)
        out.append(f"{path}:{d.span.line}:{d.span.column}: {d.severity}[{d.code}]: {printable(d.message)}")
        src = sources.line(d.span.path, d.span.line) if sources is not None else None
        if src is not None:
            raw = visible(src)
            start = max(d.span.column - 1, 0)
            if d.span.end_line == d.span.line and d.span.end_column > d.span.column:
                width = d.span.end_column - d.span.column
            else:
                width = max(len(raw) - start, 1)
            width = max(1, min(width, max(len(raw) - start, 1)))
            # escapes are wider than the characters they show: the caret moves with them
            before, under = printable(raw[:start]), printable(raw[start : start + width])
            src = before + under + printable(raw[start + width :])
            col, width = len(before), max(len(under), 1)
            if len(src) > _QUOTE_WIDTH:  # a long line: the part around the caret
                left = max(0, min(col - 20, len(src) - _QUOTE_WIDTH))
                shown = src[left : left + _QUOTE_WIDTH]
                width = min(width, _QUOTE_WIDTH - (col - left))
                src = ("…" if left else "") + shown + ("…" if left + _QUOTE_WIDTH < len(src) else "")
                col = col - left + (1 if left else 0)
            gutter = f"{d.span.line:>4} | "
            out.append(gutter + src)
            out.append(" " * (len(gutter) - 2) + "| " + " " * col + "^" + "~" * (width - 1))
    else:
        out.append(f"{d.severity}[{d.code}]: {printable(d.message)}")
    for c in d.context:
        out.append(f"     = {printable(c)}")
    for n in d.notes:
        out.append(f"     = note: {printable(n)}")
    if d.hint:
        out.append(f"     = hint: {printable(d.hint)}")
    return "\n".join(out)
