"""``dsctl run --online``: a run whose actions an executor (a robot or a simulator) performs.

What an operator can count on (docs/cli.md, "Robot runs: what is kept, and exit codes"): the
``--trace-out`` file is a complete .trace of the actions answered so far at every moment, and it is
written a last time with how the run ended however it ends (it terminates, gets stuck, the executor
fails or dies, Ctrl-C, SIGTERM, SIGHUP, an error of dsctl's own). Exit status by cause: 0 terminated;
1 stuck, at the action limit, the executor failed or answered something unusable; 2 usage; 70 an
internal error; 128 + the signal's number when a signal stopped it (130 Ctrl-C, 143 SIGTERM, 129
SIGHUP).
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

import click

from .app import EXIT_NO, State, _load_program, check_outputs

_SIGNALS: dict[int, str] = {signal.SIGINT: "Ctrl-C (SIGINT)", signal.SIGTERM: "SIGTERM", signal.SIGHUP: "SIGHUP"}


class Stopped(BaseException):
    """A signal that ends the run (SIGTERM, SIGHUP), raised where the program happens to be, as
    Python raises KeyboardInterrupt for SIGINT."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _stop(signum: int, frame: FrameType | None) -> None:
    raise Stopped(signum)


@contextmanager
def _stopping_signals() -> Iterator[None]:
    """SIGTERM and SIGHUP raise Stopped while inside (unless they are ignored, as under nohup)."""
    old: dict[int, signal._HANDLER] = {}
    try:
        for sig in (signal.SIGTERM, signal.SIGHUP):
            h = signal.getsignal(sig)
            if h is not signal.SIG_IGN:
                old[sig] = h
                signal.signal(sig, _stop)
    except ValueError:  # not the main thread: signals stay as they are
        pass
    try:
        yield
    finally:
        for num, h in old.items():
            signal.signal(num, h)


@contextmanager
def _signals_held() -> Iterator[None]:
    """The signals that stop a run held back while inside (the last write of the trace), delivered
    on leaving."""
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, set(_SIGNALS))
    except (AttributeError, ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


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
    force: bool = False,
) -> None:
    from ..online import split_command

    argv = split_command(executor, state.sources)  # a usage error before any work
    prog, _ = _load_program(state, program, mapping)
    check_outputs(state, force, {"--trace-out": trace_out}, (program, mapping))  # before the executor starts
    with _stopping_signals():
        try:
            _online_loop(state, program, prog, argv, executor, timeout, trace_out, choice, seed, max_actions,
                         as_json, no_refine, exact)  # fmt: skip
        except Stopped as exc:  # a second signal while the run was being closed: the trace is final
            state.err().print(f"stopped by {_SIGNALS[exc.signum]}", markup=False)
            raise SystemExit(128 + exc.signum) from None


def _online_loop(
    state: State,
    program: Path,
    prog: object,
    argv: list[str],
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
    from ..diagnostics import DsctlError
    from ..online import Executor, OnlineRun, OnlineStep, TraceKeeper, printable, run_online
    from ..output import jsonout
    from ..output.render.worlds import belief_inline
    from ..semantics.engine import Engine

    engine = Engine(prog, refine=not no_refine, exact=exact, representation="beliefs")  # type: ignore[arg-type]
    out = state.out()
    keeper = TraceKeeper(trace_out, str(program))
    keeper.write()  # the empty trace: from now on the file always holds the actions so far
    if not as_json:
        out.print(f"online run of {program}, actions performed by: {printable(executor)}", markup=False)

    done: list[OnlineStep] = []

    def step(st: OnlineStep) -> None:
        done.append(st)
        keeper.add(st.action)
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
        out.print(f"{st.index:4}  {st.action.pretty():16}  {belief_inline(st.belief, 4)}", markup=False)

    ex: Executor | None = None
    code: int | None = None
    try:
        ex = Executor(argv, timeout)
        r = run_online(engine, ex, strategy=choice,
                       max_actions=max_actions if max_actions is not None else 1000, seed=seed, on_step=step)  # fmt: skip
    except BaseException as exc:  # however the run ends, the trace is made final and the executor closed
        status, reason, code = _cause(exc, ex.pending if ex is not None else None, len(done))
        r = OnlineRun(done, status, None, reason, [h for st in done for h in st.ended])
        try:
            with _signals_held():
                keeper.finish(status, reason)
        except DsctlError:
            pass  # the trace cannot be written: the file keeps its last complete version
        finally:  # a second signal as the first is delivered still closes the executor
            if ex is not None:
                ex.close({"end": status, "steps": len(done)})
        if code is None:
            raise
    else:
        try:
            with _signals_held():
                keeper.finish(r.status, r.reason)
        finally:
            ex.close({"end": r.status, "steps": len(r.steps)})
    if trace_out is not None:
        state.err().print(f"wrote the trace to {trace_out}", markup=False, highlight=False)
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
    if code is not None:
        raise SystemExit(code)
    if r.status != "terminated":
        raise SystemExit(EXIT_NO)


def _cause(exc: BaseException, pending: dict[str, object] | None, n: int) -> tuple[str, str, int | None]:
    """How an exception ends an online run: its status and reason for the trace, and the exit status
    (None: the exception goes on to the command's error handling, which gives the exit status)."""
    from ..diagnostics import DsctlError

    if isinstance(exc, (KeyboardInterrupt, Stopped)):
        signum = exc.signum if isinstance(exc, Stopped) else int(signal.SIGINT)
        how = f"interrupted by {_SIGNALS[signum]}"
        if pending is not None:
            how += (
                f" while step {pending.get('step')} ({pending.get('text')}) was with the executor: "
                "its outcome is unknown and it is not in the trace"
            )
        return "interrupted", how, 128 + signum
    if isinstance(exc, DsctlError):
        return "failed", str(exc), None
    if isinstance(exc, BrokenPipeError):
        return "failed", "standard output was closed", None
    if isinstance(exc, Exception):
        return "failed", f"internal error of dsctl: {type(exc).__name__}: {exc}", None
    return "failed", f"stopped: {type(exc).__name__}", None
