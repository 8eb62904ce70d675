"""``dsctl check`` and ``dsctl show``: diagnostics for files, and a file printed back in canonical form."""

from __future__ import annotations

from pathlib import Path

import click

from ..diagnostics import InputError, error
from .app import CONTEXT, EXIT_NO, State, guarded, main


@main.command(context_settings=CONTEXT)
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the diagnostics as JSON.")
@click.option("--shallow", is_flag=True, help="Only parse and resolve; do not evaluate the theories in their worlds.")
@click.option(
    "--max-worlds",
    type=click.IntRange(1),
    default=10_000,
    show_default=True,
    metavar="N",
    help="Evaluate the axioms in at most N worlds (the initial ones first, then breadth-first); "
    "when more are reachable, a warning says how far the check went.",
)
@click.pass_obj
@guarded
def check(state: State, files: tuple[Path, ...], as_json: bool, shallow: bool, max_worlds: int) -> None:
    """Parse and check FILES and every file they name; report every problem.

    Syntax errors say what was expected; unknown or misspelt names get the nearest known name;
    arities and sorts are checked; variables free on the right of an axiom but not on its left are
    warned about; fluent conditions outside Know/B in belief programs, mappings that miss or
    mistype a high-level symbol, and likelihood or oi axioms that define no unique value or
    likelihoods that do not sum to 1 in a world reachable from the initial ones (by any action of
    the theory with every outcome nature may choose, whatever the program; up to --max-worlds) are
    errors. Exit status 0 without errors, 1 with errors, 2 when a file cannot be
    read.
    """
    from ..lang.checks import check_paths
    from ..lang.files import not_a_file
    from ..output import jsonout
    from ..output.render.diagnostics import diagnostics, summary_line

    for f in files:
        plain = not_a_file(f)
        if plain is not None:
            raise InputError(error("E002", f"{f} {plain}"))
        if not f.exists():
            raise InputError(error("E002", f"no such file: {f}"))
    from ..output.progress import exploring

    with exploring(state.err, as_json, "checking", "worlds") as tick:
        loader, diags = check_paths(
            [str(f) for f in files], deep=not shallow, sources=state.sources, max_worlds=max_worlds, progress=tick
        )
    names = [loader.files[k].path for k in loader.order]
    if as_json:
        click.echo(jsonout.dumps(jsonout.diagnostics_json(diags, names)))
    else:
        out = state.out()
        diagnostics(out, diags, state.sources)
        line = summary_line(diags, len(names))
        if not diags:
            line += ": ok"
        out.print(line, style="bold red" if any(d.is_error for d in diags) else "bold")
    if any(d.is_error for d in diags):
        raise SystemExit(EXIT_NO)


# ---------------------------------------------------------------- show


@main.command(context_settings=CONTEXT)
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.pass_obj
@guarded
def show(state: State, file: Path) -> None:
    """Print FILE back in the paper's notation (Unicode), to hold the transcription against the paper.

    The output parses back to the same syntax tree; comments are not kept.
    """
    from ..lang.parse import parse_file
    from ..lang.printer import format_file
    from ..output.render.diagnostics import diagnostics

    res = parse_file(file, sources=state.sources)
    if res.tree is None:
        diagnostics(state.err(), res.diagnostics, state.sources)
        raise SystemExit(EXIT_NO)
    from ..diagnostics import printable

    click.echo(printable(format_file(res.tree), lines=True), nl=False)
