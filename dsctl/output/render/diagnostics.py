"""Diagnostics for a person: one line each with the severity coloured, and the summary line of
``dsctl check``."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from rich.console import Console
from rich.text import Text

from ...diagnostics import Diagnostic, format_diagnostic
from ...sources import SourceMap

SEVERITY_STYLE = {"error": "bold red", "warning": "yellow", "note": "cyan"}


def diagnostics(console: Console, diags: Iterable[Diagnostic], sources: SourceMap | None = None) -> None:
    for d in diags:
        text = format_diagnostic(d, sources=sources)
        first, _, rest = text.partition("\n")
        line = Text(first)
        tag = f"{d.severity}[{d.code}]"
        i = first.find(tag)
        if i >= 0:
            line.stylize(SEVERITY_STYLE.get(d.severity, ""), i, i + len(tag))
        console.print(line, soft_wrap=True)  # one diagnostic line stays one line, for tools that read it
        if rest:
            console.print(Text(rest), soft_wrap=True)


def summary_line(diags: Sequence[Diagnostic], files: int) -> str:
    e = sum(1 for d in diags if d.severity == "error")
    w = sum(1 for d in diags if d.severity == "warning")
    parts = [f"{files} file{'s' if files != 1 else ''} checked"]
    parts.append(f"{e} error{'s' if e != 1 else ''}")
    parts.append(f"{w} warning{'s' if w != 1 else ''}")
    return ", ".join(parts)
