"""The belief of every world at every step as CSV, for people who plot it themselves.

One row per step and world the agent considers possible (long format):
``actions,action,hl_action,world,belief,actual`` where ``actions`` is the number of actions done
(0: the initial belief), ``action`` the last of them, ``hl_action`` the high-level action it belongs
to, ``belief`` the degree of belief in ``world`` and ``actual`` the probability that the robot is
really in ``world`` (1 or 0 for a sampled run; for an explained trace, over the worlds where the
trace can have happened). Worlds the trace puts the robot in but the agent rules out get a row with
belief 0. ``noise`` and ``misread`` are the terminal's words for the step (on each of its rows): why
its outcome is noise, and the misreadings of z_h at the end of a high-level step there.
"""

from __future__ import annotations

import csv
import io

from .timeline import Timeline

HEADER = ("actions", "action", "hl_action", "world", "belief", "actual", "noise", "misread")


def _cell(s: str) -> str:
    # a spreadsheet reads a cell that starts with one of these as a formula
    return "'" + s if s[:1] in ("=", "+", "-", "@", "\t", "\r") else s


def beliefs_csv(t: Timeline) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(HEADER)

    def rows(
        n: int, action: str, hl: str, belief: dict[str, float], actual: dict[str, float], noise: str, misread: str
    ) -> None:
        for world in list(belief) + [k for k in actual if k not in belief]:
            w.writerow(
                (
                    n,
                    _cell(action),
                    _cell(hl),
                    _cell(world),
                    repr(belief.get(world, 0.0)),
                    repr(actual.get(world, 0.0)),
                    _cell(noise),
                    _cell(misread),
                )
            )

    rows(0, "", "", t.initial, t.initial_actual, "", "; ".join(t.initial_misread))
    for c in t.columns:
        hl = t.segments[c.segment].label if c.segment is not None else ""
        rows(c.index + 1, c.action, hl, c.belief, c.actual, c.noise or "", "; ".join(c.misread))
    return buf.getvalue()
