"""The exact analysis (``run --enumerate``): termination, stuck and diverged probabilities,
expected actions, bounds when exploration stopped, queries, run lengths and the likely traces.
The sentences are :mod:`dsctl.output.phrases`'."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from ...numbers import short
from .. import phrases as say
from .layout import distribution_chart
from .lines import text
from .worlds import trace_str

if TYPE_CHECKING:
    from ...analysis.statistics import Analysis


def analysis(console: Console, an: Analysis, program: str) -> None:
    console.print(text(say.analysis_title(program)))
    for x in say.analysis_head(an):
        console.print(text(x))
    t = Table(box=None, show_header=False, pad_edge=False)
    t.add_column(style="bold")
    t.add_column()
    for label, v in say.analysis_rows(an):
        t.add_row(label, v)
    console.print(t)
    if an.misread is not None:
        console.print(say.MISREAD_NOTE, style="dim")
    if an.queries:
        console.print(Text(say.QUERIES_TITLE, style="bold"))
        q = Table(box=None, show_header=False, pad_edge=False)
        q.add_column(overflow="fold")
        q.add_column()
        for query, v in say.query_rows(an):
            q.add_row(Text(query), v)
        console.print(q)
    for note in say.analysis_notes(an):
        console.print(note, style="dim")
    if an.length_distribution or an.interrupted != "analysis":  # not computed when interrupted before it
        console.print(Text("run length (number of actions)", style="bold"))
        distribution_chart(console, an.length_distribution, an.length_tail)
    if an.hl_traces:
        console.print(Text("high-level traces", style="bold"))
        t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
        t.add_column("probability", justify="right")
        t.add_column("ends", justify="left")
        t.add_column("z_h", overflow="fold")
        for row in say.hl_trace_rows(an):
            t.add_row(*row)
        console.print(t)
    if an.hl_stats:
        console.print(Text("low-level actions per high-level action", style="bold"))
        for h, words in zip(an.hl_stats, say.hl_stat_lines(an)):
            console.print(words)
            distribution_chart(console, h.distribution, h.tail, max_rows=8)
    if not an.traces:
        return
    console.print(Text(say.traces_title(an), style="bold"))
    t = Table(box=None, show_header=True, header_style="bold", pad_edge=False)
    t.add_column("probability", justify="right")
    t.add_column("length", justify="right")
    t.add_column("trace", overflow="fold")
    for tp in an.traces:
        status = say.trace_status(tp.status)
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
