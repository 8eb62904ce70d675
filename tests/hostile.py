"""A corpus of hostile text: what a file, a path or an argument may hold to act on a terminal
(escape sequences, a title, a hyperlink, bells, right-to-left overrides, 8-bit controls) or on a
console library (rich markup). Shared by test_hardening.py and test_fuzz.py."""

from __future__ import annotations

import re

HOSTILE = [
    "\x1b[2J\x1b[H",  # clear the screen, cursor home
    "\x1b]0;pwned\x07",  # window title
    "\x1b]8;;http://example.com\x1b\\link\x1b]8;;\x1b\\",  # hyperlink
    "\u202eevil\u202c",  # right-to-left override
    "\x9b31m",  # an 8-bit control sequence introducer
    "\x07\x08\r\x0b\x0c\x7f",  # bell, backspace, carriage return, vertical tab, form feed, delete
    "\u200b\u2066\ufeff",  # zero-width space, isolate, byte order mark
    "[bold red]styled[/]",  # rich markup
    "x[bold red]y",  # the opening of a style
    "a[/]b",  # a closing tag without an opening one (a MarkupError when read as markup)
]

# What may reach a terminal from dsctl: SGR colour codes it wrote itself (with --color) and nothing
# else a terminal acts on.
_SGR = re.compile(r"\x1b\[[0-9;]*m")
_ACTIVE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200b-\u200f\u2028-\u202e\u2066-\u2069\ufeff]")


def assert_inert(output: str, *, colour: bool = False) -> None:
    """No character of ``output`` acts on a terminal (beyond dsctl's own colours when ``colour``)."""
    text = _SGR.sub("", output) if colour else output
    m = _ACTIVE.search(text)
    assert m is None, (
        f"{m.group()!r} reaches the terminal at {m.start()}: {text[max(0, m.start() - 60) : m.start() + 20]!r}"
    )
