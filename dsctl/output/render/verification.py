"""A mapping's verification (``dsctl verify-mapping``): soundness and completeness, what was
explored, the abstraction error per action, and the violations with their witnesses."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...analysis.verify import Verification
from ...numbers import short
from .. import violations as words
from .diagnostics import diagnostics
from .worlds import trace_str


def verification(console: Console, v: Verification) -> None:
    def word(x: bool | None) -> Text:
        if x is None and v.errors:
            return Text("unknown (the exploration stopped at an error)", style="yellow")
        if x is None:
            return Text("no violation (bounded)", style="yellow")
        return Text("yes", style="bold green") if x else Text("no", style="bold red")

    console.print(Text.assemble(("verify-mapping ", "bold"), v.mapping))
    console.print(Text.assemble(("sound: ", "bold"), word(v.sound), ("   complete: ", "bold"), word(v.complete)))
    if v.threshold == 1:
        console.print("m-isomorphism by Know (θ = 1): every high-level atom known true or known false")
    else:
        th = short(v.threshold)
        console.print(
            f"θ-isomorphism, θ = {th}: each high-level atom believed (through m) to at least {th} to be as the "
            "high level says"
        )
    rep = (
        "support abstraction (exact: the refinements' conditions are Know-based)"
        if v.representation == "support"
        else "beliefs with weights"
    )
    console.print(
        f"explored {v.pairs} pair{'s' if v.pairs != 1 else ''} of high-level state and low-level belief, "
        f"{v.hl_actions} ground high-level action{'s' if v.hl_actions != 1 else ''}, {v.ll_states} low-level "
        f"states in their refinements; {rep}"
    )
    if v.errors:
        console.print("the exploration stopped: the theories break a rule of the semantics", style="bold red")
        diagnostics(console, v.errors, v.sources)
    elif v.bounded:
        margin = f"; the smallest belief margin above θ seen is {short(v.margin)}" if v.margin is not None else ""
        console.print(
            Text.assemble(
                ("bounded", "yellow"),
                f" ({', '.join(v.bounds or [v.bound_reason or ''])}): the verdict holds for the pairs explored, most likely first, to high-level "
                f"depth {v.depth} ({v.expanded} pairs expanded); {v.queued} pair{'s' if v.queued != 1 else ''} found "
                f"were not explored{margin}",
            )
        )
    elif v.margin is not None:
        console.print(f"the smallest belief margin above θ seen is {short(v.margin)}")
    if not v.errors:
        _action_errors(console, v)
    listed = v.all_violations if v.all_violations is not None else v.violations
    if not listed:
        return
    n = v.found
    groups = len(v.violations) + v.truncated
    head = f"{n} violation{'s' if n != 1 else ''}"
    if v.all_violations is None and n != groups:
        head += f", in {groups} group{'s' if groups != 1 else ''} by kind and high-level action (--all lists every one)"
    console.print(Text(head, style="bold red"))
    for k, x in enumerate(listed, 1):
        again = (
            f" (and {x.occurrences - 1} more of this kind and action; this witness is the shortest)"
            if x.occurrences > 1 and v.all_violations is None
            else ""
        )
        console.print(Text.assemble((f"[{k}] {x.kind}", "bold red"), ": ", words.message(x), (again, "dim")))
        for d in words.details(x):
            console.print(f"    {d}", markup=False)
        console.print(f"    high-level trace: ⟨{trace_str(x.hl_trace)}⟩")
        console.print(
            f"    low-level witness: ⟨{trace_str(x.ll_trace)}⟩"
            if x.ll_trace
            else "    low-level witness: ⟨⟩ (the initial belief)"
        )
        if x.ll_trace:
            replay = ", ".join(str(a) for a in x.ll_trace)
            console.print(
                Text(f"    replay: dsctl explain trace '{replay}' --map {v.mapping}", style="dim"), soft_wrap=True
            )
    if v.truncated and v.all_violations is None:
        console.print(f"… and {v.truncated} more group{'s' if v.truncated != 1 else ''} (see --all)", style="dim")


def _action_errors(console: Console, v: Verification) -> None:
    """The abstraction error per ground high-level action, as a small table."""
    if not v.action_errors:
        return
    if all(e.by_construction for e in v.action_errors):
        console.print("abstraction error: 0 for every action, by construction (θ = 1: what the agent knows is true)")
        return
    table = Table(box=None, padding=(0, 2, 0, 0), show_edge=False)
    table.add_column("action", style="bold")
    table.add_column("abstraction error", justify="right")
    table.add_column("introduced", justify="right")
    table.add_column("inherited", justify="right")
    cut = any(e.unexplored for e in v.action_errors)
    if cut:
        table.add_column("unexplored", justify="right")
    table.add_column("largest after the high-level trace")
    for e in v.action_errors:
        if e.error is None:
            table.add_row(e.action.pretty(), "—", "", "", *([""] if cut else []), e.note or "")
            continue
        val = short(e.error)
        if e.bounded:
            val = f"at least {val}"
        if e.by_construction:
            where = "0 by construction"
        elif e.error == 0:
            where = ""
        else:
            where = f"⟨{trace_str(e.hl_trace)}⟩"
        parts = [short(x) if x is not None else "" for x in (e.introduced, e.inherited)]
        if cut:
            parts.append(f"≤ {short(e.unexplored)}" if e.unexplored else "")
        table.add_row(e.action.pretty(), val, *parts, where)
    console.print(
        "abstraction error: the probability that the refinement ends where a mapped atom is in fact not as the "
        "high level says; introduced: from a true world that agreed with the high level before the action, "
        "inherited: from one that already disagreed"
    )
    console.print(table)
    if any(e.bounded for e in v.action_errors):
        more = "; at the pair shown it is at most that plus the unexplored probability" if cut else ""
        console.print(
            "at least: a refinement of the action was cut short (a bound or --epsilon), so the error is only a lower "
            f"bound{more}"
        )
