"""Running a program online: the program chooses the actions, an executor (a robot, a ROS node, a
simulator) performs them and answers with nature's choice (the reading, how far the robot really
moved), and the belief is progressed exactly by what it answered (DESIGN.md 1.2).

The protocol, one JSON object per line in each direction (documented in docs/cli.md):

    dsctl -> executor   {"step": 0, "action": "move", "args": [-1], "nature": ["y"], "text": "move(-1)"}
    executor -> dsctl   {"nature": [0]}                          (the values of the nature parameters)
                        {"error": "the motor is off"}            (the executor cannot do the action)
    dsctl -> executor   {"end": "terminated", "steps": 19}       (then dsctl closes the executor's input)

Values are JSON numbers, strings (symbols, or numbers such as "1/2") or booleans. Every value is
checked before it is used: a number that is not finite (``Infinity``, ``NaN``, ``1e400``), has more
than MAX_DIGITS digits or lies outside its sort ends the run with an error naming the step.

The executor is hostile input too: its answers are read with a timeout and at most MAX_LINE bytes
each, and dsctl's writes to it never block (an executor that stops reading is an error after the
timeout, not a hang).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import selectors
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType

from . import core as C
from .diagnostics import InputError, ModelError, error
from .lang.syntax import Span
from .numbers import Rational, fraction_text, rational, rational_of_text, whole
from .semantics.belief import Belief
from .semantics.engine import Engine
from .semantics.machine import Option
from .sources import SourceMap

MAX_LINE = 1 << 20  # an answer longer than this is not an answer
MAX_DIGITS = 1000  # a number in an answer with more digits than this is refused, unread
MAX_NESTING = 200  # an answer nested deeper than this (lists in lists) is refused


@dataclass
class OnlineStep:
    index: int
    action: C.GroundAction
    tag: C.GroundAction | None
    belief: Belief
    events: tuple[str, ...] = ()  # "begin goto(near)", "end goto(near)" before this action
    ended: tuple[C.GroundAction, ...] = ()  # the high-level actions that ended before this action


@dataclass
class OnlineRun:
    steps: list[OnlineStep]
    status: str  # "terminated" | "stuck" | "limit" | "failed" | "interrupted"
    initial_belief: Belief | None  # None for a run that an interrupt or an error ended
    reason: str | None = None
    hl_trace: list[C.GroundAction] = field(default_factory=list)

    @property
    def trace(self) -> list[C.GroundAction]:
        return [s.action for s in self.steps]


class ExecutorError(Exception):
    """The executor answered something dsctl cannot use, or stopped answering or reading."""


class BadNumber:
    """A number in an answer that dsctl will not use, kept as its text: ``Infinity``, ``NaN``,
    ``1e400`` (not finite), or one with more than MAX_DIGITS digits (never converted)."""

    def __init__(self, text: str, why: str):
        self.text = text[:40] + ("…" if len(text) > 40 else "")
        self.why = why

    def __str__(self) -> str:
        return self.text

    __repr__ = __str__


def _float(text: str) -> float | BadNumber:
    if len(text) > MAX_DIGITS:
        return BadNumber(text, f"has more than {MAX_DIGITS} digits")
    x = float(text)
    return x if math.isfinite(x) else BadNumber(text, "is not a finite number")


def _int(text: str) -> int | BadNumber:
    if len(text) > MAX_DIGITS:
        return BadNumber(text, f"has more than {MAX_DIGITS} digits")
    return int(text)


def _constant(text: str) -> BadNumber:  # NaN, Infinity, -Infinity: JSON has no such numbers
    return BadNumber(text, "is not a finite number")


def loads(text: str) -> object:
    """JSON as an executor sends it (or a simulator reads it), without trusting it: numbers that are
    not finite or too long become BadNumber (never a float inf or a slow conversion), and nesting
    deeper than MAX_NESTING is a ValueError."""
    old = sys.getrecursionlimit()
    # the decoder recurses once per level: a low limit bounds the nesting (and the stack)
    sys.setrecursionlimit(MAX_NESTING + _depth() + 5)  # json.loads, decode, raw_decode and the scanner
    try:
        return json.loads(text, parse_float=_float, parse_int=_int, parse_constant=_constant)
    except RecursionError:
        raise ValueError(f"it is nested more than {MAX_NESTING} levels deep") from None
    finally:
        sys.setrecursionlimit(old)


def _depth() -> int:
    n: int = 0
    f: FrameType | None = sys._getframe()
    while f is not None:
        n, f = n + 1, f.f_back
    return n


def shown(x: object, n: int = 60) -> str:
    """A short text of a JSON value from an executor, for a message (containers are only named)."""
    if isinstance(x, list):
        return "a list"
    if isinstance(x, dict):
        return "an object"
    if isinstance(x, BadNumber):
        return x.text
    return json.dumps(x)[:n]


def value_json(v: C.Value) -> object:
    if isinstance(v, bool) or isinstance(v, str) or isinstance(v, int):
        return v
    if isinstance(v, Rational):
        return whole(v) if v.denominator == 1 else fraction_text(v)
    return str(v)


def value_from_json(x: object, sort: C.Sort) -> C.Value:
    """A value the executor sent, as a value of ``sort``; ValueError if it is none."""
    v: object
    if isinstance(x, BadNumber):
        raise ValueError(f"{x.text} {x.why}")
    if isinstance(x, float) and not math.isfinite(x):
        raise ValueError(f"{x} is not a finite number")
    if isinstance(x, bool) != (sort.kind == "bool"):
        raise ValueError(f"{shown(x)} is not a value of {sort.describe()}")
    if isinstance(x, bool) or isinstance(x, int):
        v = x
    elif isinstance(x, float):
        v = whole(rational(x))
    elif isinstance(x, str):
        v = x
        if len(x) <= 40 and x.strip().lstrip("-").replace("/", "", 1).replace(".", "", 1).isdigit():
            v = whole(rational_of_text(x))
    else:
        raise ValueError(f"{shown(x)} is not a value")
    if v not in sort:
        raise ValueError(
            f"{C.format_value(v) if not isinstance(v, str) else shown(v)} is not a value of {sort.describe()}"
        )
    return v


def action_message(index: int, opt: Option) -> dict[str, object]:
    assert opt.action is not None
    return {
        "step": index,
        "action": opt.action.name,
        "args": [value_json(v) for v in opt.args],
        "nature": [p.name or f"#{i + 1}" for i, p in enumerate(opt.action.nature_params)],
        "text": opt.describe(),
    }


def ground_reply(engine: Engine, opt: Option, reply: object) -> C.GroundAction:
    """The ground action the executor's reply names; ExecutorError when it names none."""
    act = opt.action
    assert act is not None
    if not isinstance(reply, dict):
        raise ExecutorError(f"the answer is not a JSON object: {shown(reply, 80)}")
    if "error" in reply:
        why = reply["error"]
        raise ExecutorError(
            f"the executor could not do {opt.describe()}: {why[:200] if isinstance(why, str) else shown(why)}"
        )
    nat = reply.get("nature")
    if not isinstance(nat, list):
        raise ExecutorError('the answer has no "nature" list (the values of the nature parameters)')
    want = act.nature_params
    if len(nat) != len(want):
        raise ExecutorError(
            f"{act.name} has {len(want)} nature parameter(s) ({act.signature()}); the answer gives {len(nat)}"
        )
    it = iter(nat)
    agent = iter(opt.args)
    args: list[C.Value] = []
    for p in act.params:
        if p.nature:
            try:
                args.append(value_from_json(next(it), p.sort))
            except ValueError as exc:
                raise ExecutorError(f"nature parameter {p.name or ''} of {act.name}: {exc}") from None
        else:
            args.append(next(agent))
    return engine.model.ground(act, tuple(args))


def _open_quote(command: str) -> tuple[int, str] | None:
    """Where ``command`` (split as a POSIX shell would, without running one) has a quote that is
    never closed, or a backslash with nothing after it: its index and what it is."""
    quote, start, i = "", 0, 0
    while i < len(command):
        c = command[i]
        if quote == "'":
            quote = "" if c == "'" else quote
        elif c == "\\":
            if i + 1 == len(command):
                return i, "a backslash with nothing after it"
            i += 1
        elif quote == '"':
            quote = "" if c == '"' else quote
        elif c in "'\"":
            quote, start = c, i
        i += 1
    return (start, f"a quote {quote} that is never closed") if quote else None


def split_command(command: str, sources: SourceMap | None = None) -> list[str]:
    """``--executor``'s text as a command and its arguments (split like a shell command line, never
    run through a shell); a located usage error (E010) when it cannot be split or is empty."""
    import shlex

    path = "<--executor>"
    try:
        argv = shlex.split(command)
    except ValueError as exc:
        if sources is not None:
            sources.add(path, command)
        where = _open_quote(command)
        at, what = where if where is not None else (0, str(exc).lower())
        span = Span(path, 1, at + 1, 1, at + 2, at, at + 1)
        raise InputError(
            error(
                "E010",
                f"--executor cannot be split into a command and its arguments: it has {what}",
                span,
                hint="quote and escape as in a shell: --executor 'python3 robot.py --name \"my robot\"'",
            )
        ) from None
    if not argv:
        raise InputError(error("E010", "--executor needs a command"))
    return argv


class Executor:
    """A child process spoken to in JSON lines: every answer read within ``timeout`` seconds, every
    message written within ``timeout`` seconds (never a blocking write: an executor that stops
    reading its input fills the pipe, and dsctl must not wait for it for ever)."""

    def __init__(self, command: Sequence[str] | str, timeout: float, sources: SourceMap | None = None):
        argv = split_command(command, sources) if isinstance(command, str) else list(command)
        if not argv:
            raise InputError(error("E010", "--executor needs a command"))
        try:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=None, bufsize=0)
        except OSError as exc:
            raise InputError(error("E004", f"cannot start the executor {argv[0]}: {exc.strerror or exc}")) from None
        self.timeout = timeout
        self.buf = b""
        self.pending: dict[str, object] | None = None  # the action sent and not (yet) answered
        assert self.proc.stdin is not None and self.proc.stdout is not None
        os.set_blocking(self.proc.stdin.fileno(), False)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        self.wsel = selectors.DefaultSelector()
        self.wsel.register(self.proc.stdin, selectors.EVENT_WRITE)

    def send(self, obj: dict[str, object], timeout: float | None = None) -> None:
        """Write one message; ExecutorError if the executor has gone, or has not taken it within
        ``timeout`` seconds (default: the executor's timeout)."""
        assert self.proc.stdin is not None
        wait = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + wait
        fd = self.proc.stdin.fileno()
        data = memoryview((json.dumps(obj) + "\n").encode())
        while data:
            try:
                data = data[os.write(fd, data) :]
            except BlockingIOError:
                pass
            except OSError:  # BrokenPipeError: the executor closed its input or exited
                raise ExecutorError(self._died("before it was sent the action")) from None
            if data:
                left = deadline - time.monotonic()
                if left <= 0 or not self.wsel.select(left):
                    raise ExecutorError(f"the executor did not read its input within {wait:g} s")
        if "step" in obj:
            self.pending = obj

    def receive(self) -> object:
        deadline = time.monotonic() + self.timeout
        assert self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        while b"\n" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0 or not self.sel.select(left):
                raise ExecutorError(f"no answer within {self.timeout:g} s")
            chunk = os.read(fd, 65536)
            if not chunk:
                raise ExecutorError(self._died("without answering"))
            self.buf += chunk
            if len(self.buf) > MAX_LINE and b"\n" not in self.buf[: MAX_LINE + 1]:
                raise ExecutorError(f"the answer is longer than {MAX_LINE} bytes")
        line, _, self.buf = self.buf.partition(b"\n")
        if len(line) > MAX_LINE:
            raise ExecutorError(f"the answer is longer than {MAX_LINE} bytes")
        try:
            reply = loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            shown = line[:80].decode("utf-8", "replace")
            raise ExecutorError(f"the answer is not JSON ({exc}): {shown!r}") from None
        self.pending = None
        return reply

    def _died(self, when: str) -> str:
        try:
            code = self.proc.wait(timeout=1)
        except subprocess.TimeoutExpired:
            return f"the executor closed its {'input' if 'sent' in when else 'output'} {when}"
        return f"the executor exited with status {code} {when}"

    def close(self, end: dict[str, object] | None) -> None:
        """Say the run is over (``end``, when the executor still runs and reads), close its input, and
        give it ``min(timeout, 5)`` seconds to exit before it is killed; never raises for the executor."""
        try:
            if end is not None and self.proc.poll() is None:
                self.send(end, min(self.timeout, 1.0))
        except ExecutorError:
            pass
        try:
            if self.proc.stdin is not None:
                self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=min(self.timeout, 5))
        except subprocess.TimeoutExpired:
            pass
        finally:  # also when a second Ctrl-C comes while waiting: no executor is left behind
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
            self.sel.close()
            self.wsel.close()
            if self.proc.stdout is not None:
                self.proc.stdout.close()


def run_online(
    engine: Engine,
    executor: Executor,
    *,
    strategy: str = "first",
    max_actions: int = 1000,
    seed: int | None = None,
    on_step: Callable[[OnlineStep], None] | None = None,
) -> OnlineRun:
    """Run the program against ``executor``. Never raises for what the executor does: a failure
    ends the run with status "failed" and a reason naming the step (the steps so far are kept)."""
    import random

    from .analysis.sampling import choose

    rng = random.Random(seed)
    belief = engine.initial_belief(support_only=False)
    b0 = belief
    config = engine.machine.initial()
    steps: list[OnlineStep] = []
    hl: list[C.GroundAction] = []
    status, reason = "limit", None
    while True:
        opts, blocked = engine.options(config, belief)
        if not opts:
            status = "stuck"
            reason = blocked[0].reason if blocked else "the program cannot continue"
            break
        opt = choose(opts, strategy, rng)
        events = tuple(f"{e.kind} {e.hl.pretty()}" for e in opt.events)
        ended = tuple(e.hl for e in opt.events if e.kind == "end")
        hl.extend(ended)
        if opt.final:
            status = "terminated"
            break
        if len(steps) >= max_actions:
            break
        i = len(steps)
        try:
            executor.send(action_message(i, opt))
            a = ground_reply(engine, opt, executor.receive())
        except ExecutorError as exc:
            status, reason = "failed", f"step {i} ({opt.describe()}): {exc}"
            break
        why = impossible(engine, belief, opt, a)
        if why is not None:
            status, reason = "failed", f"step {i} ({opt.describe()}): the executor answered {a.pretty()}, {why}"
            break
        try:
            belief = engine.progress(belief, a)
        except ModelError as exc:
            status, reason = (
                "failed",
                f"step {i} ({a.pretty()}): {exc.diagnostics[0].message if exc.diagnostics else exc}",
            )
            break
        st = OnlineStep(i, a, opt.tag, belief, events, ended)
        steps.append(st)
        if on_step is not None:
            on_step(st)
        config = opt.next
    return OnlineRun(steps, status, b0, reason, hl)


def impossible(engine: Engine, b: Belief, opt: Option, a: C.GroundAction) -> str | None:
    """Why the theory rules out the answer ``a``: it must be possible, with positive likelihood, in
    some world the agent considers possible (else no world explains what the robot reported)."""
    assert opt.action is not None
    for w in b.support:
        if any(g == a for g, _ in engine.nature(opt, w)):
            return None
    shown = ", ".join(", ".join(w.atom_list()) or "{}" for w in b.worlds()[:4])
    more = " …" if len(b.support) > 4 else ""
    return (
        f"which the theory makes impossible: it is not possible, or has likelihood 0, in every world the "
        f"agent considers possible ({shown}{more})"
    )


def printable(s: str) -> str:
    """``s`` with control characters (newlines, escape sequences) written as escapes: what an executor
    says must not reach a terminal or a comment line as anything but text."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in s)


def trace_file_text(actions: Sequence[str], program: str, status: str, reason: str | None) -> str:
    """A .trace file of ``actions`` (as the trace shows them) that ``dsctl explain trace`` reads back:
    a comment saying how the run stands (``running`` while it goes on), the reason on a second
    comment line, then the trace."""
    n = len(actions)
    counted = f"{n} action{'s' if n != 1 else ''}"
    if status == "running":
        head = f"// an online run of {printable(program)}: running, {counted} so far"
    else:
        head = f"// an online run of {printable(program)}: {status} after {counted}"
    if reason:
        head += f"\n// {printable(reason)}"
    return f"{head}\n⟨{', '.join(actions)}⟩\n"


def _replaceable(path: Path) -> Path | None:
    """The regular file (or the name of one to come) that ``path`` names, to be replaced by renames;
    None for a target that must be written in place: a device, a pipe, and any name in /dev or /proc
    (``/dev/stdout`` is a link to whatever standard output is, and must stay one)."""
    real = os.path.realpath(path)
    if any(x == d or x.startswith(d + "/") for x in (os.path.abspath(path), real) for d in ("/dev", "/proc")):
        return None
    target = Path(real)
    return target if target.is_file() or not target.exists() else None


class TraceKeeper:
    """The ``--trace-out`` file of an online run, kept true at every moment: written (empty) before
    the first action, replaced whole after every action (write_atomic: a temporary file, flushed to
    disk, renamed over the target, so that a reader, a crash, Ctrl-C, SIGKILL or a power cut finds the
    last complete version, never half a file), and written a last time with how the run ended.
    A symbolic link is followed (the file it names is replaced, the link stays). A target that is
    not a regular file (``/dev/stdout``, a pipe) cannot be replaced: it is written once, in place, at
    the end. Without a path it does nothing."""

    def __init__(self, path: Path | None, program: str):
        self.path = path
        self.program = program
        self.actions: list[str] = []  # as the trace shows them
        self.target = _replaceable(path) if path is not None else None

    def write(self, status: str = "running", reason: str | None = None) -> None:
        if self.path is None or (status == "running" and self.target is None):
            return
        from .output.writing import write_atomic

        text = trace_file_text(self.actions, self.program, status, reason)
        try:
            if self.target is not None:
                with _stops_held():  # a stop arriving mid-write comes after it: no temporary file is left
                    write_atomic(self.target, text)
            else:  # appended: /dev/stdout may be a file that the shell opened, and must not be truncated
                with open(self.path, "a", encoding="utf-8") as f:
                    f.write(text)
        except OSError as exc:
            raise InputError(error("E003", f"cannot write {self.path}: {exc.strerror or exc}")) from None

    def add(self, a: C.GroundAction) -> None:
        self.actions.append(a.pretty())
        self.write()

    def finish(self, status: str, reason: str | None) -> None:
        self.write(status, reason)


@contextlib.contextmanager
def _stops_held() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP held back while inside, delivered on leaving (where the platform
    can block signals; elsewhere, and outside the main thread, nothing is held)."""
    stops = {signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", signal.SIGTERM)}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    except (AttributeError, ValueError, OSError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
