"""``dsctl monitor``'s text: a line per action as it is checked (the belief, what the program would do
next; the reason when it is impossible), then the verdict."""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Console
from rich.text import Text

from ...analysis.misread import RunMisread
from ...analysis.monitor import MonitorEnd, MonitorStep
from .. import explain_text as say
from .worlds import belief_inline

_STATUS_STYLE = {"complete": "bold green", "incomplete": "bold yellow", "impossible": "bold red"}


def monitor_step(out: Console, st: MonitorStep) -> None:
    for ev in st.hl_events:
        out.print(f"      z_h: {ev}", markup=False, style="bold")
    misreads(out, st.misreads)
    if st.failure is not None:
        f = st.failure
        out.print(Text.assemble((f"{st.index:4}  {st.action.pretty()}  impossible: ", "bold red"), say.reason(f)))
        for d in say.details(f):
            out.print(f"        because {d}" if say.because(f) else f"        {d}", markup=False)
        return
    assert st.belief is not None  # a step that did not fail has the belief after it
    hl = f"[{st.hl_action}]" if st.hl_action else ""
    out.print(
        f"{st.index:4}  {st.action.pretty():14} {hl:14} {belief_inline(st.belief, 4)}"
        f"   next: {', '.join(say.alternatives(st.next_steps)) or 'nothing'}",
        markup=False,
    )
    if st.unexplained is not None:
        out.print(f"        unexplained: {say.unexplained(st.unexplained)}", markup=False, style="yellow")


def monitor_end(out: Console, end: MonitorEnd) -> None:
    for ev in end.hl_events:
        out.print(f"      z_h: {ev}", markup=False)
    misreads(out, end.misreads)
    n = end.steps
    out.print(f"{end.status} after {n} action{'s' if n != 1 else ''}", style=_STATUS_STYLE[end.status], markup=False)
    if end.next_steps:
        out.print(f"  next it would: {', '.join(say.alternatives(end.next_steps))}", markup=False)


def misreads(out: Console, ms: Sequence[RunMisread]) -> None:
    for m in ms:
        out.print(f"      misread: {m.describe()}", markup=False, style="bold red")
