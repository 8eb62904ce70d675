"""``verify-mapping --repair`` on the terminal: the answer, the diff, the repaired mapping's
verdict, the work done, and what remains (with why)."""

from __future__ import annotations

from rich.console import Console
from rich.text import Text

from ...analysis.repair import Repair
from ...analysis.verify import Verification
from .. import phrases as say
from .. import repair as words
from .. import violations as vwords
from .lines import text


def repair(console: Console, r: Repair, name: str) -> None:
    console.print(Text.assemble(("verify-mapping --repair ", "bold"), r.mapping))
    console.print(_verdict("original: ", r.original))
    style = "bold green" if r.complete else "bold yellow" if r.bounded else "bold red"
    console.print(Text(words.headline(r), style=style))
    for e in words.edit_lines(r):
        console.print(Text("  " + _plain(e)))
    diff = r.diff(name)
    if diff:
        for ln in diff.splitlines():
            tone = "green" if ln.startswith("+") else "red" if ln.startswith("-") else None
            console.print(Text(_plain(ln), style=tone or ""), soft_wrap=True)
    if r.verification is not None:
        console.print(_verdict("repaired: ", r.verification))
    console.print(Text(words.work_line(r), style="dim"))
    if r.complete or r.bounded:
        return
    remaining = r.remaining()
    if remaining.violations:
        console.print(Text("violations that remain:", style="bold red"))
        for x in remaining.violations:
            console.print(Text(f"  {x.kind}: {vwords.message(x)}"))
    for w in words.reasons(r):
        console.print(Text("why: " + w))


def _verdict(head: str, v: Verification) -> Text:
    out = Text(head, style="bold")
    out.append_text(text(say.verification_verdict(v)))
    return out


def _plain(s: str) -> str:
    """A line of the diff with any control character written as an escape, never sent as is."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in s)
