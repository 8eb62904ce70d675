"""A mapping's verification (``dsctl verify-mapping``): soundness and completeness, what was
explored, the abstraction error per action, and the violations with their witnesses."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...analysis.verify import Verification
from .. import phrases as say
from .. import violations as words
from .diagnostics import diagnostics
from .lines import text


def verification(console: Console, v: Verification) -> None:
    console.print(text(say.verification_title(v)))
    console.print(text(say.verification_verdict(v)))
    console.print(say.threshold_line(v))
    console.print(say.explored_line(v))
    if v.errors:
        console.print(say.ERRORS_LINE, style="bold red")
        diagnostics(console, v.errors, v.sources)
    bound = say.bound_line(v)
    if bound is not None:
        console.print(text(bound))
    _action_errors(console, v)
    head = say.violations_head(v)
    if head is None:
        return
    console.print(Text(head, style="bold red"))
    listed = v.all_violations if v.all_violations is not None else v.violations
    for k, x in enumerate(listed, 1):
        console.print(
            Text.assemble(
                (say.violation_title(k, x), "bold red"), ": ", words.message(x), (say.violation_again(v, x), "dim")
            )
        )
        for d in say.violation_lines(v, x):
            console.print(f"    {d}", markup=False)
        again = say.replay(v, x)
        if again is not None:
            console.print(Text(f"    {again}", style="dim"), soft_wrap=True)
    more = say.truncated_line(v)
    if more is not None:
        console.print(more, style="dim")


def _action_errors(console: Console, v: Verification) -> None:
    """The abstraction error per ground high-level action, as a small table."""
    head = say.error_head(v)
    if head is None:
        return
    console.print(head)
    if head == say.ERROR_BY_CONSTRUCTION:
        return
    table = Table(box=None, padding=(0, 2, 0, 0), show_edge=False)
    columns = say.error_columns(v.action_errors)
    for k, name in enumerate(columns):
        last = k == len(columns) - 1
        table.add_column(name, style="bold" if k == 0 else None, justify="left" if k == 0 or last else "right")
    for row in say.error_rows(v.action_errors):
        table.add_row(*row)
    console.print(table)
    note = say.error_note(v.action_errors)
    if note is not None:
        console.print(note)
