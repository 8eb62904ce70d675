"""The sentences of :mod:`dsctl.output.phrases` as rich text: each part in its tone's style (the
plain text is the sentence itself, never read as markup)."""

from __future__ import annotations

from rich.text import Text

from ..phrases import Line

STYLES = {
    "": "",
    "strong": "bold",
    "good": "bold green",
    "warn": "bold yellow",
    "caution": "yellow",
    "bad": "bold red",
    "alert": "red",
    "dim": "dim",
    "noise": "magenta",
}


def text(x: Line, indent: str = "") -> Text:
    out = Text(indent)
    for part, tone in x.parts:
        out.append(part, style=STYLES[tone] or None)
    return out
