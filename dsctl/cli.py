"""The command line: load files, run the stages, render, and turn outcomes into exit codes.

Exit status: 0 success, 1 when the input has errors (or a mapping is not an abstraction), 2 for
usage errors and unreadable files. ``--debug`` shows Python tracebacks; otherwise there are none.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import click

from . import __version__
from .diagnostics import DsctlError, InputError, ModelError, error
from .sources import SourceMap

# --epsilon: small enough that every number shown (four significant digits) is the exact one
DEFAULT_EPSILON = 1e-10

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class State:
    def __init__(self, debug: bool, color: bool | None, width: int | None):
        self.debug = debug
        self.color = color
        self.width = width
        self.sources = SourceMap()  # every text this command reads, for the diagnostics that quote it

    def out(self) -> Any:
        from .output.render import make_console

        return make_console(self.color, self.width)

    def err(self) -> Any:
        from .output.render import make_console

        return make_console(self.color, self.width, stderr=True)


def _fail(state: State, exc: DsctlError) -> NoReturn:
    from .output import render

    render.diagnostics(state.err(), exc.diagnostics, state.sources)
    raise SystemExit(exc.exit_code)


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Run a command: dsctl's errors become diagnostics and an exit code, never a traceback."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        state: State = click.get_current_context().obj
        try:
            return fn(*args, **kwargs)
        except DsctlError as exc:
            if state.debug:
                raise
            _fail(state, exc)
        except RecursionError as exc:
            if state.debug:
                raise
            _fail(state, ModelError(error("E900", "the input nests too deeply for dsctl to follow")))
            raise exc
        except KeyboardInterrupt:
            raise SystemExit(130) from None
        except (SystemExit, click.exceptions.Exit, click.ClickException):
            raise
        except Exception as exc:  # a bug in dsctl: say so plainly, without a traceback
            if state.debug:
                raise
            state.err().print(f"dsctl: internal error: {type(exc).__name__}: {exc}", markup=False)
            state.err().print(
                "This is a bug in dsctl. Run the command again with --debug for the traceback.", markup=False
            )
            raise SystemExit(70) from None

    wrapper.__name__ = fn.__name__
    wrapper.__doc__ = fn.__doc__
    return wrapper


@click.group(context_settings=CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="dsctl")
@click.option("--debug", is_flag=True, help="Show Python tracebacks for errors.")
@click.option("--color/--no-color", default=None, help="Force or suppress colour (default: colour on terminals).")
@click.option("--width", type=click.IntRange(40, 400), default=None, help="Output width in columns.")
@click.pass_context
def main(ctx: click.Context, debug: bool, color: bool | None, width: int | None) -> None:
    """dsctl: check, run and explain belief-based Golog programs over noisy robot models (the logic DS),
    and check that a high-level model really abstracts a noisy low-level one.

    Files: theories (.bat), programs (.golog), refinement mappings (.map) and traces (.trace).
    A program names its theory (and a high-level program its mapping) by relative path, so each
    command needs only the top file.

    \b
    Examples:
      dsctl check domains/robot/robot.golog
      dsctl run domains/robot/robot.golog --seed 1
      dsctl run domains/robot/robot.golog --enumerate
      dsctl run domains/robot/goto.golog
      dsctl explain trace domains/robot/z_l.trace --program domains/robot/robot.golog --map domains/robot/goto.map
      dsctl verify-mapping domains/robot/goto.map
    """
    ctx.obj = State(debug, color, width)


# ---------------------------------------------------------------- check


@main.command(context_settings=CONTEXT)
@click.argument("files", nargs=-1, required=True, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the diagnostics as JSON.")
@click.option(
    "--shallow", is_flag=True, help="Only parse and resolve; do not evaluate the theories in their initial worlds."
)
@click.pass_obj
@guarded
def check(state: State, files: tuple[Path, ...], as_json: bool, shallow: bool) -> None:
    """Parse and check FILES and every file they name; report every problem.

    Syntax errors say what was expected; unknown or misspelt names get the nearest known name;
    arities and sorts are checked; variables free on the right of an axiom but not on its left are
    warned about; fluent conditions outside Know/B in belief programs, mappings that miss or
    mistype a high-level symbol, and likelihood or oi axioms that define no unique value in the
    initial worlds are errors. Exit status 0 without errors, 1 with errors, 2 when a file cannot be
    read.
    """
    from .lang.loader import check_paths
    from .output import jsonout, render

    for f in files:
        if not f.exists():
            raise InputError(error("E002", f"no such file: {f}"))
    loader, diags = check_paths([str(f) for f in files], deep=not shallow, sources=state.sources)
    names = [loader.files[k].path for k in loader.order]
    if as_json:
        click.echo(jsonout.dumps(jsonout.diagnostics_json(diags, names)))
    else:
        out = state.out()
        render.diagnostics(out, diags, state.sources)
        line = render.summary_line(diags, len(names))
        if not diags:
            line += ": ok"
        out.print(line, style="bold red" if any(d.is_error for d in diags) else "bold")
    if any(d.is_error for d in diags):
        raise SystemExit(1)


# ---------------------------------------------------------------- show


@main.command(context_settings=CONTEXT)
@click.argument("file", type=click.Path(dir_okay=False, path_type=Path))
@click.pass_obj
@guarded
def show(state: State, file: Path) -> None:
    """Print FILE back in the paper's notation (Unicode), to hold the transcription against the paper.

    The output parses back to the same syntax tree; comments are not kept.
    """
    from .lang.parse import parse_file
    from .lang.printer import format_file
    from .output import render

    res = parse_file(file, sources=state.sources)
    if res.tree is None:
        render.diagnostics(state.err(), res.diagnostics, state.sources)
        raise SystemExit(1)
    click.echo(format_file(res.tree), nl=False)


# ---------------------------------------------------------------- run


def _load_program(state: State, program: Path, mapping: Path | None) -> Any:
    from .lang.loader import load_program

    return load_program(program, mapping, state.sources)


@main.command(context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    help="Refine a high-level program through this mapping (if it does not name one).",
)
@click.option("--seed", type=int, default=None, help="Seed for sampling (default: a fresh one each run).")
@click.option(
    "--world",
    default=None,
    metavar="ATOMS",
    help="The true initial world, as its true atoms: 'Loc(4)' (default: drawn from the initial belief).",
)
@click.option("--samples", type=click.IntRange(1), default=None, metavar="N", help="Sample N runs and aggregate.")
@click.option(
    "--choice",
    type=click.Choice(["random", "first", "last"]),
    default="random",
    show_default=True,
    help="How sampling resolves the program's choices.",
)
@click.option("--enumerate", "enum", is_flag=True, help="Exact analysis of all runs instead of sampling.")
@click.option(
    "--jobs",
    type=click.IntRange(1),
    default=None,
    metavar="K",
    help="Sample in K processes. Each run then has its own seed (from --seed and its number), so the "
    "result is the same for every K; adds 95% confidence intervals.",
)
@click.option(
    "--precision",
    type=click.FloatRange(0, 0.5, min_open=True),
    default=None,
    metavar="H",
    help="Sample in batches of 1000 runs until every 95% interval's half-width is at most H (for the mean "
    "run length: H times the mean), at most --samples runs [default: 1000000]. Seeds runs as --jobs does.",
)
@click.option(
    "--cluster",
    default=None,
    metavar="ADDRESS",
    help="Sample on the Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; the optional extra "
    "dask). Seeds runs as --jobs does: the result is the same as with --jobs.",
)
@click.option(
    "--solver",
    type=click.Choice(["dsctl", "storm"]),
    default="dsctl",
    show_default=True,
    help="Who computes the probabilities and expected actions of --enumerate: dsctl, or Storm "
    "(stormpy, the optional extra storm) on the chain dsctl explored.",
)
@click.option("--exact", is_flag=True, help="Exact rationals instead of floats.")
@click.option(
    "--representation",
    type=click.Choice(["auto", "support", "beliefs"]),
    default="auto",
    show_default=True,
    help="Beliefs for --enumerate: their support (exact when every condition is Know-based) or the full weights.",
)
@click.option(
    "--max-actions",
    type=click.IntRange(0),
    default=None,
    metavar="N",
    help="Stop runs (and exploration) after N actions [sampling default: 1000].",
)
@click.option(
    "--max-states",
    type=click.IntRange(1),
    default=None,
    metavar="N",
    help="Bound on the states --enumerate explores [default: 200000 for the support abstraction, "
    "20000 for beliefs with weights].",
)
@click.option(
    "--epsilon",
    type=click.FloatRange(min=0, min_open=True, max=1),
    default=DEFAULT_EPSILON,
    show_default=True,
    help="--enumerate explores the most probable states first and stops once the probability of the "
    "unexplored runs is proven below this; every value is then given as the interval it is proven to lie in.",
)
@click.option(
    "--query",
    "queries",
    multiple=True,
    metavar="FORMULA",
    help="With --enumerate: the probability that FORMULA holds when a run terminates, in the true world "
    "(fluents only, e.g. 'Holding') or in the agent's belief (Know, B, E, e.g. 'B(Holding) > 0.9'). "
    "Repeatable.",
)
@click.option("--top", type=click.IntRange(0), default=5, show_default=True, help="How many traces to list.")
@click.option("--no-refine", is_flag=True, help="Run a high-level program on its own theory, without its mapping.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
@click.pass_obj
@guarded
def run(
    state: State,
    program: Path,
    mapping: Path | None,
    seed: int | None,
    world: str | None,
    samples: int | None,
    choice: str,
    enum: bool,
    jobs: int | None,
    precision: float | None,
    cluster: str | None,
    solver: str,
    exact: bool,
    representation: str,
    max_actions: int | None,
    max_states: int | None,
    epsilon: float,
    queries: tuple[str, ...],
    top: int,
    no_refine: bool,
    as_json: bool,
) -> None:
    """Run PROGRAM: one sampled run by default, many with --samples, or all of them exactly with
    --enumerate.

    A sampled run prints its trace with the belief after each action and how it ended (terminated,
    stuck, or stopped at the action limit). A high-level program with a mapping runs its
    refinement: each high-level action beside the low-level segment that refined it.

    Many runs: --samples N draws them from one generator seeded with --seed. With --jobs, --precision
    or --cluster, each run draws from its own generator (seeded from --seed and the run's number), so
    the runs can be spread over processes or machines with the same result, and the summary adds 95%
    confidence intervals (Wilson's for probabilities, Student's t for the mean run length).

    --enumerate never guesses: where the runs go on without end through ever new beliefs, it stops
    at --epsilon and reports what is proven (termination between the explored part and that plus the
    unexplored probability, the expected number of actions at least the explored part's). Ctrl-C
    stops it and prints the partial result (exit status 130).
    """
    import random

    from .output import jsonout, render
    from .output.progress import exploring, sampling_progress
    from .semantics.engine import Engine

    if enum and (samples is not None or world is not None or seed is not None):
        raise InputError(error("E010", "--enumerate analyses every run: it takes no --samples, --world or --seed"))
    sharded = jobs is not None or precision is not None or cluster is not None
    if sharded and enum:
        raise InputError(error("E010", "--jobs, --precision and --cluster are for sampling, not for --enumerate"))
    if sharded and samples is None and precision is None:
        raise InputError(error("E010", "--jobs and --cluster spread many runs: give --samples N (or --precision)"))
    if jobs is not None and cluster is not None:
        raise InputError(error("E010", "--jobs and --cluster exclude each other: the cluster has its own workers"))
    if solver != "dsctl" and not enum:
        raise InputError(error("E010", "--solver storm solves the chain of --enumerate"))
    if queries and not enum:
        raise InputError(error("E012", "--query asks about every run: it needs --enumerate"))
    prog, _ = _load_program(state, program, mapping)
    qs = []
    if queries:
        from .analysis.queries import parse_query

        low = prog.mapping.low if prog.mapping is not None and not no_refine else prog.theory
        qs = [parse_query(q, low) for q in queries]
        if representation == "auto" and any(q.needs_weights for q in qs):
            representation = "beliefs"  # a degree of belief needs the weights
    engine = Engine(prog, refine=not no_refine, exact=exact, representation=representation if enum else "auto")
    out = state.out()
    if enum:
        from .analysis.chain import explore
        from .analysis.frontier import BestFirst
        from .analysis.statistics import analyse

        if solver == "storm":  # before exploring: say at once when stormpy is missing
            from .analysis.storm import import_stormpy

            import_stormpy()
        bound = max_states or (200_000 if engine.rep.support_only else 20_000)
        with exploring(state.err, as_json) as tick:
            chain = explore(
                engine,
                max_states=bound,
                max_actions=max_actions,
                progress=tick,
                order=BestFirst(epsilon),
                keep_weights=any(q.needs_weights for q in qs),  # the queries read the final beliefs
            )
        an = analyse(chain, top=top, queries=tuple(qs))
        if solver == "storm":
            from .analysis.storm import solve_with_storm

            an = solve_with_storm(chain, an)
        if as_json:
            click.echo(jsonout.dumps(jsonout.analysis_json(an)))
        else:
            render.analysis(out, an, str(program))
        if an.partial:
            raise SystemExit(130)
        return
    w = engine.parse_world(world, state.sources) if world is not None else None
    limit = max_actions if max_actions is not None else 1000
    if samples is None and not sharded:
        from .analysis.sampling import sample_run

        rng = random.Random(seed)
        r = sample_run(engine, rng, world=w, strategy=choice, max_actions=limit)
        if as_json:
            click.echo(jsonout.dumps(jsonout.single_run_json(r, seed)))
        else:
            render.run(out, r, intents=_intents(engine), seed=seed, given_world=w is not None)
        return
    if sharded:
        from .analysis.shards import DEFAULT_CAP, SamplingJob, sample_sharded

        job = SamplingJob(
            str(program.resolve()),
            str(mapping.resolve()) if mapping is not None else None,
            not no_refine,
            exact,
            world,
            choice,
            limit,
        )
        # with --precision the number of runs is not known in advance: a bar without an end
        total = samples if samples is not None and precision is None else None
        with sampling_progress(state.err, total if total is not None else DEFAULT_CAP, as_json) as bar:
            task = bar.add_task("sampling", total=total) if bar is not None else None
            summary = sample_sharded(
                engine,
                job,
                samples,
                seed,
                jobs=jobs or 1,
                cluster=cluster,
                precision=precision,
                world=w,
                progress=(lambda i, t: bar.update(task, completed=i)) if bar is not None else None,
            )
        if as_json:
            click.echo(jsonout.dumps(jsonout.samples_json(summary, top)))
        else:
            render.samples(out, summary, top)
        return
    assert samples is not None
    from .analysis.sampling import sample_many

    progress = sampling_progress(state.err, samples, as_json)
    with progress as bar:
        task = bar.add_task("sampling", total=samples) if bar is not None else None
        summary = sample_many(
            engine,
            samples,
            seed,
            world=w,
            strategy=choice,
            max_actions=limit,
            progress=(lambda i: bar.update(task, completed=i)) if bar is not None else None,
        )
    if as_json:
        click.echo(jsonout.dumps(jsonout.samples_json(summary, top)))
    else:
        render.samples(out, summary, top)


def _intents(engine: Any) -> dict[str, list[str]]:
    from .analysis.explain import refinement_intents

    return refinement_intents(engine)


# ---------------------------------------------------------------- explain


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
@click.pass_obj
@guarded
def explain_trace_cmd(
    state: State, trace: str, program: Path | None, mapping: Path | None, exact: bool, free_vars: str, as_json: bool
) -> None:
    """Explain TRACE (a .trace file, or the actions inline: 'sonar(3), move(-1,0), ...').

    The verdict is complete (a whole run of the program), incomplete (a valid beginning: what the
    program would do next, and the conditions that decide it) or impossible (the first action that
    cannot happen, and exactly why). Every step shows the belief after it and what the trace says
    the true world is; noisy steps are marked. With a mapping, the trace is cut into the
    high-level actions it refines (against the refined program when PROGRAM is high-level, against
    any sequence of refinements otherwise), and ambiguity or the first unexplained step is reported.
    """
    from .analysis.explain import any_refinement, explain_trace
    from .lang.loader import Loader, load_trace
    from .output import jsonout, render
    from .semantics.engine import Engine
    from .semantics.model import Model

    if program is None and mapping is None:
        raise InputError(error("E011", "explain trace needs --program, --map, or both"))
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
    model = Model(low)
    if prog is not None:
        engine = Engine(prog, exact=exact, representation="beliefs", model=model)
        if m is not None and engine.mapping is None:
            segmenter = Engine(any_refinement(m), exact=exact, representation="beliefs", model=model)
    else:
        segmenter = Engine(any_refinement(m), exact=exact, representation="beliefs", model=model)  # type: ignore[arg-type]
    steps = load_trace(trace, low, state.sources)
    ground = [model.ground(act, args) for act, args in steps]
    ex = explain_trace(ground, engine=engine, segmenter=segmenter, model=model)
    try:
        name = trace if Path(trace).is_file() else "the trace"
    except OSError:
        name = "the trace"
    if as_json:
        click.echo(jsonout.dumps(jsonout.explanation_json(ex)))
    else:
        render.explanation(state.out(), ex, name)


# ---------------------------------------------------------------- verify-mapping


def _threshold(ctx: click.Context, param: click.Parameter, value: str) -> Any:
    """θ as an exact number in (1/2, 1]: a decimal (0.95) or a fraction (19/20)."""
    import re
    from fractions import Fraction

    text = value.strip()
    # digits only (no exponent: '1e-999999999' would take for ever to make exact)
    if len(text) > 60 or not re.fullmatch(r"(\d+\.?\d*|\.\d+)(/\d+)?", text):
        raise click.BadParameter(f"{value[:60]!r} is not a number (write 0.95 or 19/20)")
    try:
        th = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise click.BadParameter(f"{value[:60]!r} is not a number (write 0.95 or 19/20)") from None
    if not Fraction(1, 2) < th <= 1:
        raise click.BadParameter(f"{value} is not in (1/2, 1]: below 1/2 a belief and its negation could both pass")
    return th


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
@click.option("--exact", is_flag=True, help="Exact rationals for beliefs with weights.")
@click.option(
    "--max-pairs",
    type=click.IntRange(1),
    default=None,
    help="Bound on the pairs of high-level state and low-level belief explored "
    "[default: 20000 with the support abstraction, 2000 for beliefs with weights].",
)
@click.option(
    "--max-depth", type=click.IntRange(0), default=None, help="Bound on the length of the high-level traces explored."
)
@click.option(
    "--max-states",
    type=click.IntRange(1),
    default=200_000,
    show_default=True,
    help="Bound on the states explored for one refinement from one pair.",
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
    free_vars: str,
    list_all: bool,
    as_json: bool,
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
    (0 by construction for θ = 1). When beliefs never repeat the pairs are infinitely many: they are
    explored most likely first, and the answer says how far it got.

    \b
    Examples:
      dsctl verify-mapping domains/robot/goto.map
      dsctl verify-mapping domains/gripper/pick.map --threshold 0.95

    Exit status: 0 sound and complete (proved for all pairs), 1 not (a violation was found), 2 for
    usage and input errors (a file cannot be read or has errors, or the theories break a rule of the
    semantics, and no violation was found before), 3 when no violation was found within a bound (not
    proved).
    """
    from .analysis.verify import verify_mapping
    from .lang.loader import Loader
    from .output import jsonout, render
    from .output.progress import verifying

    try:
        m = Loader(free_vars=free_vars, sources=state.sources).mapping(mapping)
        with verifying(state.err, as_json) as tick:
            v = verify_mapping(
                m,
                exact=exact,
                threshold=threshold,
                max_pairs=max_pairs,
                max_depth=max_depth,
                max_states=max_states,
                list_all=list_all,
                progress=tick,
            )
    except DsctlError as exc:
        # input errors are not verdicts: exit 2, and with --json still a JSON object on stdout
        if as_json:
            click.echo(jsonout.dumps(jsonout.verification_input_error_json(str(mapping), exc.diagnostics)))
            raise SystemExit(2) from None
        raise InputError(exc.diagnostics) from None
    if as_json:
        click.echo(jsonout.dumps(jsonout.verification_json(v)))
    else:
        render.verification(state.out(), v)
    if v.sound is False or v.complete is False:
        raise SystemExit(1)  # a violation is a finding, even when the exploration stopped at an error
    if v.errors:
        raise SystemExit(2)
    if not v.ok:
        raise SystemExit(3)


# ---------------------------------------------------------------- export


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
    help="Write to this file (default: standard output).",
)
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
) -> None:
    """Write PROGRAM's Markov chain (a decision process if it has choices) for Storm or PRISM, or as a
    Graphviz graph.

    Labels: "terminated", "stuck" (and "unexplored" when --max-states cuts the exploration); the
    reward structure "actions" counts actions. For example, with Storm:
    storm --prism robot.prism --prop 'P=? [F "terminated"]'  (Pmin=? / Pmax=? for a program with choices).

    With --stream (DRN, programs without choices), the states are written while exploring and each
    state is also labelled with the true atoms of its true world (Loc(3) as Loc_3, Loc(-1) as Loc_m1)
    and with cond1, cond2, ... for the program's conditions that the belief satisfies (the file's
    header says which is which): storm --explicit-drn robot.drn --prop 'P=? [F "Loc_0"]'.
    """
    from .analysis.chain import explore
    from .output.export import export as do_export
    from .semantics.engine import Engine

    if stream and fmt != "drn":
        raise InputError(error("E010", "--stream writes Storm's DRN format: use it with --format drn"))
    prog, _ = _load_program(state, program, mapping)
    engine = Engine(prog, exact=exact, representation=representation)
    if stream:
        _export_stream(state, engine, output, max_states)
        return
    from .output.progress import exploring

    with exploring(state.err, False) as tick:
        chain = explore(engine, max_states=max_states, progress=tick)
    text = do_export(chain, fmt)
    if output is None:
        click.echo(text, nl=not text.endswith("\n"))
    else:
        output.write_text(text, encoding="utf-8")
        state.err().print(f"wrote {output} ({chain.n_states} states, {chain.n_transitions} transitions)")


def _export_stream(state: State, engine: Any, output: Path | None, max_states: int) -> None:
    import os
    import sys
    import tempfile

    from .output.progress import exploring
    from .output.stream import stream_drn

    with exploring(state.err, output is None) as tick:
        if output is None:
            res = stream_drn(engine, sys.stdout, max_states=max_states, progress=tick)
            sys.stdout.flush()
            return
        # into a temporary file beside the output, renamed at the end: no half-written model
        fd, tmp = tempfile.mkstemp(prefix=".dsctl-", suffix=".drn", dir=output.parent if str(output.parent) else ".")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                res = stream_drn(engine, f, max_states=max_states, progress=tick)
            os.replace(tmp, output)
        except BaseException:
            os.unlink(tmp)
            raise
    state.err().print(f"wrote {output} ({res.states - 3} states, {res.transitions} transitions)")


def entry() -> None:  # pragma: no cover
    main()


if __name__ == "__main__":  # pragma: no cover
    main()
