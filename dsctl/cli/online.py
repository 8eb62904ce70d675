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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import TYPE_CHECKING

from ..output.views import online_end_view, online_head_view, online_step_view
from .app import EXIT_NO, Outputs, State, _load_program, check_outputs, emit

if TYPE_CHECKING:
    from ..core import ProgramDef
    from ..online import OnlineRun, OnlineStep, TraceKeeper
    from ..semantics.engine import Engine
    from .run import RunOptions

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


def _run_online(state: State, opts: RunOptions) -> None:
    from ..online import split_command

    assert opts.executor is not None  # (the exclusions make --online and --executor go together)
    argv = split_command(opts.executor, state.sources)  # a usage error before any work
    prog, _ = _load_program(state, opts.program, opts.mapping)
    check_outputs(
        state, opts.force, {"--trace-out": opts.trace_out}, (opts.program, opts.mapping)
    )  # before the executor starts
    with _stopping_signals():
        try:
            _online_loop(state, opts, prog, argv)
        except Stopped as exc:  # a second signal while the run was being closed: the trace is final
            state.err().print(f"stopped by {_SIGNALS[exc.signum]}", markup=False)
            raise SystemExit(128 + exc.signum) from None


def _online_loop(state: State, opts: RunOptions, prog: ProgramDef, argv: list[str]) -> None:
    """The run, shown as it goes (each step, then how it ended) and kept in --trace-out."""
    from ..online import TraceKeeper, printable
    from ..semantics.engine import Engine

    assert opts.executor is not None
    engine = Engine(prog, refine=not opts.no_refine, exact=opts.exact, representation="beliefs")
    out = state.out()
    outputs = Outputs(as_json=opts.as_json)
    keeper = TraceKeeper(opts.trace_out, str(opts.program))
    keeper.write()  # the empty trace: from now on the file always holds the actions so far
    emit(state, online_head_view(str(opts.program), opts.executor, printable), outputs, out)

    done: list[OnlineStep] = []

    def step(st: OnlineStep) -> None:
        done.append(st)
        keeper.add(st.action)
        emit(state, online_step_view(st), outputs, out)

    r, code = _perform(engine, opts, argv, keeper, done, step)
    if opts.trace_out is not None:
        state.err().print(f"wrote the trace to {opts.trace_out}", markup=False, highlight=False)
    emit(state, online_end_view(r, engine.mapping is not None, printable), outputs, out)
    if code is not None:
        raise SystemExit(code)
    if r.status != "terminated":
        raise SystemExit(EXIT_NO)


def _perform(
    engine: Engine,
    opts: RunOptions,
    argv: list[str],
    keeper: TraceKeeper,
    done: list[OnlineStep],
    step: Callable[[OnlineStep], None],
) -> tuple[OnlineRun, int | None]:
    """The run with the executor, and the exit status it forces (a signal's; None: by its status).
    However it ends, the trace is made final and the executor closed; an exception that is not a
    signal goes on, after that, to the command's error handling."""
    from ..diagnostics import DsctlError
    from ..online import Executor, OnlineRun, run_online

    ex: Executor | None = None
    try:
        ex = Executor(argv, opts.timeout)
        max_actions = opts.max_actions if opts.max_actions is not None else 1000
        r = run_online(engine, ex, strategy=opts.choice, max_actions=max_actions, seed=opts.seed, on_step=step)
    except BaseException as exc:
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
        return r, code
    try:
        with _signals_held():
            keeper.finish(r.status, r.reason)
    finally:
        ex.close({"end": r.status, "steps": len(r.steps)})
    return r, None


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
