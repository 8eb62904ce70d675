"""``dsctl optimize``: a cheaper program, or a cheaper refinement mapping, that still verifies."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from ..diagnostics import InputError, error
from .app import (
    CONTEXT,
    EXIT_NO,
    EXIT_OK,
    Outputs,
    State,
    _load_program,
    check_outputs,
    emit,
    force_option,
    guarded,
    main,
)
from .verify import _threshold


@main.command(context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write the best program (for a high-level program: the best mapping) found to this file; never "
    "one of the input files, and an existing file only with --force.",
)
@force_option
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Refine a high-level program through this mapping (if it does not name one); the mapping is "
    "what is rewritten.",
)
@click.option(
    "--max-seconds",
    type=click.FloatRange(min=0),
    default=600,
    show_default=True,
    help="Time budget of the search; when it is spent, the best found so far is the answer (which then "
    "depends on the machine's speed; --max-candidates does not).",
)
@click.option(
    "--max-candidates",
    type=click.IntRange(1),
    default=None,
    help="Bound on the candidates evaluated (the search is deterministic: the same bound, the same answer).",
)
@click.option(
    "--max-states",
    type=click.IntRange(1),
    default=20_000,
    show_default=True,
    help="Bound on the states of a candidate's chain; a candidate whose chain does not close within it is not kept.",
)
@click.option(
    "--no-bound",
    is_flag=True,
    help="Do not ask Storm's POMDP module for a lower bound on any program's cost.",
)
@click.option(
    "--resolution",
    type=click.IntRange(1, 12),
    default=4,
    show_default=True,
    help="Resolution of Storm's belief discretisation for the lower bound (higher: tighter and slower).",
)
@click.option(
    "--threshold",
    "-t",
    default="1",
    show_default=True,
    callback=_threshold,
    metavar="θ",
    help="For a mapping: the θ at which it must verify, the original and every candidate alike (as "
    "verify-mapping --threshold).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@click.pass_obj
@guarded
def optimize(
    state: State,
    program: Path,
    output: Path | None,
    mapping: Path | None,
    max_seconds: float,
    max_candidates: int | None,
    max_states: int,
    no_bound: bool,
    resolution: int,
    threshold: Any,
    as_json: bool,
    force: bool = False,
) -> None:
    """Search for a cheaper PROGRAM that means the same, or, for a high-level program, a cheaper
    mapping that still verifies; cost: the expected number of low-level actions (run --enumerate).

    Each candidate is a rewrite of the original, printed, loaded and checked as any file: it is kept
    when its chain closes, has no choices and terminates with probability 1 (decided exactly on the
    chain's graph), a mapping is sound and complete (verify-mapping at the --threshold θ, no bound
    cut), and it costs less than the best so far. The rewrites, in a fixed order: drop a sensing
    action (one all of whose arguments are nature's, as sonar()); move a sensing action just before
    an if into one branch only; in a loop whose body ends with a sensing action, act without sensing while Know(ψ),
    for ψ of the shape of the program's own atoms (∃x (F(x) ∧ x ≤ c), ≥ c, every c of F's sort, the
    program's own constants' neighbours first). A local search applies the best rewrite of each round
    and starts again from it; Ctrl-C stops it with the best so far.

    Where Storm's POMDP module is installed (the optional GPL extra storm), a lower bound on the
    cost of any program reaching the same goal (the low-level theory as a POMDP, the goal read off the
    program; see docs/cli.md) says how far the best found can be from the best possible (θ = 1
    only: below it, what the agent believes need not be true).

    \b
    Examples:
      dsctl optimize domains/robot/goto.golog -o goto-cheaper.map
      dsctl optimize domains/corridor/corridor.golog --max-seconds 60

    Exit status: 0 a cheaper program or mapping was found, 1 not, 2 for usage and input errors (also
    an original that does not terminate surely or does not verify).
    """
    from ..analysis.optimize import NotOptimizable
    from ..analysis.optimize import optimize as search

    if output is not None and str(output) == "-":
        raise InputError(error("E007", "cannot write -: name a file", hint="the result is printed anyway"))
    prog, _ = _load_program(state, program, mapping)
    if mapping is not None and prog.mapping is None:
        raise InputError(
            error(
                "E010",
                f"--map refines a high-level program, and {program} runs on the mapping's low-level theory",
                hint="drop --map to optimize the low-level program itself",
            )
        )
    check_outputs(state, force, {"-o": output}, (program, mapping))
    err = state.err()

    def progress(line: str) -> None:
        if not as_json:  # (--json prints only the JSON object)
            err.print(line, markup=False, highlight=False)

    try:
        res = search(prog, max_seconds=max_seconds, max_candidates=max_candidates, max_states=max_states,
                     threshold=threshold, progress=progress)  # fmt: skip
    except NotOptimizable as exc:
        raise InputError(error("E019", f"{program}: {exc}")) from None
    if not no_bound:
        res.lower_bound = _lower_bound(prog, threshold, resolution, progress)
    _show(state, res, output, as_json)
    raise SystemExit(EXIT_OK if res.improved else EXIT_NO)


def _lower_bound(prog: Any, threshold: Any, resolution: int, progress: Any) -> Any:
    """Storm's lower bound on any program's cost, or why there is none."""
    from ..analysis.optimize import LowerBound

    if threshold != 1 and prog.mapping is not None:
        return LowerBound(None, f"no lower bound at θ = {threshold}: the goal need not be true, only believed")
    from ..analysis.pomdp import lower_bound

    progress("lower bound: asking Storm's POMDP module")
    try:
        return lower_bound(prog, resolution)
    except KeyboardInterrupt:  # the search's answer stands
        return LowerBound(None, "no lower bound: interrupted (Ctrl-C) while Storm computed it")


def _show(state: State, res: Any, output: Path | None, as_json: bool) -> None:
    """The answer on standard output and, with -o, the best program or mapping found (through emit)."""
    import sys

    from ..analysis.optimize import relocate
    from ..output.optimization import optimization_json, optimization_text
    from ..output.views import View

    def text(out: Any) -> None:
        for line in optimization_text(res):
            out.print(line, markup=False, highlight=False, soft_wrap=True)

    what = f"the best {res.kind} found" if res.improved else f"the original {res.kind}"
    files = ((output, lambda: relocate(res.best.text, res.source, output), what),) if output is not None else ()
    emit(state, View(text=text, json=lambda: optimization_json(res)), Outputs(as_json=as_json, files=files))
    sys.stdout.flush()
