"""Values proven to lie in an interval, in words, the same for the terminal and the HTML report
(no rich here)."""

from __future__ import annotations

from ..numbers import short


def between(lo: object, hi: object) -> str:
    """A value proven to lie in [lo, hi]: both ends, or one number and the width when they look alike."""
    a, b = short(lo), short(hi)  # type: ignore[arg-type]
    if a == b:
        return f"{a}  (proven to within {short(hi - lo)})" if hi != lo else a  # type: ignore[operator]
    return f"at least {a}, at most {b}"


def bounded(v: object, top: object) -> str:
    """A value known to lie between ``v`` (the explored part's) and ``top``; for a program with
    choices both are intervals, and the minimum and the maximum over the agent's strategies each get
    their own bounds."""
    from ..analysis.statistics import Interval

    if isinstance(v, Interval) and isinstance(top, Interval):
        if v.min == v.max and top.min == top.max:
            return f"{between(v.min, top.min)}  (the same for every strategy)"
        return f"min {between(v.min, top.min)}; max {between(v.max, top.max)}  (over the agent's choices)"
    return between(v, top)
