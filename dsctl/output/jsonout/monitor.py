"""``dsctl monitor --json``: one JSON line per action as it is checked, then one with the verdict."""

from __future__ import annotations

from collections.abc import Sequence

from ...analysis.misread import RunMisread
from ...analysis.monitor import MonitorEnd, MonitorStep
from .. import explain_text as say
from . import belief_json, ground
from .explanation import failure_json


def monitor_step_json(st: MonitorStep, exact: bool) -> dict[str, object]:
    obj: dict[str, object] = {"step": st.index, "action": ground(st.action)}
    if st.failure is not None:
        obj["failure"] = failure_json(st.failure, exact)
        return obj
    assert st.belief is not None  # a step that did not fail has the belief after it
    obj.update(
        {
            "belief": belief_json(st.belief),
            "hl_events": st.hl_events,
            "hl_action": st.hl_action,
            "next": say.alternatives(st.next_steps),
            "because": [say.decision(d) for d in st.why],
        }
    )
    if st.unexplained is not None:
        obj["unexplained"] = say.unexplained(st.unexplained)
    if st.misreads:
        obj["misread"] = misread_json(st.misreads)
    return obj


def monitor_end_json(end: MonitorEnd) -> dict[str, object]:
    return {
        "status": end.status,
        "steps": end.steps,
        "hl_events": end.hl_events,
        "next": say.alternatives(end.next_steps),
        **({"misread": misread_json(end.misreads)} if end.misreads else {}),
    }


def misread_json(ms: Sequence[RunMisread]) -> list[dict[str, object]]:
    return [{"hl_action": str(m.hl_action), "after": m.after, "atom": m.atom, "z_h": m.z_h} for m in ms]
