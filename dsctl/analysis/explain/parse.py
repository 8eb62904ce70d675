"""A trace parsed against a program: every configuration the program can be in after each action,
with the ways it got there; where the program stops allowing the trace, what it would have done
instead and the conditions it decided."""

from __future__ import annotations

from dataclasses import dataclass

from ... import core as C
from ...semantics.belief import Belief
from ...semantics.engine import Engine
from ...semantics.machine import Blocked, Config, Option
from .reasons import Alternative, DecisionReason, alternative, decisions, stuck

Layer = dict[Config, list[tuple[Config | None, Option | None]]]


@dataclass
class TraceParse:
    """``layers[i]`` maps each configuration reachable after i actions to the ways (previous
    configuration, option) it was reached."""

    layers: list[Layer]
    stop: int | None  # index of the first action the program does not allow
    expected: list[Alternative]  # what the program would do there instead
    decisions: list[DecisionReason]  # the conditions it decided there


def parse_trace(engine: Engine, trace: list[C.GroundAction], beliefs: list[Belief]) -> TraceParse:
    """Follow ``trace`` through ``engine``'s program, deciding the step from ``beliefs[i]`` (the
    belief before action i)."""
    model = engine.model
    layers: list[Layer] = [{engine.machine.initial(): [(None, None)]}]
    for i, a in enumerate(trace):
        if i >= len(beliefs):
            break
        agent = model.agent_args(a)
        nxt: Layer = {}
        expected: list[Alternative] = []
        blocked: list[Blocked] = []
        for cfg in layers[-1]:
            opts, blk = engine.options(cfg, beliefs[i])
            for o in opts:
                if not o.final and o.action is not None and o.action.name == a.name and o.args == agent:
                    nxt.setdefault(o.next, []).append((cfg, o))
                else:
                    expected.append(alternative(o))
            blocked.extend(blk)
        if not nxt:
            exp = list(dict.fromkeys(expected)) or [stuck(blocked)]
            return TraceParse(layers, i, exp, decisions(engine, layers[-1], beliefs[i]))
        layers.append(nxt)
    return TraceParse(layers, None, [], [])
