"""``dsctl abstract``: derive the high-level theory from a mapping's low-level theory (issue 22, item 2)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, NoReturn

import click

from ..diagnostics import DsctlError, InputError
from .app import CONTEXT, State, _write, check_outputs, force_option, guarded, main, output_file_option
from .verify import _threshold, exploration_options


@main.command("abstract", context_settings=CONTEXT)
@click.argument("mapping", type=click.Path(dir_okay=False, path_type=Path))
@output_file_option(
    "-o", "out", "Write the derived theory to FILE (without it, or with -o -, the theory goes to stdout)."
)
@click.option(
    "--threshold",
    "-t",
    default="1",
    show_default=True,
    callback=_threshold,
    metavar="θ",
    help="Read a high-level atom as true where B(m(atom)) ≥ θ, as false where B(¬m(atom)) ≥ θ; "
    "θ in (1/2, 1]; 1 is Know (decided from the possible worlds).",
)
@exploration_options(
    "With beliefs with weights, each refinement is explored most probable state first and stops once "
    "the probability of the runs not followed is proven below this."
)
@click.option(
    "--free-vars",
    type=click.Choice(["forall", "exists"]),
    default="forall",
    show_default=True,
    help="How axioms read variables free on the right only (see explain trace --help).",
)
@click.option("--no-verify", is_flag=True, help="Do not verify the mapping with the derived theory.")
@click.option("--json", "as_json", is_flag=True, help="Print the derivation, the comparison and the theory as JSON.")
@force_option
@click.pass_obj
@guarded
def abstract_cmd(
    state: State,
    mapping: Path,
    out: Path | None,
    threshold: Any,
    exact: bool,
    max_pairs: int | None,
    max_depth: int | None,
    max_states: int,
    max_total_states: int | None,
    epsilon: float,
    free_vars: str,
    no_verify: bool,
    as_json: bool,
    force: bool = False,
) -> None:
    """Derive the high-level theory of MAPPING from its low-level theory.

    Of the high-level theory the mapping names only the declarations (sorts, fluents, actions) are
    read; it may have no axioms at all. The initial high-level state is read off the initial
    low-level belief through the mapping (each ground atom known true or known false; with
    --threshold θ < 1, believed to at least θ either way; an atom that is neither is reported as
    undetermined). Then, from every pair of high-level state and low-level belief reached, the
    refinement m(A) of every ground high-level action A is run from every world the agent considers
    possible: Poss(A) holds where some run terminates, and the effect of A is the high-level state
    its ends read as. Where the ends do not agree, or m(A) does not terminate with probability 1,
    the report says so with the outcome probabilities (a deterministic theory cannot say it; the
    most likely outcome is written). The theory is written in the paper's notation (to -o FILE, else
    to stdout, the report then on stderr), checked, compared with the written high-level theory
    (the same reachable states and transitions, or the differences), and the mapping is verified
    with the derived theory in its place.

    \b
    Examples:
      dsctl abstract domains/robot/goto.map -o goto-derived.bat
      dsctl abstract domains/gripper/pick.map --threshold 0.95 --json

    Exit status: 0 derived exactly, the same behaviour as the written theory, and the mapping sound
    and complete with it; 1 the derived theory differs from the written one, or the mapping is not
    sound and complete with it; 2 for usage and input errors; 3 derived within a bound only (not
    proved), with no difference found.
    """
    from ..analysis.abstract import abstract, load
    from ..output import jsonout
    from ..output.abstraction import abstraction_json, report_lines

    if out is not None and str(out) == "-":
        out = None  # standard output, as without -o
    try:
        src = load(mapping, free_vars, state.sources)
        check_outputs(state, force, {"-o": out}, (mapping, src.high_path))
        ab = abstract(
            mapping,
            exact=exact,
            threshold=threshold,
            max_pairs=max_pairs,
            max_depth=max_depth,
            max_states=max_states,
            max_total_states=max_total_states,
            epsilon=epsilon,
            free_vars=free_vars,
            verify=not no_verify,
            sources=state.sources,
            out_path=str(out) if out is not None else None,
            loaded=src,
        )
    except DsctlError as exc:
        _input_error(mapping, exc, as_json)
    if out is not None and not ab.check_errors:
        _write(state, out, ab.text, "the derived theory")
    if as_json:
        click.echo(jsonout.dumps(abstraction_json(ab)))
    else:
        report = state.out() if out is not None else state.err()
        if out is None and not ab.check_errors:
            click.echo(ab.text, nl=False)
        for line in report_lines(ab):
            report.print(line, markup=False, highlight=False)
        if ab.check_errors:
            from ..diagnostics import format_diagnostic

            for d in ab.check_errors:
                report.print(format_diagnostic(d, sources=state.sources), markup=False, highlight=False)
    if ab.check_errors:
        raise SystemExit(70)
    v = ab.verification
    differs = ab.comparison is not None and not ab.comparison.equivalent
    if differs or (v is not None and (v.sound is False or v.complete is False)):
        raise SystemExit(1)
    if ab.bounds or (v is not None and not v.ok):
        raise SystemExit(3)


def _input_error(mapping: Path, exc: DsctlError, as_json: bool) -> NoReturn:
    from ..output import jsonout
    from ..output.jsonout.verification import verification_input_error_json

    if as_json:
        click.echo(jsonout.dumps(verification_input_error_json(str(mapping), exc.diagnostics)))
        raise SystemExit(2) from None
    raise InputError(exc.diagnostics) from None
