"""``dsctl run``: one run, many sampled runs, or the exact analysis of all runs of a program."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import click

from ..diagnostics import InputError, error
from ..output.views import View, analysis_view, run_view, samples_view
from .app import (
    CONTEXT,
    DEFAULT_EPSILON,
    Outputs,
    State,
    _load_program,
    check_outputs,
    emit,
    force_option,
    guarded,
    main,
    output_file_option,
)
from .online import _run_online

if TYPE_CHECKING:
    from ..analysis.chain import Chain
    from ..analysis.queries import Query
    from ..analysis.sampling import Run, SampleSummary
    from ..analysis.statistics import Analysis
    from ..core import ProgramDef as Program
    from ..semantics.engine import Engine
    from ..semantics.world import World


@dataclass(frozen=True)
class RunOptions:
    """The command line of ``dsctl run``, one field per click parameter (its destination name)."""

    program: Path
    mapping: Path | None
    seed: int | None
    world: str | None
    samples: int | None
    choice: str
    enum: bool
    jobs: int | None
    precision: float | None
    cluster: str | None
    solver: str
    exact: bool
    representation: str
    max_actions: int | None
    max_states: int | None
    epsilon: float
    queries: tuple[str, ...]
    top: int
    no_refine: bool
    as_json: bool
    html_out: Path | None
    csv_out: Path | None
    online: bool
    executor: str | None
    timeout: float
    trace_out: Path | None
    force: bool = False

    @property
    def sharded(self) -> bool:
        """Runs seeded one by one (so they can be spread): --jobs, --precision or --cluster."""
        return self.jobs is not None or self.precision is not None or self.cluster is not None


class Exclusion(NamedTuple):
    """A combination of options ``dsctl run`` refuses (exit 2): when ``when`` holds, the error ``code``
    with ``message``. ``example`` is a command line (after the program) that breaks this rule and no
    rule before it; tests/cli/test_run_options.py runs each one."""

    example: tuple[str, ...]
    when: Callable[[RunOptions], bool]
    message: str
    code: str


# Checked in order, the first that holds is the error. From the fourth on they are about sampling and
# exploring: an --online run (with its --executor, the second and third rows) does not read them.
EXCLUSIONS: tuple[Exclusion, ...] = (
    Exclusion(
        ("--enumerate", "--seed", "1"),
        lambda o: o.enum and (o.samples is not None or o.world is not None or o.seed is not None),
        "--enumerate analyses every run: it takes no --samples, --world or --seed",
        "E010",
    ),
    Exclusion(
        ("--online",),
        lambda o: (o.online or o.executor is not None) and not (o.online and o.executor is not None),
        "--online and --executor go together: --online --executor CMD",
        "E010",
    ),
    Exclusion(
        ("--online", "--executor", "true", "--samples", "2"),
        lambda o: o.online and (o.enum or o.samples is not None or o.world is not None or o.sharded),
        "--online runs against the executor: it takes no --enumerate, --samples, --world, --jobs, --precision "
        "or --cluster",
        "E010",
    ),
    Exclusion(
        ("--trace-out", "trace.trace"),
        lambda o: not o.online and o.trace_out is not None,
        "--trace-out writes the trace of an --online run",
        "E010",
    ),
    Exclusion(
        ("--enumerate", "--jobs", "2"),
        lambda o: not o.online and o.sharded and o.enum,
        "--jobs, --precision and --cluster are for sampling, not for --enumerate",
        "E010",
    ),
    Exclusion(
        ("--jobs", "2"),
        lambda o: not o.online and o.sharded and o.samples is None and o.precision is None,
        "--jobs and --cluster spread many runs: give --samples N (or --precision)",
        "E010",
    ),
    Exclusion(
        ("--samples", "2", "--jobs", "2", "--cluster", "tcp://localhost:8786"),
        lambda o: not o.online and o.jobs is not None and o.cluster is not None,
        "--jobs and --cluster exclude each other: the cluster has its own workers",
        "E010",
    ),
    Exclusion(
        ("--solver", "storm"),
        lambda o: not o.online and o.solver != "dsctl" and not o.enum,
        "--solver storm solves the chain of --enumerate",
        "E010",
    ),
    Exclusion(
        ("--samples", "2", "--csv", "beliefs.csv"),
        lambda o: not o.online and o.csv_out is not None and (o.enum or o.samples is not None or o.sharded),
        "--csv writes the beliefs of one run: it takes no --enumerate or --samples",
        "E010",
    ),
    Exclusion(
        ("--query", "Holding"),
        lambda o: not o.online and bool(o.queries) and not o.enum,
        "--query asks about every run: it needs --enumerate",
        "E012",
    ),
)


def check_options(opts: RunOptions) -> None:
    """Refuse the first combination of options in EXCLUSIONS that ``opts`` has (before any file is read)."""
    for rule in EXCLUSIONS:
        if rule.when(opts):
            raise InputError(error(rule.code, rule.message))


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
    "20000 for beliefs with weights], and on the initial worlds [default: the same with --enumerate, "
    "100000 otherwise].",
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
@output_file_option(
    "--html",
    "html_out",
    "Also write a self-contained HTML report (timeline and beliefs; with --enumerate the length "
    "distribution and the most likely traces).",
)
@output_file_option(
    "--csv",
    "csv_out",
    "Also write the belief of every world at every step of the run as CSV.",
)
@click.option("--online", is_flag=True, help="Run against a robot or simulator: --executor performs each action.")
@click.option(
    "--executor",
    default=None,
    metavar="CMD",
    help="With --online: the command that performs the actions (JSON lines on its standard input and "
    "output; see docs/cli.md), e.g. 'python -m dsctl.sim domains/robot/robot.bat'.",
)
@click.option(
    "--timeout",
    type=click.FloatRange(0, min_open=True),
    default=30.0,
    show_default=True,
    help="With --online: seconds to wait for each answer of the executor, and for it to read each action.",
)
@output_file_option(
    "--trace-out",
    "trace_out",
    "With --online: keep the trace of the actions so far in FILE, for 'dsctl explain trace' (replaced "
    "whole after every action, and final however the run ends).",
)
@force_option
@click.pass_obj
@guarded
def run(state: State, **params: Any) -> None:
    """Run PROGRAM: one sampled run by default, many with --samples, or all of them exactly with
    --enumerate.

    A sampled run prints its trace with the belief after each action and how it ended (terminated,
    stuck, or stopped at the action limit). A high-level program with a mapping runs its
    refinement: each high-level action beside the low-level segment that refined it.

    Many runs: --samples N draws them from one generator seeded with --seed. With --jobs, --precision
    or --cluster, each run draws from its own generator (seeded from --seed and the run's number), so
    the runs can be spread over processes or machines with the same result, and the summary adds 95%
    confidence intervals (Wilson's for probabilities, Student's t for the mean run length).

    With --online --executor CMD the program runs against a robot or simulator: each action goes to
    CMD as a JSON line, CMD answers nature's choice (the reading, the real move), and the belief is
    progressed by it. Exit status 0 when the run terminates, 1 when it gets stuck or the executor
    fails or answers something unusable (the error names the step), 130 on Ctrl-C and 143 on SIGTERM;
    --trace-out keeps the trace so far, whole at every moment.

    --enumerate never guesses: where the runs go on without end through ever new beliefs, it stops
    at --epsilon and reports what is proven (termination between the explored part and that plus the
    unexplored probability, the expected number of actions at least the explored part's). Ctrl-C
    stops it and prints the partial result (exit status 130).
    """
    opts = RunOptions(**params)
    check_options(opts)
    if opts.online:
        return _run_online(state, opts)
    prog = _load(state, opts)
    queries = _queries(prog, opts)
    engine = _engine(prog, opts, queries)
    outputs = Outputs(as_json=opts.as_json, html=opts.html_out, csv=opts.csv_out)
    if opts.enum:
        an = _analyse(state, opts, _explore(state, opts, engine, queries), queries)
        emit(state, analysis_view(an, str(opts.program)), outputs)
        if an.partial:
            raise SystemExit(130)
        return
    emit(state, _sample(state, opts, engine), outputs)


# ---------------------------------------------------------------- the stages, in the order run calls them


def _load(state: State, opts: RunOptions) -> Program:
    """The program (with its theory and mapping), and the output files checked before any work."""
    prog, _ = _load_program(state, opts.program, opts.mapping)
    check_outputs(state, opts.force, {"--html": opts.html_out, "--csv": opts.csv_out}, (opts.program, opts.mapping))
    return prog


def _queries(prog: Program, opts: RunOptions) -> list[Query]:
    """The --query formulas, parsed and checked against the theory the runs are in."""
    if not opts.queries:
        return []
    from ..analysis.queries import parse_query

    low = prog.mapping.low if prog.mapping is not None and not opts.no_refine else prog.theory
    return [parse_query(q, low) for q in opts.queries]


def _engine(prog: Program, opts: RunOptions, queries: list[Query]) -> Engine:
    from ..semantics.engine import Engine
    from ..semantics.initial import MAX_INITIAL

    representation = opts.representation
    if representation == "auto" and any(q.needs_weights for q in queries):
        representation = "beliefs"  # a degree of belief needs the weights
    engine = Engine(
        prog, refine=not opts.no_refine, exact=opts.exact, representation=representation if opts.enum else "auto"
    )
    engine.model.bound_initial(opts.max_states or MAX_INITIAL, "--max-states")  # (--enumerate: its bound below)
    return engine


def _explore(state: State, opts: RunOptions, engine: Engine, queries: list[Query]) -> Chain:
    """--enumerate: the chain of every run, most probable states first down to --epsilon."""
    from ..analysis.chain import explore
    from ..analysis.frontier import BestFirst
    from ..output.progress import build_initial, exploring

    if opts.solver == "storm":  # before exploring: say at once when stormpy is missing
        from ..analysis.storm import import_stormpy

        import_stormpy()
    bound = opts.max_states or (200_000 if engine.rep.support_only else 20_000)
    engine.model.bound_initial(bound, "--max-states")  # (every initial world is a state)
    build_initial(state.err, opts.as_json, engine.model)
    with exploring(state.err, opts.as_json) as tick:
        return explore(
            engine,
            max_states=bound,
            max_actions=opts.max_actions,
            progress=tick,
            order=BestFirst(opts.epsilon),
            keep_weights=any(q.needs_weights for q in queries),  # the queries read the final beliefs
        )


def _analyse(state: State, opts: RunOptions, chain: Chain, queries: list[Query]) -> Analysis:
    from ..analysis.statistics import analyse

    try:
        an = analyse(chain, top=opts.top, queries=tuple(queries))
    except KeyboardInterrupt:  # before the first value: say what the exploration found
        from ..output.views import interrupted_view

        view = interrupted_view(str(opts.program), chain.n_states, chain.n_transitions)
        emit(state, view, Outputs(as_json=opts.as_json))
        raise SystemExit(130) from None
    if opts.solver == "storm":
        from ..analysis.storm import solve_with_storm

        an = solve_with_storm(chain, an)
    return an


def _sample(state: State, opts: RunOptions, engine: Engine) -> View:
    """One sampled run, or many (seeded one by one when sharded, from one generator otherwise)."""
    from ..output.progress import build_initial

    build_initial(state.err, opts.as_json, engine.model)
    world = engine.parse_world(opts.world, state.sources) if opts.world is not None else None
    if opts.sharded:
        return samples_view(_sharded(state, opts, engine, world), str(opts.program), opts.top)
    if opts.samples is not None:
        return samples_view(_many(state, opts, engine, world), str(opts.program), opts.top)
    return _one_run(state, opts, engine, world)


def _limit(opts: RunOptions) -> int:
    return opts.max_actions if opts.max_actions is not None else 1000


def _one_run(state: State, opts: RunOptions, engine: Engine, world: World | None) -> View:
    import random

    from ..analysis.sampling import sample_run
    from ..output.progress import exploring

    rng = random.Random(opts.seed)
    with exploring(state.err, opts.as_json, "running", "actions") as tick:
        r = sample_run(engine, rng, world=world, strategy=opts.choice, max_actions=_limit(opts), progress=tick)
    return run_view(
        r,
        str(opts.program),
        opts.seed,
        given_world=world is not None,
        intents=lambda: _intents(engine),
        noise=lambda: _run_noise(engine, r),
    )


def _sharded(state: State, opts: RunOptions, engine: Engine, world: World | None) -> SampleSummary:
    from ..analysis.shards import DEFAULT_CAP, SamplingJob, sample_sharded
    from ..output.progress import sampling_progress

    job = SamplingJob(
        program=str(opts.program.resolve()),
        mapping=str(opts.mapping.resolve()) if opts.mapping is not None else None,
        refine=not opts.no_refine,
        exact=opts.exact,
        world=opts.world,
        strategy=opts.choice,
        max_actions=_limit(opts),
    )
    # with --precision the number of runs is not known in advance: a bar without an end
    total = opts.samples if opts.samples is not None and opts.precision is None else None
    with sampling_progress(state.err, total if total is not None else DEFAULT_CAP, opts.as_json) as bar:
        task = bar.add_task("sampling", total=total) if bar is not None else None
        return sample_sharded(
            engine,
            job,
            opts.samples,
            opts.seed,
            jobs=opts.jobs or 1,
            cluster=opts.cluster,
            precision=opts.precision,
            world=world,
            progress=(lambda i, t: bar.update(task, completed=i)) if bar is not None else None,
        )


def _many(state: State, opts: RunOptions, engine: Engine, world: World | None) -> SampleSummary:
    from ..analysis.sampling import sample_many
    from ..output.progress import sampling_progress

    assert opts.samples is not None
    with sampling_progress(state.err, opts.samples, opts.as_json) as bar:
        task = bar.add_task("sampling", total=opts.samples) if bar is not None else None
        return sample_many(
            engine,
            opts.samples,
            opts.seed,
            world=world,
            strategy=opts.choice,
            max_actions=_limit(opts),
            progress=(lambda i: bar.update(task, completed=i)) if bar is not None else None,
        )


def _run_noise(engine: Engine, r: Run) -> dict[int, str]:
    """The noisy steps of a sampled run, judged as explain judges them: against the actual world,
    which a sampled run knows at every step."""
    from ..analysis.explain import noise_of
    from ..output.explain_text import noise

    out: dict[int, str] = {}
    before, world = r.initial_belief, r.initial_world
    for st in r.steps:
        n = noise_of(engine.model, st.action, before, world)
        if n is not None:
            out[st.index] = noise(n)
        before, world = st.belief, st.world
    return out


def _intents(engine: Engine) -> dict[str, list[str]]:
    if engine.mapping is None:
        return {}  # nothing is refined (and the explanation machinery need not be imported)
    from ..analysis.explain import refinement_intents

    return refinement_intents(engine)
