"""``dsctl run --online``'s text: what performs the actions, a line per action as the executor answers
it (the belief after it, the high-level actions begun and ended), then how the run ended. What came
from the executor or the command line is shown by ``shown`` (the online loop's escaping of control
characters), never as markup."""

from __future__ import annotations

from collections.abc import Callable

from rich.console import Console

from ..jsonout.online import OnlineRun, OnlineStep
from .worlds import belief_inline


def online_head(out: Console, program: str, executor: str, shown: Callable[[str], str]) -> None:
    out.print(f"online run of {program}, actions performed by: {shown(executor)}", markup=False)


def online_step(out: Console, st: OnlineStep) -> None:
    for ev in st.events:
        out.print(f"   z_h: {ev}", markup=False, style="bold")
    out.print(f"{st.index:4}  {st.action.pretty():16}  {belief_inline(st.belief, 4)}", markup=False)


def online_end(out: Console, r: OnlineRun, refined: bool, shown: Callable[[str], str]) -> None:
    n = len(r.steps)
    style = "bold green" if r.status == "terminated" else "bold red"
    out.print(f"{r.status} after {n} action{'s' if n != 1 else ''}", style=style, markup=False)
    if r.reason:
        out.print(f"  {shown(r.reason)}", markup=False)
    if refined:
        out.print("z_h = ⟨" + ", ".join(a.pretty() for a in r.hl_trace) + "⟩", markup=False)
