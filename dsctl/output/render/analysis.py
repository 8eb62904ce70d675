"""The exact analysis (``run --enumerate``): termination, stuck and diverged probabilities,
expected actions, bounds when exploration stopped, queries, run lengths and the likely traces."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...numbers import short, zero_of
from .layout import distribution_chart
from .worlds import trace_str

if TYPE_CHECKING:
    from ...analysis.statistics import Analysis


def _value(v: object) -> str:
    from ...analysis.statistics import Interval

    if isinstance(v, Interval):
        if v.min == v.max:
            return f"{short(v.min)}  (the same for every strategy)"
        return f"min {short(v.min)}, max {short(v.max)}  (over the agent's choices)"
    if v is None:
        return "∞ (some runs never end)"
    return short(v)  # type: ignore[arg-type]


def between(lo: object, hi: object) -> str:
    """A value proven to lie in [lo, hi]: both ends, or one number and the width when they look alike."""
    a, b = short(lo), short(hi)  # type: ignore[arg-type]
    if a == b:
        return f"{a}  (proven to within {short(hi - lo)})" if hi != lo else a  # type: ignore[operator]
    return f"at least {a}, at most {b}"


def analysis(console: Console, an: Analysis, program: str) -> None:
    from ...analysis.statistics import Interval, bounds

    rep = (
        f"support abstraction ({an.representation_reason})"
        if an.representation == "support"
        else f"beliefs with their weights ({an.representation_reason})"
    )
    console.print(Text.assemble(("exact analysis of ", "bold"), program))
    console.print(f"representation: {rep}")
    console.print(
        f"states: {an.states}, transitions: {an.transitions}; numbers "
        f"{'exact (rationals)' if an.exact else 'in floating point'}"
    )
    if an.interrupted == "analysis":
        console.print(
            Text.assemble(
                ("partial result (interrupted during the analysis):", "bold yellow"),
                " the chain was explored in full and the values below are computed; what is named "
                "in the note below was not",
            )
        )
    elif an.partial:
        console.print(
            Text.assemble(
                ("partial result (interrupted):", "bold yellow"),
                " the numbers below cover the runs explored so far; "
                f"probability of reaching unexplored states: {_value(an.unexplored)}",
            )
        )
    elif an.epsilon is not None:
        console.print(
            f"stopped at --epsilon {an.epsilon:g}: the runs not followed to their end have probability "
            f"{_value(an.unexplored)}; each value below is proven to lie in the interval shown"
        )
    elif an.bound_hit:
        console.print(
            Text.assemble(
                (f"bound hit ({an.bound_hit}):", "yellow"),
                " the numbers below cover only the runs within it; "
                f"probability of reaching unexplored states: {_value(an.unexplored)}",
            )
        )
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column(style="bold")
    t.add_column()
    if an.bound_hit:
        # the unexplored runs may still end either way: each value lies between what the explored part
        # gives and that plus the probability of reaching the unexplored part
        for label, v in (("termination probability", an.termination), ("stuck probability", an.stuck)):
            lo, hi = bounds(v, an.unexplored)
            t.add_row(
                label,
                between(lo, hi) + ("  (over the agent's choices)" if isinstance(v, Interval) else ""),
            )
    else:
        t.add_row("termination probability", _value(an.termination))
        t.add_row("stuck probability", _value(an.stuck))
    t.add_row("diverged probability", _value(an.diverged) + ("  (runs that never end)" if an.diverged else ""))
    ex = an.expected_actions
    if an.bound_hit and ex is None:
        low = an.expected_at_least
        t.add_row(
            "expected number of actions",
            f"at least {_value(low)}  (the unexplored runs, probability {_value(an.unexplored)}, add more)"
            if low is not None
            else _value(None),
        )
    else:
        t.add_row("expected number of actions", _value(ex))
    if an.misread is not None:
        m = an.misread
        t.add_row("misread probability", between(m.probability, m.at_most) if an.bound_hit else _value(m.probability))
    console.print(t)
    if an.misread is not None:
        console.print(
            "note: misread = z_h reads a mapped atom otherwise than the true world at the end of some high-level step",
            style="dim",
        )
    if an.queries:
        console.print(Text("queries (probability that a run terminates with the formula true)", style="bold"))
        q = Table(box=None, show_header=False, pad_edge=False)
        q.add_column(overflow="fold")
        q.add_column()
        for r in an.queries:
            where = "in the true world" if r.about == "world" else "in the final belief"
            if an.bound_hit:
                lo, _ = bounds(r.probability, zero_of(an.exact))
                val = between(lo, r.at_most)
                if isinstance(r.probability, Interval):
                    val += "  (over the agent's choices)"
            else:
                val = _value(r.probability)
            q.add_row(Text(r.text), f"{val}  ({where})")
        console.print(q)
    for note in an.notes:
        console.print(f"note: {note}", style="dim")
    if an.strategy_note:
        console.print(f"note: {an.strategy_note}", style="dim")
    if an.length_distribution or an.interrupted != "analysis":  # not computed when interrupted before it
        console.print(Text("run length (number of actions)", style="bold"))
        distribution_chart(console, an.length_distribution, an.length_tail)
    if an.hl_traces:
        console.print(Text("high-level traces", style="bold"))
        t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
        t.add_column("probability", justify="right")
        t.add_column("ends", justify="left")
        t.add_column("z_h", overflow="fold")
        for tr, p, how in an.hl_traces[:10]:
            t.add_row(short(p), how, "⟨" + trace_str(tr) + "⟩")
        console.print(t)
    if an.hl_stats:
        console.print(Text("low-level actions per high-level action", style="bold"))
        for h in an.hl_stats:
            console.print(
                f"  {h.action}: runs {short(h.executions)} time(s) per run, "
                f"{short(h.expected_actions)} low-level actions on average"
            )
            distribution_chart(console, h.distribution, h.tail, max_rows=8)
    if not an.traces:
        return
    console.print(
        Text(f"most likely traces (of {len(an.traces)} shown, together {short(an.trace_mass)})", style="bold")
    )
    t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    t.add_column("probability", justify="right")
    t.add_column("length", justify="right")
    t.add_column("trace", overflow="fold")
    for tp in an.traces:
        status = "" if tp.status == "terminated" else f" [{tp.status}]"
        cell = Text("⟨" + trace_str(tp.trace, pretty=False) + "⟩")
        if status:
            cell.append(status, style="red" if tp.status == "stuck" else "yellow")
        t.add_row(short(tp.probability), str(len(tp.trace)), cell)
    console.print(t)


def interrupted_before_values(console: Console, program: str, states: int, transitions: int) -> None:
    """Ctrl-C in the analysis before its first probability: what the exploration found, and that
    no value was computed."""
    console.print(Text.assemble(("exact analysis of ", "bold"), program))
    console.print(f"states: {states}, transitions: {transitions}")
    console.print(
        Text.assemble(
            ("partial result (interrupted during the analysis):", "bold yellow"),
            " the chain was explored in full, but no probability was computed",
        )
    )
