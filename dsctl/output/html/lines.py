"""The sentences of :mod:`dsctl.output.phrases` as HTML: each part escaped, the emphasised ones
in an element of their tone (no style of their own: the page's style sheet draws them)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from ..phrases import Line
from .page import esc

_OPEN = {
    "": ("", ""),
    "strong": ("<b>", "</b>"),
    "good": ('<b class="word">', "</b>"),
    "warn": ('<b class="word">', "</b>"),
    "bad": ('<b class="word">', "</b>"),
    "caution": ('<span class="note">', "</span>"),
    "alert": ('<span class="note">', "</span>"),
    "dim": ('<span class="dim">', "</span>"),
    "noise": ("", ""),
}


def inline(x: Line | str) -> str:
    """A sentence as HTML text (a plain string is escaped)."""
    if isinstance(x, str):
        return esc(x)
    out = []
    for part, tone in x.parts:
        a, b = _OPEN[tone]
        out.append(f"{a}{esc(part)}{b}")
    return "".join(out)


def para(x: Line | str, cls: str = "", id: str = "") -> str:
    attrs = (f' class="{esc(cls)}"' if cls else "") + (f' id="{esc(id)}"' if id else "")
    return f"<p{attrs}>{inline(x)}</p>"


def items(xs: Iterable[Line | str]) -> str:
    """Sentences as a bulleted list ('' when there are none)."""
    xs = list(xs)
    if not xs:
        return ""
    return "<ul>" + "".join(f"<li>{inline(x)}</li>" for x in xs) + "</ul>"


def table(
    rows: Iterable[Sequence[str]],
    id: str = "",
    header: Sequence[str] = (),
    num: Sequence[int] = (),
    mono: Sequence[int] = (),
) -> str:
    """Rows of cells (plain text, escaped) as a table; the columns in ``num`` right-aligned, those in
    ``mono`` (traces) in a fixed-width font, the first column of a table without header as row
    headings."""
    out = [f'<table id="{esc(id)}">' if id else "<table>"]
    if header:
        out.append("<tr>" + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>")
    for row in rows:
        cells = []
        for k, c in enumerate(row):
            if k == 0 and not header:
                cells.append(f"<th>{esc(c)}</th>")
            elif k in num:
                cells.append(f'<td class="num">{esc(c)}</td>')
            elif k in mono:
                cells.append(f'<td class="trace">{esc(c)}</td>')
            else:
                cells.append(f"<td>{esc(c)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "".join(out)
