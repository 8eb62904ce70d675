"""Monitoring a robot as it acts: actions with their outcomes arrive one at a time; after each, the
belief, what the program would do next and why, the high-level actions begun and ended, and the
first step that no run of the program allows, with the reason. The same judgement as
:func:`dsctl.analysis.explain.explain_trace` (the tests hold the two against each other), made
incrementally: each step costs the same, however long the trace already is."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union

from .. import core as C
from ..diagnostics import ModelError
from ..numbers import Rational, one_of, zero_of
from ..semantics.belief import Belief
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Config, Event
from ..semantics.model import Model, World
from .explain.reasons import Alternative, DecisionReason, alternative, decisions, likelihoods, weighed
from .explain.result import Failure
from .misread import Misreads, RunMisread

Num = Union[Rational, float]


@dataclass
class MonitorStep:
    index: int
    action: C.GroundAction
    belief: Belief | None  # after the action (None when the step failed)
    hl_events: list[str] = field(default_factory=list)  # "begin goto(near)", "end goto(near)"
    hl_action: str | None = None
    next_steps: list[Alternative] = field(default_factory=list)
    why: list[DecisionReason] = field(default_factory=list)
    failure: Failure | None = None
    unexplained: Failure | None = None  # no refinement explains the step (a low-level program with a mapping)
    # at the end of a high-level step (before this action), z_h disagreed with the actual world on a
    # mapped atom (judged only where the trace determines the actual world)
    misreads: list[RunMisread] = field(default_factory=list)


@dataclass
class MonitorEnd:
    status: str  # "complete" | "incomplete" | "impossible"
    steps: int
    hl_events: list[str] = field(default_factory=list)
    next_steps: list[Alternative] = field(default_factory=list)
    failure: Failure | None = None
    misreads: list[RunMisread] = field(default_factory=list)  # at the end of the run's last high-level steps


class _Reader:
    """One program followed along the trace: the configurations it can be in (with the high-level
    events of one way of getting there)."""

    def __init__(self, engine: Engine):
        self.engine = engine
        self.layer: dict[Config, tuple[str, ...]] = {engine.machine.initial(): ()}
        self.events: tuple[Event, ...] = ()  # the events of the last step followed (or of ending)

    def advance(self, a: C.GroundAction, b: Belief) -> tuple[list[str], str | None, list[str]] | None:
        """Follow ``a`` (decided against the belief ``b`` before it): the new high-level events and the
        high-level action ``a`` belongs to; None, with what it would do instead, when no configuration
        allows ``a``."""
        agent = self.engine.model.agent_args(a)
        nxt: dict[Config, tuple[str, ...]] = {}
        events: list[str] | None = None
        tag: str | None = None
        self.expected: list[Alternative] = []
        for cfg in self.layer:
            opts, blk = self.engine.options(cfg, b)
            for o in opts:
                if not o.final and o.action is not None and o.action.name == a.name and o.args == agent:
                    evs = tuple(f"{e.kind} {e.hl.pretty()}" for e in o.events)
                    if o.next not in nxt:
                        nxt[o.next] = self.layer[cfg] + evs
                    if events is None:
                        events, tag = list(evs), o.tag.pretty() if o.tag is not None else None
                        self.events = o.events
                else:
                    self.expected.append(alternative(o))
            if not opts:
                self.expected.extend(Alternative("nothing", blocked=(x.reason,)) for x in blk[:1])
        if not nxt:
            return None
        self.layer = nxt
        return events or [], tag, []

    def options_now(self, b: Belief) -> tuple[list[Alternative], bool, list[str]]:
        """What the program would do next, whether it may end here, and the events of ending."""
        out: list[Alternative] = []
        final = False
        end_events: list[str] = []
        self.events = ()
        for cfg in self.layer:
            opts, blk = self.engine.options(cfg, b)
            for o in opts:
                out.append(alternative(o))
                if o.final and not final:
                    final = True
                    end_events = [f"{e.kind} {e.hl.pretty()}" for e in o.events]
                    self.events = o.events
            if not opts:
                out.extend(Alternative("nothing", blocked=(x.reason,)) for x in blk[:1])
        return list(dict.fromkeys(out)), final, end_events


class Monitor:
    """Feed it the actions of a run one at a time (:meth:`step`), then :meth:`end`."""

    def __init__(self, engine: Engine, model: Model, segmenter: Engine | None = None):
        self.engine = engine
        self.model = model
        self.exact = engine.exact
        self.belief = Belief.initial(model, exact=engine.exact)
        self.program = _Reader(engine)
        self.segmenter = _Reader(segmenter) if segmenter is not None else None
        self.worlds: dict[World, Num] = {w: (p if self.exact else float(p)) for w, p in model.initial_belief()}
        self.index = 0
        self.failure: Failure | None = None
        self.probability: Num = one_of(self.exact)
        # z_h's state, followed through the high-level actions that end, to find misreadings
        hl = engine if engine.mapping is not None else segmenter
        self._hl = hl if hl is not None and hl.mapping is not None and hl.hl_model is not None else None
        self.hl_state: World | None = self._hl.hl_initial() if self._hl is not None else None
        self._judge = Misreads(self._hl.mapping, model) if self._hl is not None and self._hl.mapping else None

    def _misreads(self, reader: _Reader | None, events: tuple[Event, ...]) -> list[RunMisread]:
        """Follow z_h through ``events`` (before the next action, or at the end): the misreadings at
        each end, judged in the actual world where the trace so far determines it."""
        if self._hl is None or self._judge is None or self.hl_state is None or reader is None:
            return []
        actual = next(iter(self.worlds)) if len(self.worlds) == 1 else None
        out: list[RunMisread] = []
        for ev in events:
            if ev.kind == "end":
                self.hl_state = self._hl.hl_do(ev.hl, self.hl_state)
                if actual is not None:
                    out.extend(
                        RunMisread(ev.hl, self.index, a.name, z) for a, z in self._judge.of(self.hl_state, actual)
                    )
        return out

    def step(self, a: C.GroundAction) -> MonitorStep:
        if self.failure is not None:
            raise ValueError("the run was already impossible")
        i, b, model = self.index, self.belief, self.model
        st = MonitorStep(i, a, None)
        got = self.program.advance(a, b)
        if got is None:
            st.failure = Failure(
                i,
                "program",
                a,
                instead=list(dict.fromkeys(self.program.expected)),
                decisions=decisions(self.engine, self.program.layer, b),
            )
            self.failure = st.failure
            return st
        st.hl_events, st.hl_action, _ = got
        # where the trace can have happened: the exact actions in each world
        nw: dict[World, Num] = {}
        try:
            for w, p in self.worlds.items():
                if model.poss(a, w):
                    q = model.likelihood(a, w)
                    if q:
                        w2 = model.do(a, w)
                        nw[w2] = nw.get(w2, 0) + p * (q if self.exact else float(q))
            b2 = b.progress(model, a)
        except ModelError as exc:
            if exc.diagnostics and exc.diagnostics[0].code == "E720":
                st.failure = Failure(i, "belief", a, considered=list(weighed(b, b.worlds()[:6])))
                self.failure = st.failure
                return st
            raise with_step(exc, i, a.pretty(), of="trace") from None
        if not nw:
            st.failure = Failure(
                i,
                "likelihood",
                a,
                where=sorted(self.worlds, key=lambda w: w.sort_key())[:4],
                likelihoods=likelihoods(model, a, list(self.worlds)[:4]),
            )
            self.failure = st.failure
            return st
        hl_reader: _Reader | None = self.program if self.engine.mapping is not None else None
        if self.segmenter is not None:
            seg = self.segmenter.advance(a, b)
            if seg is None:
                st.unexplained = Failure(i, "refinement", a, instead=list(dict.fromkeys(self.segmenter.expected)))
                self.segmenter = None
            else:
                st.hl_events, st.hl_action, _ = seg
                hl_reader = hl_reader or self.segmenter
        if hl_reader is not None:
            st.misreads = self._misreads(hl_reader, hl_reader.events)  # events before the action: the worlds before it
        self.worlds = nw
        self.probability = sum(nw.values(), zero_of(self.exact))
        self.belief = b2
        st.belief = b2
        st.next_steps, _, _ = self.program.options_now(b2)
        st.why = decisions(self.engine, self.program.layer, b2)
        self.index += 1
        return st

    def end(self) -> MonitorEnd:
        """The verdict on the actions so far: complete, incomplete (with what would come next) or
        impossible."""
        if self.failure is not None:
            return MonitorEnd("impossible", self.index, failure=self.failure)
        nxt, final, events = self.program.options_now(self.belief)
        hl_reader: _Reader | None = self.program if self.engine.mapping is not None else None
        if self.segmenter is not None and self.engine.mapping is None:
            _, _, events = self.segmenter.options_now(self.belief)
            hl_reader = self.segmenter
        end = MonitorEnd("complete" if final else "incomplete", self.index, events, [] if final else nxt)
        if final and hl_reader is not None:
            end.misreads = self._misreads(hl_reader, hl_reader.events)
        return end
