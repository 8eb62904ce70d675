"""``dsctl explain trace``: why a trace is, or is not, a run of a program, step by step."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from ..diagnostics import InputError, error
from ..output.views import explanation_view
from .app import CONTEXT, EXIT_NO, Outputs, State, check_outputs, emit, force_option, guarded, main, output_file_option

if TYPE_CHECKING:
    from .. import core as C
    from ..analysis.explain import Explanation


def _explain_engines(
    state: State, program: Path | None, mapping: Path | None, exact: bool, free_vars: str
) -> tuple[Any, Any, Any, Any]:
    """For explain and monitor: the engine of the program the verdict is about, the segmenter (any
    sequence of refinements) that reads a low-level trace as high-level actions, the low-level
    model, and the low-level theory."""
    from ..analysis.explain import any_refinement
    from ..lang.loader import Loader
    from ..semantics.engine import Engine
    from ..semantics.ground import GroundModel

    loader = Loader(free_vars=free_vars, sources=state.sources)
    prog = loader.program(program) if program is not None else None
    m = loader.mapping(mapping) if mapping is not None else (prog.mapping if prog is not None else None)
    engine = segmenter = None
    if prog is not None:
        if m is not None and prog.mapping is None and m.high is prog.theory:
            from dataclasses import replace

            prog = replace(prog, mapping=m)
        elif m is not None and prog.mapping is not None and prog.mapping is not m:
            raise InputError(error("E311", f"{program} already names the mapping {prog.mapping.path}"))
        elif m is not None and m.low is not prog.theory and m.high is not prog.theory:
            raise InputError(
                error(
                    "E312",
                    f"the mapping {mapping} relates {m.high.path} to {m.low.path}; "
                    f"the program runs on {prog.theory.path}",
                )
            )
        low = prog.mapping.low if prog.mapping is not None else prog.theory
    else:
        assert m is not None
        low = m.low
    model = GroundModel(low)
    if prog is not None:
        engine = Engine(prog, exact=exact, representation="beliefs", model=model)
        if m is not None and engine.mapping is None:
            segmenter = Engine(any_refinement(m), exact=exact, representation="beliefs", model=model)
    else:
        segmenter = Engine(any_refinement(m), exact=exact, representation="beliefs", model=model)  # type: ignore[arg-type]
    from ..output.progress import build_initial

    build_initial(state.err, False, model)  # (with progress: up to 100,000 worlds take seconds)
    return engine, segmenter, model, low


@main.group(context_settings=CONTEXT)
def explain() -> None:
    """Explain a low-level trace: verdict, beliefs, noise, and its high-level reading."""


@explain.command("trace", context_settings=CONTEXT)
@click.argument("trace")
@click.option(
    "--program",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="The program the trace should be a run of (low-level, or high-level with a mapping).",
)
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Read the trace as high-level actions through this mapping.",
)
@click.option("--exact", is_flag=True, help="Exact rationals instead of floats.")
@click.option(
    "--free-vars",
    type=click.Choice(["forall", "exists"]),
    default="forall",
    show_default=True,
    help="Read variables free on the right of an axiom as the paper says (forall, around the axiom) or "
    "as usually meant (exists, on the right).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the explanation as JSON.")
@output_file_option(
    "--html",
    "html_out",
    "Also write a self-contained HTML report: z_h over z_l, the belief per world per step, "
    "where the robot actually was, noise and misreadings.",
)
@output_file_option(
    "--csv",
    "csv_out",
    "Also write the belief of every world at every step as CSV.",
)
@force_option
@click.pass_obj
@guarded
def explain_trace_cmd(
    state: State,
    trace: str,
    program: Path | None,
    mapping: Path | None,
    exact: bool,
    free_vars: str,
    as_json: bool,
    html_out: Path | None,
    csv_out: Path | None,
    force: bool = False,
) -> None:
    """Explain TRACE (a .trace file, or the actions inline: 'sonar(3), move(-1,0), ...').

    The verdict is complete (a whole run of the program), incomplete (a valid beginning: what the
    program would do next, and the conditions that decide it) or impossible (the first action that
    cannot happen, and exactly why). Every step shows the belief after it and what the trace says
    the true world is; noisy steps are marked. With a mapping, the trace is cut into the
    high-level actions it refines (against the refined program when PROGRAM is high-level, against
    any sequence of refinements otherwise), and ambiguity or the first unexplained step is reported.
    Exit status 0 for complete and incomplete, 1 for impossible (or errors in the trace), 2 for
    usage errors.
    """
    from ..lang.loader import load_trace

    if program is None and mapping is None:
        raise InputError(error("E011", "explain trace needs --program, --map, or both"))
    engine, segmenter, model, low = _explain_engines(state, program, mapping, exact, free_vars)
    steps = load_trace(trace, low, state.sources)
    check_outputs(state, force, {"--html": html_out, "--csv": csv_out}, (program, mapping))
    ex = _explain(state, [model.ground(act, args) for act, args in steps], engine, segmenter, model)
    emit(state, explanation_view(ex, _trace_name(trace)), Outputs(as_json=as_json, html=html_out, csv=csv_out))
    if ex.status == "impossible":
        raise SystemExit(EXIT_NO)


def _explain(state: State, ground: list[C.GroundAction], engine: Any, segmenter: Any, model: Any) -> Explanation:
    from ..analysis.explain import explain_trace
    from ..output.progress import exploring

    with exploring(state.err, False, "explaining", "actions") as tick:
        return explain_trace(ground, engine=engine, segmenter=segmenter, model=model, progress=tick)


def _trace_name(trace: str) -> str:
    """How the verdict names the trace: its file, or "the trace" for actions given inline."""
    try:
        return trace if Path(trace).is_file() else "the trace"
    except OSError:
        return "the trace"
