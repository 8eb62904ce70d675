"""``dsctl export``: the Markov chain of a program in a model checker's format (Storm's DRN and others)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ..diagnostics import InputError, error
from .app import CONTEXT, DEFAULT_EPSILON, State, _load_program, _write, check_outputs, force_option, guarded, main


@main.command(context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["prism", "drn", "dot"]),
    required=True,
    help="PRISM language, Storm's explicit DRN format, or a Graphviz graph.",
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write to this file (default, or -: standard output); never one of the input files, and an "
    "existing file only with --force.",
)
@force_option
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Refine a high-level program through this mapping (if it does not name one).",
)
@click.option("--exact", is_flag=True, help="Write probabilities as exact fractions.")
@click.option("--representation", type=click.Choice(["auto", "support", "beliefs"]), default="auto", show_default=True)
@click.option(
    "--max-states",
    type=click.IntRange(1),
    default=200_000,
    show_default=True,
    help='Bound on the states explored; states beyond it are labelled "unexplored".',
)
@click.option(
    "--epsilon",
    type=click.FloatRange(min=0, min_open=True, max=1),
    default=DEFAULT_EPSILON,
    show_default=True,
    help="Stop exploring once the probability of the runs not followed to their end is proven below this "
    '(as run --enumerate); the states left are labelled "unexplored". A chain that closes is written whole.',
)
@click.option(
    "--stream",
    is_flag=True,
    help="DRN only: write each state as it is explored, never keeping the chain (for chains too big to "
    "analyse in Python); adds labels for the true atoms and the program's conditions.",
)
@click.pass_obj
@guarded
def export(
    state: State,
    program: Path,
    fmt: str,
    output: Path | None,
    mapping: Path | None,
    exact: bool,
    representation: str,
    max_states: int,
    stream: bool,
    force: bool = False,
    epsilon: float = DEFAULT_EPSILON,
) -> None:
    """Write PROGRAM's Markov chain (a decision process if it has choices) for Storm or PRISM, or as a
    Graphviz graph.

    Labels: "terminated", "stuck", "diverged" (loops for ever without acting) and "unexplored" (when
    --epsilon or --max-states cuts the exploration); the reward structure "actions" counts actions. For example, with Storm:
    storm --prism robot.prism --prop 'P=? [F "terminated"]'  (Pmin=? / Pmax=? for a program with choices).
    A run that terminates ends in a terminated state of its final world, labelled with the world's true
    atoms (Loc(3) as Loc_3; state 1 when none is true), so outcomes can be asked: P=? [F "terminated" & "Loc_6"].

    With --stream (DRN, programs without choices), the states are written while exploring and each
    state is also labelled with the true atoms of its true world (Loc(3) as Loc_3, Loc(-1) as Loc_m1)
    and with cond1, cond2, ... for the program's conditions that the belief satisfies (the file's
    header says which is which): storm --explicit-drn robot.drn --prop 'P=? [F "Loc_0"]'.
    """
    from ..analysis.chain import explore
    from ..output.export import export as do_export
    from ..semantics.engine import Engine

    if stream and fmt != "drn":
        raise InputError(error("E010", "--stream writes Storm's DRN format: use it with --format drn"))
    if output is not None and str(output) == "-":
        output = None  # standard output, as without -o
    prog, _ = _load_program(state, program, mapping)
    check_outputs(state, force, {"-o": output}, (program, mapping))
    engine = Engine(prog, exact=exact, representation=representation)
    from ..output.progress import build_initial

    engine.model.bound_initial(max_states, "--max-states")  # (every initial world is a state)
    build_initial(state.err, False, engine.model)
    if stream:
        res = _export_stream(state, engine, output, max_states, epsilon)
        _say_bounded(state, res.epsilon, res.bound_hit, res.frontier)
        return
    from ..analysis.frontier import BreadthFirst
    from ..output.progress import exploring

    with exploring(state.err, False) as tick:
        # breadth-first, so that a chain that closes is numbered as always; ε-bounded where it never does
        chain = explore(engine, max_states=max_states, progress=tick, order=BreadthFirst(epsilon))
    text = do_export(chain, fmt)
    _say_bounded(state, chain.epsilon, chain.bound_hit, len(chain.frontier))
    if output is None:
        click.echo(text, nl=not text.endswith("\n"))
    else:
        _write(state, output, text, f"the chain ({chain.n_states} states, {chain.n_transitions} transitions)")


def _say_bounded(state: State, epsilon: float | None, bound: str | None, unexplored: int) -> None:
    """One line on standard error when the chain written is not the whole chain (exit status 0)."""
    if epsilon is not None:
        state.err().print(
            f"note: the chain is cut at --epsilon {epsilon:g}: the runs reaching its {unexplored} states labelled "
            f'"unexplored" have probability below {epsilon:g}',
            markup=False,
        )
    elif bound is not None:
        state.err().print(
            f'note: the chain is cut at {bound}: {unexplored} states are labelled "unexplored"', markup=False
        )


def _export_stream(state: State, engine: Any, output: Path | None, max_states: int, epsilon: float) -> Any:
    import sys

    from ..output.progress import exploring
    from ..output.stream import stream_drn
    from ..output.writing import open_atomic

    with exploring(state.err, output is None) as tick:
        if output is None:
            res = stream_drn(engine, sys.stdout, max_states=max_states, progress=tick, epsilon=epsilon)
            sys.stdout.flush()
            return res
        # written as explored, into a temporary file renamed at the end: no half-written model
        try:
            with open_atomic(output) as f:
                res = stream_drn(engine, f, max_states=max_states, progress=tick, epsilon=epsilon)
        except OSError as exc:
            raise InputError(error("E007", f"cannot write {output}: {exc.strerror or exc}")) from None
    state.err().print(
        f"wrote the chain ({res.program_states} states, {res.transitions} transitions) to {output}",
        markup=False,
        highlight=False,
    )
    return res
