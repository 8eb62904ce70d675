"""``check-property`` in the terminal: each property with its value and, for a bounded one, its
verdict. The sentences are :mod:`dsctl.output.phrases`'."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...diagnostics import printable
from .. import phrases as say
from .lines import text

if TYPE_CHECKING:
    from ...analysis.properties import PropertyResult


def properties(
    console: Console, results: list[PropertyResult], program: str, bound_hit: str | None, mapping: str | None = None
) -> None:
    console.print(text(say.line(("properties of ", "strong"), printable(program))))
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column(overflow="fold")
    t.add_column()
    t.add_column()
    for r in results:
        t.add_row(Text(printable(r.property.text)), say.property_value(r), text(say.property_verdict(r)))
    console.print(t)
    for r in results:
        w = say.property_witness(r)
        if w is None:
            continue
        console.print(Text(printable(r.property.text), style="bold"))
        console.print(Text("  " + printable(w)))
        rep = say.property_replay(r, program, mapping)
        if rep is not None:
            console.print(Text("  " + printable(rep), style="dim"))
    if any(r.unexplored for r in results):
        note = say.PROPERTIES_NOTE_UNEXPLORED
        if bound_hit:
            note += f"; exploration stopped at {bound_hit}"
        console.print(note, style="dim", markup=False, highlight=False)
