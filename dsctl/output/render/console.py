"""The consoles dsctl prints through: text from input is never read as markup nor reaches the
terminal as control codes; files and pipes get 100 columns and no trailing spaces."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from rich.console import Console
from rich.segment import Segment
from rich.text import Text

from ...diagnostics import printable


class SafeConsole(Console):
    """A console for text that came from input: strings are never read as markup (style with Text
    or ``style=``), and every character a terminal would act on is shown as an escape (\\x1b), in
    strings and in Text alike."""

    def on_broken_pipe(self) -> None:
        """The reader of a pipe went away (``dsctl ... | head``): stop quietly, as for JSON output."""
        from ...start import reader_gone

        reader_gone()

    def render_str(self, text: str, **kw: Any) -> Text:
        kw["markup"] = False
        return super().render_str(printable(text, lines=True), **kw)

    def render(self, renderable: Any, options: Any = None) -> Iterable[Segment]:
        for seg in super().render(renderable, options):
            if seg.control is None and not seg.text.isprintable() and seg.text != "\n":
                yield Segment(printable(seg.text, lines=True), seg.style, seg.control)
            else:
                yield seg


class _StripTrailing:
    """A text stream that drops the spaces at the end of each line written through it: tables pad
    their cells, and a file or pipe should not keep that padding."""

    def __init__(self, stream: Any):
        self.stream = stream
        self.partial = ""

    def write(self, s: str) -> int:
        text = self.partial + s
        *lines, self.partial = text.split("\n")
        if lines:
            self.stream.write("".join(line.rstrip(" ") + "\n" for line in lines))
        return len(s)

    def flush(self) -> None:
        if self.partial:
            self.stream.write(self.partial)
            self.partial = ""
        self.stream.flush()

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        return int(self.stream.fileno())

    @property
    def encoding(self) -> str:
        return str(getattr(self.stream, "encoding", "utf-8"))


MIN_COLUMNS, MAX_COLUMNS = 40, 400


def columns(value: str | None) -> int | None:
    """The width COLUMNS asks for, kept to 40-400 columns; None when it is unset, empty, not a
    number or 0 (then the terminal's width, or 100 on a file or pipe). Given to the console
    explicitly, since the console library reads COLUMNS itself: 0 made every line empty, so that
    commands printed nothing, and a huge width an internal error (issue 18, item 7)."""
    text = (value or "").strip()
    if not text.isascii() or not text.isdigit() or not text.lstrip("0"):
        return None
    digits = text.lstrip("0")
    return MAX_COLUMNS if len(digits) > 3 else min(MAX_COLUMNS, max(MIN_COLUMNS, int(digits)))


def make_console(color: bool | None, width: int | None, stderr: bool = False) -> Console:
    """A console for stdout (or stderr). Colour follows --color/--no-color, then NO_COLOR (any
    value but empty turns colour off), then whether the stream is a terminal. On a file or pipe,
    lines are not wrapped and keep no trailing spaces; tables are laid out for 100 columns."""
    import os
    import sys

    stream = sys.stderr if stderr else sys.stdout
    tty = stream.isatty()
    if color is None and os.environ.get("NO_COLOR"):
        color = False
    if width is None:
        width = columns(os.environ.get("COLUMNS"))
    if width is None and not tty:
        width = 100  # files and pipes get 100 columns, the width the output is laid out for
    return SafeConsole(
        file=stream if tty or color else _StripTrailing(stream),  # type: ignore[arg-type]
        stderr=stderr,
        no_color=color is False,
        force_terminal=True if color else None,
        color_system="auto" if color is not False else None,
        width=width,
        highlight=False,
        emoji=False,  # ":smile:" in a file name or a comment is shown as written
        soft_wrap=not tty,
    )
