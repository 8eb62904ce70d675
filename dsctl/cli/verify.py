"""``dsctl verify-mapping``: check that a refinement mapping makes the high level an abstraction of the low."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import click

from ..diagnostics import DsctlError, InputError
from ..output.views import View, verification_view
from .app import (
    CONTEXT,
    DEFAULT_EPSILON,
    Outputs,
    State,
    check_outputs,
    emit,
    force_option,
    guarded,
    main,
    output_file_option,
)

if TYPE_CHECKING:
    from ..analysis.verify import Verification


def _threshold(ctx: click.Context, param: click.Parameter, value: str) -> Any:
    """θ as an exact number in (1/2, 1]: a decimal (0.95) or a fraction (19/20)."""
    import re

    from ..numbers import HALF, rational_of_text

    text = value.strip()
    # digits only (no exponent: '1e-999999999' would take for ever to make exact)
    if len(text) > 60 or not re.fullmatch(r"(\d+\.?\d*|\.\d+)(/\d+)?", text):
        raise click.BadParameter(f"{value[:60]!r} is not a number (write 0.95 or 19/20)")
    try:
        th = rational_of_text(text)
    except (ValueError, ZeroDivisionError):
        raise click.BadParameter(f"{value[:60]!r} is not a number (write 0.95 or 19/20)") from None
    if not HALF < th <= 1:
        raise click.BadParameter(f"{value} is not in (1/2, 1]: below 1/2 a belief and its negation could both pass")
    return th


def _seconds(value: float) -> float:
    """A time budget: a number of seconds (inf: no budget), never NaN (no deadline would ever pass)."""
    if value != value:
        raise click.BadParameter("nan is not a number of seconds")
    return value


def exploration_options(epsilon_help: str) -> Callable[[Any], Any]:
    """The options that bound the exploration of pairs and refinements, shared by verify-mapping and
    abstract: --exact, --max-pairs, --max-depth, --max-states, --max-total-states, --epsilon."""

    def apply(f: Any) -> Any:
        for option in reversed(_EXPLORATION_OPTIONS + [_epsilon_option(epsilon_help)]):
            f = option(f)
        return f

    return apply


def _epsilon_option(help: str) -> Callable[[Any], Any]:
    return click.option(
        "--epsilon",
        type=click.FloatRange(min=0, min_open=True, max=1),
        default=DEFAULT_EPSILON,
        show_default=True,
        help=help,
    )


_EXPLORATION_OPTIONS: list[Callable[[Any], Any]] = [
    click.option("--exact", is_flag=True, help="Exact rationals for beliefs with weights."),
    click.option(
        "--max-pairs",
        type=click.IntRange(1),
        default=None,
        help="Bound on the pairs of high-level state and low-level belief explored "
        "[default: 20000 with the support abstraction, 2000 for beliefs with weights].",
    ),
    click.option(
        "--max-depth",
        type=click.IntRange(0),
        default=None,
        help="Bound on the length of the high-level traces explored.",
    ),
    click.option(
        "--max-states",
        type=click.IntRange(1),
        default=200_000,
        show_default=True,
        help="Bound on the states explored for one refinement from one pair.",
    ),
    click.option(
        "--max-total-states",
        type=click.IntRange(1),
        default=None,
        help="Bound on the states explored in all refinements together "
        "[default: 50000 for beliefs with weights, none with the support abstraction].",
    ),
]


@main.command("verify-mapping", context_settings=CONTEXT)
@click.argument("mapping", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--threshold",
    "-t",
    default="1",
    show_default=True,
    callback=_threshold,
    metavar="θ",
    help="Verify a θ-abstraction: a high-level atom that holds needs B(m(atom)) ≥ θ, one that does not "
    "B(¬m(atom)) ≥ θ. θ in (1/2, 1]; 1 is Know (decided from the possible worlds).",
)
@exploration_options(
    "With beliefs with weights, each refinement from each pair is explored most probable state first "
    "and stops once the probability of the runs not followed is proven below this (as run --enumerate); "
    "an error is then a lower bound and the verdict is bounded."
)
@click.option(
    "--free-vars",
    type=click.Choice(["forall", "exists"]),
    default="forall",
    show_default=True,
    help="How axioms read variables free on the right only (see explain trace --help).",
)
@click.option(
    "--all",
    "list_all",
    is_flag=True,
    help="List every violation found (by default one per kind and high-level action, with a count).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the verdict and violations as JSON.")
@output_file_option(
    "--html",
    "html_out",
    "Also write a self-contained HTML report with each violation's witness as a timeline.",
)
@click.option(
    "--repair",
    is_flag=True,
    help="Search the smallest edit of the mapping's refinements (fewest edited nodes) that verifies sound and "
    "complete at --threshold, guided by the violations; print it as a diff with its verdict, or what remains "
    "and why (docs/cli.md). The theories are never edited.",
)
@output_file_option("-o", "repaired_out", "With --repair: write the repaired mapping to FILE.")
@click.option(
    "--allow-fluent-edits",
    is_flag=True,
    help="With --repair: also edit the formulas the fluents are mapped to (this changes what the high level means).",
)
@click.option(
    "--max-seconds",
    type=click.FloatRange(min=0, min_open=True),
    default=120.0,
    show_default=True,
    callback=lambda ctx, param, v: _seconds(v),
    help="With --repair: the time the search may take (exit 3 when it runs out before a repair is found).",
)
@force_option
@click.pass_obj
@guarded
def verify_mapping_cmd(
    state: State,
    mapping: Path,
    threshold: Any,
    exact: bool,
    max_pairs: int | None,
    max_depth: int | None,
    max_states: int,
    max_total_states: int | None,
    epsilon: float,
    free_vars: str,
    list_all: bool,
    as_json: bool,
    html_out: Path | None,
    repair: bool = False,
    repaired_out: Path | None = None,
    allow_fluent_edits: bool = False,
    max_seconds: float = 120.0,
    force: bool = False,
) -> None:
    """Prove or refute that MAPPING is a sound and complete abstraction of its low-level theory.

    Explores the pairs of high-level state and low-level belief reachable by high-level actions and
    their refinements, and checks for each ground high-level action A: the pair is m-isomorphic
    (the initial pair too); soundness: a terminating run of m(A) implies Poss(A), and ends
    m-isomorphic to do(A, s_h); completeness: if Poss(A), m(A) terminates with probability 1 and
    never gets stuck, from every world the agent considers possible. Each violation comes with the
    high-level trace and a low-level witness trace to replay with 'dsctl explain trace'.

    m-isomorphic means: every high-level atom that holds is known (mapped) and every one that does
    not is known false; with --threshold θ < 1, believed to degree θ instead. Beside the verdict, the
    abstraction error of each ground high-level action: the largest probability, over the pairs
    explored, that its refinement ends where a mapped atom is in fact not as the high level says
    (0 by construction for θ = 1), split into the part introduced by the refinement (the run started
    in a true world that agreed with the high level) and the part inherited (it already disagreed).
    When beliefs never repeat the pairs are infinitely many: they are explored most likely first,
    each refinement up to --epsilon, every action checked where the high level allows it before any
    is checked again, and the answer says how far it got; an error from a refinement cut short is
    shown as "at least".

    \b
    Examples:
      dsctl verify-mapping domains/robot/goto.map
      dsctl verify-mapping domains/gripper/pick.map --threshold 0.95
      dsctl verify-mapping domains/broken/robot-sonar-only.map --repair -o fixed.map

    Exit status: 0 sound and complete (proved for all pairs), 1 not (a violation was found), 2 for
    usage and input errors (a file cannot be read or has errors, or the theories break a rule of the
    semantics, and no violation was found before), 3 when no violation was found within a bound (not
    proved). With --repair: 0 when a sound and complete repair was found (and written with -o) or
    nothing needs one, 1 when none was found, 3 when --max-seconds ran out first or the repair has no
    violation only within a bound (not proved).
    """
    if repair or repaired_out is not None or allow_fluent_edits:
        if not repair or html_out is not None or list_all:
            raise click.UsageError("-o and --allow-fluent-edits go with --repair, and --html and --all do not")
        bounds = {"max_pairs": max_pairs, "max_depth": max_depth, "max_states": max_states}
        bounds["max_total_states"] = max_total_states
        return _repair(state, mapping, threshold, exact, epsilon, free_vars, as_json, repaired_out,
                       allow_fluent_edits, max_seconds, force, bounds)  # fmt: skip
    from ..analysis.verify import verify_mapping
    from ..output.progress import verifying

    m = _load(state, mapping, free_vars, force, html_out, as_json)
    try:
        with verifying(state.err, as_json) as tick:
            v = verify_mapping(
                m,
                exact=exact,
                threshold=threshold,
                max_pairs=max_pairs,
                max_depth=max_depth,
                max_states=max_states,
                max_total_states=max_total_states,
                epsilon=epsilon,
                list_all=list_all,
                progress=tick,
            )
    except DsctlError as exc:
        _input_error(mapping, exc, as_json)
    emit(state, verification_view(v, m), Outputs(as_json=as_json, html=html_out))
    code = _exit_status(v)
    if code:
        raise SystemExit(code)


def _load(state: State, mapping: Path, free_vars: str, force: bool, html_out: Path | None, as_json: bool) -> Any:
    """The mapping (with both its theories), and the output file checked before any work."""
    from ..lang.loader import Loader

    try:
        m = Loader(free_vars=free_vars, sources=state.sources).mapping(mapping)
        check_outputs(state, force, {"--html": html_out}, (mapping,))
    except DsctlError as exc:
        _input_error(mapping, exc, as_json)
    return m


def _exit_status(v: Verification) -> int:
    if v.sound is False or v.complete is False:
        return 1  # a violation is a finding, even when the exploration stopped at an error
    if v.errors:
        return 2
    if not v.ok:
        return 3  # verify-mapping's own code: no violation within a bound (not proved)
    return 0


def _repair(
    state: State,
    mapping: Path,
    threshold: Any,
    exact: bool,
    epsilon: float,
    free_vars: str,
    as_json: bool,
    out: Path | None,
    fluent_edits: bool,
    max_seconds: float,
    force: bool,
    bounds: dict[str, int | None],
) -> None:
    """``--repair``: search a repaired mapping (dsctl/analysis/repair.py), show it, write it with -o.
    Exit 0 with a sound and complete repair (or nothing to repair), 1 without, 3 when the time ran out
    or the repair is not proved (no violation within a bound)."""
    from ..analysis.repair import output_text, repair_mapping
    from ..lang.loader import Loader
    from ..output.jsonout.repair import repair_json
    from ..output.progress import exploring
    from ..output.render.repair import repair as render

    loader = Loader(free_vars=free_vars, sources=state.sources)
    try:
        loader.mapping(mapping)
        check_outputs(state, force, {"-o": out}, (mapping,))
    except DsctlError as exc:
        _input_error(mapping, exc, as_json)
    try:
        with exploring(state.err, as_json, "repairing", "candidates tried") as tick:
            r = repair_mapping(
                mapping,
                threshold=threshold,
                fluent_edits=fluent_edits,
                max_seconds=max_seconds,
                exact=exact,
                epsilon=epsilon,
                progress=tick,
                loader=loader,
                bounds=bounds,
            )
    except DsctlError as exc:
        _input_error(mapping, exc, as_json)
    if r.original.errors:
        _input_error(mapping, DsctlError(r.original.errors), as_json)
    written = out if out is not None and (r.complete or r.bounded) and r.tree is not None else None
    files = ((written, lambda: output_text(r, written), "repaired mapping"),) if written is not None else ()
    view = View(
        text=lambda console: render(console, r, str(mapping)),
        json=lambda: repair_json(r, str(mapping), str(written) if written is not None else None),
    )
    emit(state, view, Outputs(as_json=as_json, files=files))
    if r.complete:
        return
    raise SystemExit(3 if r.out_of_time or r.bounded or r.unproved else 1)


def _input_error(mapping: Path, exc: DsctlError, as_json: bool) -> NoReturn:
    """Input errors are not verdicts: exit 2, and with --json still a JSON object on stdout."""
    from ..output import jsonout
    from ..output.jsonout.verification import verification_input_error_json

    if as_json:
        click.echo(jsonout.dumps(verification_input_error_json(str(mapping), exc.diagnostics)))
        raise SystemExit(2) from None
    raise InputError(exc.diagnostics) from None
