"""Running a program online: the program chooses the actions, an executor (a robot, a ROS node, a
simulator) performs them and answers with nature's choice (the reading, how far the robot really
moved), and the belief is progressed exactly by what it answered (DESIGN.md 1.2).

The protocol, one JSON object per line in each direction (documented in docs/cli.md):

    dsctl -> executor   {"step": 0, "action": "move", "args": [-1], "nature": ["y"], "text": "move(-1)"}
    executor -> dsctl   {"nature": [0]}                          (the values of the nature parameters)
                        {"error": "the motor is off"}            (the executor cannot do the action)
    dsctl -> executor   {"end": "terminated", "steps": 19}       (then dsctl closes the executor's input)

Values are JSON numbers, strings (symbols, or numbers such as "1/2") or booleans.
"""

from __future__ import annotations

import json
import os
import selectors
import subprocess
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from . import core as C
from .diagnostics import InputError, ModelError, error
from .numbers import Rational, fraction_text, rational, rational_of_text, whole
from .semantics.belief import Belief
from .semantics.engine import Engine
from .semantics.machine import Option

MAX_LINE = 1 << 20  # an answer longer than this is not an answer


@dataclass
class OnlineStep:
    index: int
    action: C.GroundAction
    tag: C.GroundAction | None
    belief: Belief
    events: tuple[str, ...] = ()  # "begin goto(near)", "end goto(near)" before this action


@dataclass
class OnlineRun:
    steps: list[OnlineStep]
    status: str  # "terminated" | "stuck" | "limit" | "failed"
    initial_belief: Belief
    reason: str | None = None
    hl_trace: list[C.GroundAction] = field(default_factory=list)

    @property
    def trace(self) -> list[C.GroundAction]:
        return [s.action for s in self.steps]


class ExecutorError(Exception):
    """The executor answered something dsctl cannot use, or stopped answering."""


def value_json(v: C.Value) -> object:
    if isinstance(v, bool) or isinstance(v, str) or isinstance(v, int):
        return v
    if isinstance(v, Rational):
        return whole(v) if v.denominator == 1 else fraction_text(v)
    return str(v)


def value_from_json(x: object, sort: C.Sort) -> C.Value:
    """A value the executor sent, as a value of ``sort``; ValueError if it is none."""
    v: object
    if isinstance(x, bool) != (sort.kind == "bool"):
        raise ValueError(f"{json.dumps(x)[:60]} is not a value of {sort.describe()}")
    if isinstance(x, bool) or isinstance(x, int):
        v = x
    elif isinstance(x, float):
        v = whole(rational(x))
    elif isinstance(x, str):
        v = x
        if len(x) <= 40 and x.strip().lstrip("-").replace("/", "", 1).replace(".", "", 1).isdigit():
            v = whole(rational_of_text(x))
    else:
        raise ValueError(f"{json.dumps(x)[:60]} is not a value")
    if v not in sort:
        raise ValueError(f"{C.format_value(v) if not isinstance(v, str) else v} is not a value of {sort.describe()}")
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
        raise ExecutorError(f"the answer is not a JSON object: {json.dumps(reply)[:80]}")
    if "error" in reply:
        raise ExecutorError(f"the executor could not do {opt.describe()}: {str(reply['error'])[:200]}")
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


class Executor:
    """A child process spoken to in JSON lines, with a timeout on every answer."""

    def __init__(self, command: Sequence[str] | str, timeout: float):
        import shlex

        argv = shlex.split(command) if isinstance(command, str) else list(command)
        if not argv:
            raise InputError(error("E010", "--executor needs a command"))
        try:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=None, bufsize=0)
        except OSError as exc:
            raise InputError(error("E004", f"cannot start the executor {argv[0]}: {exc.strerror or exc}")) from None
        self.timeout = timeout
        self.buf = b""
        self.sel = selectors.DefaultSelector()
        assert self.proc.stdout is not None
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)

    def send(self, obj: dict[str, object]) -> None:
        assert self.proc.stdin is not None
        try:
            self.proc.stdin.write((json.dumps(obj) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise ExecutorError(self._died("before it was sent the action")) from None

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
            if len(self.buf) > MAX_LINE:
                raise ExecutorError(f"the answer is longer than {MAX_LINE} bytes")
        line, _, self.buf = self.buf.partition(b"\n")
        try:
            return json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as exc:
            shown = line[:80].decode("utf-8", "replace")
            raise ExecutorError(f"the answer is not JSON ({exc}): {shown!r}") from None

    def _died(self, when: str) -> str:
        try:
            code = self.proc.wait(timeout=1)
        except subprocess.TimeoutExpired:
            return f"the executor closed its output {when}"
        return f"the executor exited with status {code} {when}"

    def close(self, end: dict[str, object] | None) -> None:
        try:
            if end is not None and self.proc.poll() is None:
                self.send(end)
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
            self.proc.kill()
            self.proc.wait()
        self.sel.close()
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
        hl.extend(e.hl for e in opt.events if e.kind == "end")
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
        st = OnlineStep(i, a, opt.tag, belief, events)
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


def trace_text(run: OnlineRun, program: str) -> str:
    """The run as a .trace file that ``dsctl explain trace`` reads back."""
    head = f"// an online run of {printable(program)}: {run.status} after {len(run.steps)} actions"
    if run.reason:
        head += f"\n// {printable(run.reason)}"
    body = ", ".join(a.pretty() for a in run.trace)
    return f"{head}\n⟨{body}⟩\n"
