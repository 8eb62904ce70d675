"""The command line: load files, run the stages, render, and turn outcomes into exit codes.

Exit status, one for each class of outcome (docs/cli.md):
  0  success: the answer is yes (checked without errors, a mapping that is an abstraction, a trace
     that is a run or the beginning of one, a run that terminated)
  1  the answer is no, or the input is wrong (errors in a file or a trace, an impossible trace, a
     mapping that is not an abstraction, an --online run that got stuck or whose executor failed)
  2  usage: the command line is wrong (options, a file that does not exist or cannot be read)
  70 an internal error: a bug in dsctl
With --json every error is a JSON object on standard output. ``--debug`` shows Python tracebacks;
otherwise there are none.
"""

from __future__ import annotations

import sys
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


EXIT_OK, EXIT_NO, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 70


def _wants_json() -> bool:
    ctx = click.get_current_context(silent=True)
    return bool(ctx is not None and ctx.params.get("as_json"))


def json_error(exit_code: int, message: str, diagnostics: list[Any] | None = None) -> str:
    """An error as the JSON object --json prints on standard output."""
    from .output import jsonout

    kind = {EXIT_NO: "input", EXIT_USAGE: "usage", EXIT_INTERNAL: "internal"}.get(exit_code, "error")
    obj = {
        "schema": jsonout.SCHEMA_VERSION,
        "error": {"kind": kind, "exit_code": exit_code, "message": message, "diagnostics": diagnostics or []},
    }
    return jsonout.dumps(obj)


def _fail(state: State, exc: DsctlError) -> NoReturn:
    from .output import render

    if _wants_json():
        click.echo(json_error(exc.exit_code, str(exc), [d.to_json() for d in exc.diagnostics]))
    else:
        render.diagnostics(state.err(), exc.diagnostics, state.sources)
    raise SystemExit(exc.exit_code)


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Run a command: dsctl's errors become diagnostics and an exit code, never a traceback."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from .numbers import long_numbers

        state: State = click.get_current_context().obj
        # values of any size in every message and output (input numbers are bounded by the parser);
        # deeply nested input followed by recursion, as the parser does (deeper still: E106)
        old_limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(old_limit, 20_000))
        try:
            with long_numbers():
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
            from .start import interrupted

            interrupted()
        except (SystemExit, click.exceptions.Exit, click.ClickException):
            raise
        except BrokenPipeError:  # the reader went away (dsctl ... | head): not an error of dsctl's
            from .start import reader_gone

            reader_gone()
        except Exception as exc:  # a bug in dsctl: say so plainly, without a traceback
            if state.debug:
                raise
            if _wants_json():
                click.echo(json_error(EXIT_INTERNAL, f"internal error: {type(exc).__name__}: {exc}"))
                raise SystemExit(EXIT_INTERNAL) from None
            state.err().print(f"dsctl: internal error: {type(exc).__name__}: {exc}", markup=False)
            state.err().print(
                "This is a bug in dsctl. Run the command again with --debug for the traceback.", markup=False
            )
            raise SystemExit(EXIT_INTERNAL) from None
        finally:
            sys.setrecursionlimit(old_limit)

    wrapper.__name__ = fn.__name__
    wrapper.__doc__ = fn.__doc__
    return wrapper


class _Group(click.Group):
    """With --json anywhere on the command line, usage errors too are a JSON object on stdout."""

    def main(self, args: Any = None, prog_name: str | None = None, complete_var: str | None = None,
             standalone_mode: bool = True, **extra: Any) -> Any:  # fmt: skip
        argv = list(sys.argv[1:] if args is None else args)
        if "--json" not in argv:
            return super().main(argv, prog_name, complete_var, standalone_mode, **extra)
        try:
            return super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(json_error(EXIT_USAGE, exc.format_message()))
            sys.exit(EXIT_USAGE)
        except click.exceptions.Abort:
            from .start import interrupted

            interrupted()


@click.group(cls=_Group, context_settings=CONTEXT)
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
    from .lang.loader import check_paths, not_a_file
    from .output import jsonout, render

    for f in files:
        plain = not_a_file(f)
        if plain is not None:
            raise InputError(error("E002", f"{f} {plain}"))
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
    from .lang.parse import parse_file
    from .lang.printer import format_file
    from .output import render

    res = parse_file(file, sources=state.sources)
    if res.tree is None:
        render.diagnostics(state.err(), res.diagnostics, state.sources)
        raise SystemExit(EXIT_NO)
    from .diagnostics import printable

    click.echo(printable(format_file(res.tree), lines=True), nl=False)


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
@click.option(
    "--html",
    "html_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Also write a self-contained HTML report (timeline and beliefs; with --enumerate the length "
    "distribution and the most likely traces).",
)
@click.option(
    "--csv",
    "csv_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Also write the belief of every world at every step of the run as CSV.",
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
    help="With --online: seconds to wait for each answer of the executor.",
)
@click.option(
    "--trace-out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="With --online: write the trace (as far as it got) to FILE, for 'dsctl explain trace'.",
)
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
    html_out: Path | None,
    csv_out: Path | None,
    online: bool,
    executor: str | None,
    timeout: float,
    trace_out: Path | None,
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

    With --online --executor CMD the program runs against a robot or simulator: each action goes to
    CMD as a JSON line, CMD answers nature's choice (the reading, the real move), and the belief is
    progressed by it. Exit status 0 when the run terminates, 1 when it gets stuck or the executor
    fails (the error names the step; --trace-out keeps the trace so far).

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
    if online or executor is not None:
        if not online or executor is None:
            raise InputError(error("E010", "--online and --executor go together: --online --executor CMD"))
        if (
            enum
            or samples is not None
            or world is not None
            or jobs is not None
            or precision is not None
            or cluster is not None
        ):
            raise InputError(
                error(
                    "E010",
                    "--online runs against the executor: it takes no --enumerate, --samples, --world, --jobs, --precision or --cluster",
                )
            )
        return _run_online(
            state, program, mapping, executor, timeout, trace_out, choice, seed, max_actions, as_json, no_refine, exact
        )
    if trace_out is not None:
        raise InputError(error("E010", "--trace-out writes the trace of an --online run"))
    sharded = jobs is not None or precision is not None or cluster is not None
    if sharded and enum:
        raise InputError(error("E010", "--jobs, --precision and --cluster are for sampling, not for --enumerate"))
    if sharded and samples is None and precision is None:
        raise InputError(error("E010", "--jobs and --cluster spread many runs: give --samples N (or --precision)"))
    if jobs is not None and cluster is not None:
        raise InputError(error("E010", "--jobs and --cluster exclude each other: the cluster has its own workers"))
    if solver != "dsctl" and not enum:
        raise InputError(error("E010", "--solver storm solves the chain of --enumerate"))
    if csv_out is not None and (enum or samples is not None or sharded):
        raise InputError(error("E010", "--csv writes the beliefs of one run: it takes no --enumerate or --samples"))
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
        if html_out is not None:
            from .output.html import analysis_report

            _write(state, html_out, analysis_report(an, str(program)), "HTML report")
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
        if html_out is not None or csv_out is not None:
            from .output import timeline

            tl = timeline.from_run(r, noise=_run_noise(engine, r))
            if html_out is not None:
                from .output.html import run_report

                _write(state, html_out, run_report(r, tl, str(program), seed), "HTML report")
            if csv_out is not None:
                from .output.csvout import beliefs_csv

                _write(state, csv_out, beliefs_csv(tl), "beliefs")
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
        if html_out is not None:
            from .output.html import samples_report

            _write(state, html_out, samples_report(summary, str(program), top), "HTML report")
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
    if html_out is not None:
        from .output.html import samples_report

        _write(state, html_out, samples_report(summary, str(program), top), "HTML report")
    if as_json:
        click.echo(jsonout.dumps(jsonout.samples_json(summary, top)))
    else:
        render.samples(out, summary, top)


def _run_online(
    state: State,
    program: Path,
    mapping: Path | None,
    executor: str,
    timeout: float,
    trace_out: Path | None,
    choice: str,
    seed: int | None,
    max_actions: int | None,
    as_json: bool,
    no_refine: bool,
    exact: bool,
) -> None:
    from .online import Executor, OnlineStep, printable, run_online, trace_text
    from .output import jsonout, render
    from .semantics.engine import Engine

    prog, _ = _load_program(state, program, mapping)
    engine = Engine(prog, refine=not no_refine, exact=exact, representation="beliefs")
    out = state.out()
    if not as_json:
        out.print(f"online run of {program}, actions performed by: {printable(executor)}", markup=False)

    def step(st: OnlineStep) -> None:
        if as_json:
            click.echo(
                jsonout.line(
                    {
                        "step": st.index,
                        "action": jsonout.ground(st.action),
                        "hl_action": st.tag.pretty() if st.tag is not None else None,
                        "events": list(st.events),
                        "belief": jsonout.belief_json(st.belief),
                    }
                )
            )
            return
        for ev in st.events:
            out.print(f"   z_h: {ev}", markup=False, style="bold")
        out.print(f"{st.index:4}  {st.action.pretty():16}  {render.belief_inline(st.belief, 4)}", markup=False)

    ex = Executor(executor, timeout)
    end: dict[str, object] | None = None
    try:
        r = run_online(engine, ex, strategy=choice,
                       max_actions=max_actions if max_actions is not None else 1000, seed=seed, on_step=step)  # fmt: skip
        end = {"end": r.status, "steps": len(r.steps)}
    finally:
        ex.close(end)
    if trace_out is not None:
        _write(state, trace_out, trace_text(r, str(program)), "the trace")
    if as_json:
        click.echo(
            jsonout.line(
                {
                    "status": r.status,
                    "reason": r.reason,
                    "steps": len(r.steps),
                    "trace": [jsonout.ground(a) for a in r.trace],
                    "hl_trace": [a.pretty() for a in r.hl_trace],
                }
            )
        )
    else:
        n = len(r.steps)
        style = "bold green" if r.status == "terminated" else "bold red"
        out.print(f"{r.status} after {n} action{'s' if n != 1 else ''}", style=style, markup=False)
        if r.reason:
            out.print(f"  {printable(r.reason)}", markup=False)
        if engine.mapping is not None:
            out.print("z_h = ⟨" + ", ".join(a.pretty() for a in r.hl_trace) + "⟩", markup=False)
    if r.status != "terminated":
        raise SystemExit(EXIT_NO)


def _write(state: State, path: Path, text: str, what: str) -> None:
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(error("E003", f"cannot write {path}: {exc.strerror or exc}")) from None
    state.err().print(f"wrote {what} to {path}", markup=False, highlight=False)


def _run_noise(engine: Any, r: Any) -> dict[int, str]:
    """The noisy steps of a sampled run, judged as explain judges them."""
    from .analysis.explain import noise_of

    out: dict[int, str] = {}
    before = r.initial_belief
    for st in r.steps:
        text = noise_of(engine.model, st.action, before)
        if text:
            out[st.index] = text
        before = st.belief
    return out


def _intents(engine: Any) -> dict[str, list[str]]:
    from .analysis.explain import refinement_intents

    return refinement_intents(engine)


@main.command(context_settings={**CONTEXT, "ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def simulate(args: tuple[str, ...]) -> None:
    """A simulator executor for --online: THEORY [--world ATOMS] [--seed N] [--log].

    Keeps a true world (drawn from the initial belief unless given), answers each action it reads
    with nature's choice sampled from the theory in that world, and moves the world on:
    dsctl run domains/robot/goto.golog --online --executor 'dsctl simulate domains/robot/robot.bat'
    """
    from .sim import main as sim_main

    raise SystemExit(sim_main(list(args)))


# ---------------------------------------------------------------- explain


def _explain_engines(
    state: State, program: Path | None, mapping: Path | None, exact: bool, free_vars: str
) -> tuple[Any, Any, Any, Any]:
    """For explain and monitor: the engine of the program the verdict is about, the segmenter (any
    sequence of refinements) that reads a low-level trace as high-level actions, the low-level
    model, and the low-level theory."""
    from .analysis.explain import any_refinement
    from .lang.loader import Loader
    from .semantics.engine import Engine
    from .semantics.model import Model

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
@click.option(
    "--html",
    "html_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Also write a self-contained HTML report: z_h over z_l, the belief per world per step, "
    "where the robot actually was, noise and misreads.",
)
@click.option(
    "--csv",
    "csv_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Also write the belief of every world at every step as CSV.",
)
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
    from .analysis.explain import explain_trace
    from .lang.loader import load_trace
    from .output import jsonout, render

    if program is None and mapping is None:
        raise InputError(error("E011", "explain trace needs --program, --map, or both"))
    engine, segmenter, model, low = _explain_engines(state, program, mapping, exact, free_vars)
    steps = load_trace(trace, low, state.sources)
    ground = [model.ground(act, args) for act, args in steps]
    ex = explain_trace(ground, engine=engine, segmenter=segmenter, model=model)
    try:
        name = trace if Path(trace).is_file() else "the trace"
    except OSError:
        name = "the trace"
    if html_out is not None or csv_out is not None:
        from .output import timeline

        tl = timeline.from_explanation(ex, misreads=timeline.misreads(ex, model))
        if html_out is not None:
            from .output.html import explanation_report

            _write(state, html_out, explanation_report(ex, tl, name), "HTML report")
        if csv_out is not None:
            from .output.csvout import beliefs_csv

            _write(state, csv_out, beliefs_csv(tl), "beliefs")
    if as_json:
        click.echo(jsonout.dumps(jsonout.explanation_json(ex)))
    else:
        render.explanation(state.out(), ex, name)
    if ex.status == "impossible":
        raise SystemExit(EXIT_NO)


# ---------------------------------------------------------------- monitor


@main.command(context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("actions", default="-", metavar="[FILE]")
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Read the actions as high-level actions through this mapping (if the program does not name one).",
)
@click.option("--follow", "-f", is_flag=True, help="Keep reading FILE as it grows, like tail -f (until Ctrl-C).")
@click.option("--exact", is_flag=True, help="Exact rationals instead of floats.")
@click.option(
    "--free-vars",
    type=click.Choice(["forall", "exists"]),
    default="forall",
    show_default=True,
    help="How axioms read variables free on the right only (see explain trace --help).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object per line: each step, then the verdict.")
@click.pass_obj
@guarded
def monitor(
    state: State,
    program: Path,
    actions: str,
    mapping: Path | None,
    follow: bool,
    exact: bool,
    free_vars: str,
    as_json: bool,
) -> None:
    """Follow a robot's run as it happens: read its actions with their outcomes (nature's choices:
    'sonar(3)', 'move(-1, 0)'), one per line, from FILE or standard input as they arrive.

    After each action: the belief, what the program would do next and why, and the high-level
    actions z_h begun and ended beside z_l. The first action that no run of the program allows is
    flagged with the reason, and monitoring stops there. Blank lines and // comments are skipped.
    Exit status 0 when the actions are a run of the program or the beginning of one, 1 when one is
    impossible (or a line is not an action of the theory), 2 for usage errors.
    """
    from .analysis.monitor import Monitor
    from .output import jsonout, render

    engine, segmenter, model, low = _explain_engines(state, program, mapping, exact, free_vars)
    mon = Monitor(engine, model, segmenter)
    out = state.out()
    stream = _open_actions(actions)
    end = None
    try:
        for lineno, line in _lines(stream, follow and actions != "-"):
            act = _action_of(line, lineno, low, model, state.sources)
            if act is None:
                continue
            st = mon.step(act)
            if as_json:
                click.echo(jsonout.line(_monitor_json(st)))
            else:
                _monitor_print(out, st, render)
            if st.failure is not None:
                break
    except KeyboardInterrupt:
        pass
    finally:
        if stream is not sys.stdin:
            stream.close()
    end = mon.end()
    if as_json:
        click.echo(
            jsonout.line({"status": end.status, "steps": end.steps, "hl_events": end.hl_events, "next": end.next_steps})
        )
    else:
        for ev in end.hl_events:
            out.print(f"      z_h: {ev}", markup=False)
        style = {"complete": "bold green", "incomplete": "bold yellow", "impossible": "bold red"}[end.status]
        out.print(f"{end.status} after {end.steps} action{'s' if end.steps != 1 else ''}", style=style, markup=False)
        if end.next_steps:
            out.print(f"  next it would: {', '.join(end.next_steps)}", markup=False)
    if end.status == "impossible":
        raise SystemExit(EXIT_NO)


def _open_actions(path: str) -> Any:
    if path == "-":
        return sys.stdin
    try:
        return open(path, encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(error("E002", f"cannot read {path}: {exc.strerror or exc}")) from None


def _lines(stream: Any, follow: bool) -> Any:
    """The lines of ``stream`` as they arrive; with ``follow``, wait for more at the end (tail -f)."""
    import time

    n = 0
    while True:
        line = stream.readline()
        if not line:
            if not follow:
                return
            time.sleep(0.2)
            continue
        n += 1
        yield n, line


def _action_of(line: str, lineno: int, low: Any, model: Any, sources: Any) -> Any:
    from .lang.loader import load_trace

    text = line.split("//", 1)[0].strip().rstrip(",")
    if not text:
        return None
    try:
        steps = load_trace(text, low, sources)
    except DsctlError as exc:
        raise DsctlError([d for d in exc.diagnostics] or [error("E600", f"line {lineno}: not an action")]) from None
    if len(steps) != 1:
        raise DsctlError(error("E603", f"line {lineno}: one action per line, got {len(steps)}: {text[:60]}"))
    act, args = steps[0]
    return model.ground(act, args)


def _monitor_json(st: Any) -> dict[str, object]:
    from .output import jsonout

    obj: dict[str, object] = {"step": st.index, "action": jsonout.ground(st.action)}
    if st.failure is not None:
        f = st.failure
        obj["failure"] = {"index": f.index, "kind": f.kind, "reason": f.reason, "details": f.details}
        return obj
    obj.update(
        {
            "belief": jsonout.belief_json(st.belief),
            "hl_events": st.hl_events,
            "hl_action": st.hl_action,
            "next": st.next_steps,
            "because": st.why,
        }
    )
    if st.unexplained is not None:
        obj["unexplained"] = st.unexplained.reason
    return obj


def _monitor_print(out: Any, st: Any, render: Any) -> None:
    from rich.text import Text

    for ev in st.hl_events:
        out.print(f"      z_h: {ev}", markup=False, style="bold")
    if st.failure is not None:
        f = st.failure
        out.print(Text.assemble((f"{st.index:4}  {st.action.pretty()}  impossible: ", "bold red"), f.reason))
        for d in f.details:
            out.print(f"        because {d}" if f.kind == "program" else f"        {d}", markup=False)
        return
    hl = f"[{st.hl_action}]" if st.hl_action else ""
    out.print(
        f"{st.index:4}  {st.action.pretty():14} {hl:14} {render.belief_inline(st.belief, 4)}"
        f"   next: {', '.join(st.next_steps) or 'nothing'}",
        markup=False,
    )
    if st.unexplained is not None:
        out.print(f"        unexplained: {st.unexplained.reason}", markup=False, style="yellow")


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
@click.option(
    "--html",
    "html_out",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Also write a self-contained HTML report with each violation's witness as a timeline.",
)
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
    html_out: Path | None,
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
    if html_out is not None:
        from .output.html import verification_report
        from .output.timeline import witness_timeline

        _write(
            state,
            html_out,
            verification_report(v, [witness_timeline(m, x.ll_trace) for x in v.violations]),
            "HTML report",
        )
    if as_json:
        click.echo(jsonout.dumps(jsonout.verification_json(v)))
    else:
        render.verification(state.out(), v)
    if v.sound is False or v.complete is False:
        raise SystemExit(1)  # a violation is a finding, even when the exploration stopped at an error
    if v.errors:
        raise SystemExit(2)
    if not v.ok:
        raise SystemExit(3)  # verify-mapping's own code: no violation within a bound (not proved)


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
    help="Write to this file (default: standard output); never one of the input files, and an existing "
    "file only with --force.",
)
@click.option("--force", is_flag=True, help="Overwrite the file -o names if it exists.")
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
    force: bool = False,
) -> None:
    """Write PROGRAM's Markov chain (a decision process if it has choices) for Storm or PRISM, or as a
    Graphviz graph.

    Labels: "terminated", "stuck", "diverged" (loops for ever without acting) and "unexplored" (when
    --max-states cuts the exploration); the reward structure "actions" counts actions. For example, with Storm:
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
    if output is not None:
        _check_output(output, _input_files(prog), force)
    engine = Engine(prog, exact=exact, representation=representation)
    if stream:
        try:
            _export_stream(state, engine, output, max_states)
        except OSError as exc:
            raise InputError(error("E007", f"cannot write {output}: {exc.strerror or exc}")) from None
        return
    from .output.progress import exploring

    with exploring(state.err, False) as tick:
        chain = explore(engine, max_states=max_states, progress=tick)
    text = do_export(chain, fmt)
    if output is None:
        click.echo(text, nl=not text.endswith("\n"))
    else:
        try:
            with open(output, "w", encoding="utf-8") as f:
                f.write(text)
        except OSError as exc:
            raise InputError(error("E007", f"cannot write {output}: {exc.strerror or exc}")) from None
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
        if output.exists() and not output.is_file():  # a device or a pipe: write to it, never replace it
            with open(output, "w", encoding="utf-8") as f:
                res = stream_drn(engine, f, max_states=max_states, progress=tick)
            state.err().print(f"wrote {output} ({res.states - 3} states, {res.transitions} transitions)")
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


def _input_files(prog: Any) -> list[str]:
    """The files a program was read from: itself, its theory, and its mapping's theories."""
    paths = [prog.path, prog.theory.path]
    if prog.mapping is not None:
        paths += [prog.mapping.path, prog.mapping.high.path, prog.mapping.low.path]
    return [p for p in paths if p]


def _check_output(output: Path, inputs: list[str], force: bool) -> None:
    """Refuse an output file that is an input, an existing file without --force, a folder, or one in a
    folder that does not exist (exit 2), before any work is done."""
    import os

    for p in inputs:
        try:
            same = os.path.samefile(output, p)
        except OSError:
            same = os.path.abspath(output) == os.path.abspath(p)
        if same:
            raise InputError(error("E007", f"will not write over {output}: it is an input file"))
    if output.is_dir():
        raise InputError(error("E007", f"cannot write {output}: it is a folder"))
    folder = output.parent
    if not folder.is_dir():
        raise InputError(error("E007", f"cannot write {output}: there is no folder {folder}"))
    if output.is_file() and not force:
        raise InputError(
            error("E007", f"will not write over {output}: the file exists", hint="add --force to overwrite it")
        )


def entry() -> None:  # pragma: no cover
    from .start import main as start

    start()


if __name__ == "__main__":  # pragma: no cover
    main()
