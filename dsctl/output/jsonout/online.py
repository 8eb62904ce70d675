"""``dsctl run --online --json``: one JSON line per action the executor performed, then one with how
the run ended. The steps and the run are the online loop's (``dsctl.online``); only the fields read
here are assumed, so that this stage does not import the front end."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from ... import core as C
from ...semantics.belief import Belief
from . import belief_json, ground


class OnlineStep(Protocol):
    @property
    def index(self) -> int: ...
    @property
    def action(self) -> C.GroundAction: ...
    @property
    def tag(self) -> C.GroundAction | None: ...
    @property
    def belief(self) -> Belief: ...
    @property
    def events(self) -> tuple[str, ...]: ...


class OnlineRun(Protocol):
    @property
    def steps(self) -> Sequence[OnlineStep]: ...
    @property
    def status(self) -> str: ...
    @property
    def reason(self) -> str | None: ...
    @property
    def hl_trace(self) -> Sequence[C.GroundAction]: ...
    @property
    def trace(self) -> Sequence[C.GroundAction]: ...


def online_step_json(st: OnlineStep) -> dict[str, object]:
    return {
        "step": st.index,
        "action": ground(st.action),
        "hl_action": st.tag.pretty() if st.tag is not None else None,
        "events": list(st.events),
        "belief": belief_json(st.belief),
    }


def online_end_json(r: OnlineRun) -> dict[str, object]:
    return {
        "status": r.status,
        "reason": r.reason,
        "steps": len(r.steps),
        "trace": [ground(a) for a in r.trace],
        "hl_trace": [a.pretty() for a in r.hl_trace],
    }
