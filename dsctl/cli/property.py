"""``dsctl check-property``: temporal properties (PCTL over beliefs) of all runs of a program."""

from __future__ import annotations

from pathlib import Path

import click

from ..diagnostics import InputError
from .app import (
    CONTEXT,
    DEFAULT_EPSILON,
    EXIT_NO,
    State,
    _load_program,
    _write,
    check_outputs,
    force_option,
    guarded,
    main,
    output_file_option,
)

EXIT_UNDECIDED = 3


@main.command("check-property", context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("properties", nargs=-1, required=True, metavar="PROPERTY...")
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Refine a high-level program through this mapping (if it does not name one).",
)
@click.option("--exact", is_flag=True, help="Exact rationals instead of floats.")
@click.option(
    "--max-actions",
    type=click.IntRange(0),
    default=None,
    metavar="N",
    help="Explore runs up to N actions; longer runs are unexplored (the values become intervals).",
)
@click.option(
    "--max-states",
    type=click.IntRange(1),
    default=None,
    metavar="N",
    help="Bound on the states explored, and on the initial worlds [default: 200000 for the support "
    "abstraction, 20000 for beliefs with weights, as run --enumerate].",
)
@click.option(
    "--epsilon",
    type=click.FloatRange(min=0, min_open=True, max=1),
    default=DEFAULT_EPSILON,
    show_default=True,
    help="Explore the most probable states first and stop once the probability of the unexplored runs is "
    "proven below this; every value is then given as the interval it is proven to lie in.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@output_file_option(
    "--html", "html_out", "Also write a self-contained HTML report: the property table and the witnesses."
)
@force_option
@click.pass_obj
@guarded
def check_property(
    state: State,
    program: Path,
    properties: tuple[str, ...],
    mapping: Path | None,
    exact: bool,
    max_actions: int | None,
    max_states: int | None,
    epsilon: float,
    as_json: bool,
    html_out: Path | None,
    force: bool,
) -> None:
    """Check temporal PROPERTYs of all runs of PROGRAM, exactly (PRISM's syntax, state formulas in
    dsctl's own).

    \b
      P=? [ F φ ]  P>=0.9 [ G φ ]  P=? [ φ U ψ ]  P=? [ X φ ]  P<0.1 [ F<=k φ ]
      R=? [ F φ ] (expected actions until φ)  R=? [ C<=k ] (expected actions in the first k)
      Pmin=? / Pmax=? / Rmin=? / Rmax=?: one end for a program with choices (P=? gives both)

    A state formula mixes fluents, judged in the true world, with Know/B/E, judged in the agent's
    belief ('~Open -> B(Open) < 0.9'), and the labels "terminated", "stuck" (the state a run ends
    in) and "diverged" (no run can end any more); with a mapping, high-level atoms read through it.
    Every state is judged, the initial one included; X is after the next action; step bounds count
    actions; a run that ends stays in its final state. For a program with choices the agent's
    strategy sees what it observed, not the true world.

    Exit status 0 when every bounded property holds (or none is bounded), 1 when one fails, 3 when
    one is undecided within the proven bounds, 2 for usage errors; Ctrl-C stops exploring and
    reports what is proven (exit 130).
    """
    from ..analysis import properties as P
    from ..analysis.chain import explore
    from ..analysis.frontier import BestFirst
    from ..output import jsonout
    from ..output.jsonout.properties import properties_json
    from ..output.progress import build_initial, exploring
    from ..output.render.properties import properties as render
    from ..semantics.engine import Engine

    prog, _ = _load_program(state, program, mapping)
    check_outputs(state, force, {"--html": html_out}, (program, mapping))
    low = prog.mapping.low if prog.mapping is not None else prog.theory
    parsed = []
    for k, text in enumerate(properties, 1):
        path = f"<property {k}>"
        state.sources.add(path, text)
        parsed.append(P.parse(text, low, prog.mapping, path))
    weights = any(p.needs_weights for p in parsed)  # a degree of belief needs the weights
    engine = Engine(prog, exact=exact, representation="beliefs" if weights else "auto")
    bound = max_states or (200_000 if engine.rep.support_only else 20_000)
    engine.model.bound_initial(bound, "--max-states")
    build_initial(state.err, as_json, engine.model)
    with exploring(state.err, as_json) as tick:
        chain = explore(
            engine,
            max_states=bound,
            max_actions=max_actions,
            progress=tick,
            order=BestFirst(epsilon),
            keep_weights=weights,  # judged in every state, the last ones included
        )
    if chain.partial:
        state.err().print("interrupted: the values are what the explored part proves", markup=False)
    results = P.check(chain, parsed)
    if html_out is not None:
        from ..output.html.properties import properties_report

        report = properties_report(results, str(program), chain.bound_hit, str(mapping) if mapping else None)
        _write(state, html_out, report, "HTML report")
    if as_json:
        click.echo(jsonout.dumps(properties_json(results, str(program), chain.bound_hit)))
    else:
        render(state.out(), results, str(program), chain.bound_hit, str(mapping) if mapping else None)
    if chain.partial:
        raise SystemExit(130)
    if any(r.holds is False for r in results):
        raise SystemExit(EXIT_NO)
    if any(r.holds is None and r.property.bounded for r in results):
        raise SystemExit(EXIT_UNDECIDED)


__all__ = ["check_property", "InputError"]
