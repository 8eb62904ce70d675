"""Seeded Monte-Carlo runs of a program against a true world (DESIGN.md 2, sampling)."""

from __future__ import annotations

import random
import weakref
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Union

from .. import core as C
from ..diagnostics import ModelError
from ..numbers import ZERO, Rational
from ..semantics.belief import Belief
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Event, Option
from ..semantics.world import World

if TYPE_CHECKING:  # pragma: no cover
    from .confidence import Estimate
    from .misread import Misreads, RunMisread
    from .shards import Intervals

Number = Union[Rational, float]
STRATEGIES = ("random", "first", "last")


@dataclass
class Step:
    """One action of a run: the ground action nature picked, what the agent believed afterwards, and
    the true world afterwards."""

    index: int
    action: C.GroundAction
    agent_action: str
    likelihood: Rational
    tag: C.GroundAction | None
    events: tuple[Event, ...]
    belief: Belief
    world: World
    hl_state: World | None = None


RunStatus = Literal["terminated", "stuck", "diverged", "limit"]


@dataclass
class Run:
    """A sampled run: its trace, status and probability. Status: terminated; stuck (no instance of
    the next action is possible in the true world, or a test fails); diverged (the program loops for
    ever without acting); limit (stopped at the action limit)."""

    initial_world: World
    initial_belief: Belief
    steps: list[Step]
    status: RunStatus
    probability: Number
    reason: str | None = None
    final_events: tuple[Event, ...] = ()
    hl_initial: World | None = None
    hl_final: World | None = None
    notes: list[str] = field(default_factory=list)
    # at the end of a high-level step, z_h's state disagreed with the true world on a mapped atom
    misreads: list[RunMisread] = field(default_factory=list)

    def __repr__(self) -> str:
        return (
            f"Run({self.status} after {len(self.steps)} actions, probability {self.probability:.4g}: "
            f"{_short_trace([a.pretty() for a in self.trace])})"
        )

    @property
    def trace(self) -> list[C.GroundAction]:
        return [s.action for s in self.steps]

    def hl_trace(self) -> list[C.GroundAction]:
        """The high-level actions that completed, in order."""
        out = []
        for ev in [e for s in self.steps for e in s.events] + list(self.final_events):
            if ev.kind == "end":
                out.append(ev.hl)
        return out


def _short_trace(actions: Sequence[str], n: int = 6) -> str:
    shown = ", ".join(actions[:n])
    return f"⟨{shown}{', …' if len(actions) > n else ''}⟩"


def choose(options: list[Option], strategy: str, rng: random.Random) -> Option:
    if strategy == "first" or len(options) == 1:
        return options[0]
    if strategy == "last":
        return options[-1]
    return options[rng.randrange(len(options))]


def draw(pairs: Sequence[tuple[object, Rational]], rng: random.Random) -> object:
    r = rng.random()
    acc = 0.0
    for x, p in pairs:
        acc += float(p)
        if r < acc:
            return x
    return pairs[-1][0]


def sample_run(
    engine: Engine,
    rng: random.Random,
    *,
    world: World | None = None,
    strategy: str = "random",
    max_actions: int = 1000,
    keep_beliefs: bool = True,
    progress: Callable[[int], None] | None = None,
) -> Run:
    """One run. The true initial world is drawn from the initial belief unless given. ``progress``
    is told the number of actions after each one (a belief over many worlds takes a while)."""
    b0w = engine.initial_worlds()
    if world is None:
        world = draw(b0w, rng)  # type: ignore[assignment]
    assert world is not None
    p0 = next((p for w, p in b0w if w is world), ZERO)
    belief = engine.initial_belief(support_only=not keep_beliefs and engine.machine.support_decidable)
    b_init = belief
    prob: Number = p0 if engine.exact else float(p0)
    config = engine.machine.initial()
    steps: list[Step] = []
    s_h = engine.hl_initial()
    hl0 = s_h
    w = world
    status: RunStatus = "limit"
    reason = None
    final_events: tuple[Event, ...] = ()
    notes: list[str] = []
    misreads: list[RunMisread] = []
    judge = _judge(engine)

    def hl_events(events: tuple[Event, ...], s_h: World | None) -> World | None:
        # the events come before the option's action: the true world is still w
        return _hl_events(engine, events, s_h, notes, len(steps), judge, w, misreads)

    try:
        while True:
            opts, blocked = engine.options(config, belief)
            if not opts:
                loops = [bl for bl in blocked if bl.loops]
                status = "diverged" if loops else "stuck"  # loops for ever without acting, or a test fails
                reason = (loops or blocked)[0].reason if blocked else "the program cannot continue"
                break
            opt = choose(opts, strategy, rng)
            if opt.final:
                status = "terminated"
                final_events = opt.events
                s_h = hl_events(opt.events, s_h)
                break
            if len(steps) >= max_actions:
                status = "limit"
                break
            nat = engine.nature(opt, w)
            if not nat:
                status = "stuck"
                reason = f"{opt.describe()} is not possible in the true world {w}"
                break
            a, lik = engine.draw_nature(nat, rng)
            s_h = hl_events(opt.events, s_h)
            try:
                belief = engine.progress(belief, a)
            except ModelError as exc:
                raise with_step(exc, len(steps), a.pretty()) from None
            prob = prob * (lik if engine.exact else float(lik))
            w = engine.model.do(a, w)
            steps.append(Step(len(steps), a, engine.describe(opt), lik, opt.tag, opt.events, belief, w, s_h))
            if progress is not None:
                progress(len(steps))
            config = opt.next
    except ModelError as exc:
        if any(c.startswith("at step ") for d in exc.diagnostics for c in d.context):
            raise
        raise with_step(exc, len(steps)) from None
    return Run(world, b_init, steps, status, prob, reason, final_events, hl0, s_h, notes, misreads)


def _judge(engine: Engine) -> Misreads | None:
    """The misreadings of the engine's mapping, one judge per engine (its judgements are kept)."""
    if engine.mapping is None or engine.hl_model is None:
        return None
    from .misread import Misreads

    got = _JUDGES.get(engine)
    if got is None:
        got = _JUDGES[engine] = Misreads(engine.mapping, engine.model)
    return got


_JUDGES: weakref.WeakKeyDictionary[Engine, Misreads] = weakref.WeakKeyDictionary()


def _hl_events(
    engine: Engine,
    events: tuple[Event, ...],
    s_h: World | None,
    notes: list[str],
    index: int,
    judge: Misreads | None = None,
    w: World | None = None,
    misreads: list[RunMisread] | None = None,
) -> World | None:
    """z_h's state after the high-level events, with a note for a high-level action that is not
    possible there, and (given a judge, the true world and a list) each misreading at an end."""
    if s_h is None:
        return None
    for ev in events:
        if ev.kind == "begin" and not engine.hl_poss(ev.hl, s_h):
            notes.append(f"before step {index}: {ev.hl.pretty()} is not possible at the high level in {s_h}")
        if ev.kind == "end":
            s_h = engine.hl_do(ev.hl, s_h)
            if judge is not None and w is not None and misreads is not None:
                from .misread import RunMisread

                misreads.extend(RunMisread(ev.hl, index, atom.name, z) for atom, z in judge.of(s_h, w))
    return s_h


@dataclass
class SampleSummary:
    """Many runs, aggregated."""

    runs: int
    seed: int | None
    status: Counter[str]
    lengths: Counter[int]
    traces: Counter[tuple[str, ...]]
    hl_traces: Counter[tuple[str, ...]]
    representation: str
    outcomes: list[tuple[int, str, Number]] = field(default_factory=list)  # (trace id, status, probability)
    trace_ids: list[tuple[str, ...]] = field(default_factory=list)  # the distinct traces, by first occurrence
    intervals: Intervals | None = None  # confidence intervals: only for runs seeded one by one (analysis.shards)
    # runs in which z_h misread the true world at the end of some high-level step (None: no mapping)
    misread_runs: int | None = None

    def misread_frequency(self) -> Estimate | None:
        """The share of runs with a misreading, with its 95% (Wilson) interval; None without a mapping."""
        if self.misread_runs is None:
            return None
        from .confidence import wilson

        return wilson(self.misread_runs, self.runs)

    def __repr__(self) -> str:
        """A summary, never every run: the outcomes, the mean length and the most frequent trace."""
        st = ", ".join(f"{k} {v}" for k, v in sorted(self.status.items()) if v)
        top = self.traces.most_common(1)
        common = f", most frequent trace ({top[0][1]} runs): {_short_trace(top[0][0])}" if top else ""
        return (
            f"SampleSummary({self.runs} runs, seed {self.seed}: {st}; mean length {self.mean_length():.2f}, "
            f"{len(self.traces)} distinct traces{common})"
        )

    @property
    def termination_rate(self) -> float:
        return self.status["terminated"] / self.runs if self.runs else 0.0

    def mean_length(self) -> float:
        return sum(k * v for k, v in self.lengths.items()) / self.runs if self.runs else 0.0


def sample_many(
    engine: Engine,
    n: int,
    seed: int | None,
    *,
    world: World | None = None,
    strategy: str = "random",
    max_actions: int = 1000,
    progress: Callable[[int], None] | None = None,
) -> SampleSummary:
    """``n`` runs with one random generator; beliefs kept only as far as the conditions need them."""
    rng = random.Random(seed)
    status: Counter[str] = Counter()
    lengths: Counter[int] = Counter()
    traces: Counter[tuple[str, ...]] = Counter()
    hl: Counter[tuple[str, ...]] = Counter()
    keep = not engine.machine.support_decidable
    ids: dict[tuple[str, ...], int] = {}
    outcomes: list[tuple[int, str, Number]] = []
    misread = 0
    for i in range(n):
        run = sample_run(engine, rng, world=world, strategy=strategy, max_actions=max_actions, keep_beliefs=keep)
        status[run.status] += 1
        lengths[len(run.steps)] += 1
        tr = tuple(str(a) for a in run.trace)
        traces[tr] += 1
        outcomes.append((ids.setdefault(tr, len(ids)), run.status, run.probability))
        if engine.mapping is not None:
            hl[tuple(str(a) for a in run.hl_trace())] += 1
            misread += bool(run.misreads)
        if progress is not None:
            progress(i + 1)
    rep = "support" if not keep else "beliefs"
    s = SampleSummary(n, seed, status, lengths, traces, hl, rep, outcomes, list(ids))
    s.misread_runs = misread if engine.mapping is not None and engine.hl_model is not None else None
    return s
