"""The belief of every world at every step as CSV, for people who plot it themselves.

One row per step and world the agent considers possible (long format):
``actions,action,hl_action,world,belief,actual`` where ``actions`` is the number of actions done
(0: the initial belief), ``action`` the last of them, ``hl_action`` the high-level action it belongs
to, ``belief`` the degree of belief in ``world`` and ``actual`` the probability that the robot is
really in ``world`` (1 or 0 for a sampled run; for an explained trace, over the worlds where the
trace can have happened). Worlds the trace puts the robot in but the agent rules out get a row with
belief 0. With --exact the numbers are exact, ``p/q`` as in JSON (``3/5``, ``1``, ``0``); otherwise
floats (``0.6``). ``noise`` and ``misread`` are the terminal's words for the step (on each of its
rows): why its outcome is noise, and the misreadings of z_h at the end of a high-level step there.
"""

from __future__ import annotations

import csv
import io

from ..numbers import Num, fraction_text, rational
from .timeline import Timeline

HEADER = ("actions", "action", "hl_action", "world", "belief", "actual", "noise", "misread")


def _cell(s: str) -> str:
    # a spreadsheet reads a cell that starts with one of these as a formula
    return "'" + s if s[:1] in ("=", "+", "-", "@", "\t", "\r") else s


def _exact(values: dict[str, Num], world: str) -> str:
    return fraction_text(rational(values.get(world, 0)))


def beliefs_csv(t: Timeline) -> str:
    """The CSV text; with exact degrees (--exact) every number is exact, ``p/q``, as in JSON."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(HEADER)

    def rows(n: int, action: str, hl: str, belief: dict[str, float], actual: dict[str, float],
             belief_q: dict[str, Num], actual_q: dict[str, Num], noise: str, misread: str) -> None:  # fmt: skip
        for world in list(belief) + [k for k in actual if k not in belief]:
            if t.exact:
                b, a = _exact(belief_q, world), _exact(actual_q, world)
            else:
                b, a = repr(belief.get(world, 0.0)), repr(actual.get(world, 0.0))
            w.writerow((n, _cell(action), _cell(hl), _cell(world), b, a, _cell(noise), _cell(misread)))

    rows(
        0,
        "",
        "",
        t.initial,
        t.initial_actual,
        t.initial_values,
        t.initial_actual_values,
        "",
        "; ".join(t.initial_misread),
    )
    for c in t.columns:
        hl = t.segments[c.segment].label if c.segment is not None else ""
        rows(c.index + 1, c.action, hl, c.belief, c.actual, c.belief_values, c.actual_values, c.noise or "",
             "; ".join(c.misread))  # fmt: skip
    return buf.getvalue()
