"""The numpy/scipy paths that analyse large chains, against the pure-Python paths that small chains
take (the reference for them): the same length distribution, tail and expected actions to within
rounding. The threshold between the two is lowered so that a small chain goes through the large
path."""

from __future__ import annotations

from pathlib import Path

import pytest

from dsctl.analysis import linear, statistics
from dsctl.analysis.chain import explore
from dsctl.analysis.frontier import BreadthFirst
from dsctl.lang.loader import Loader
from dsctl.semantics.engine import Engine
from tests.conftest import DOMAINS, ROBOT

PROGRAMS = [ROBOT / "robot.golog", ROBOT / "goto.golog", DOMAINS / "textbook" / "sonar3.golog"]


def close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


@pytest.mark.parametrize("path", PROGRAMS, ids=lambda p: p.name)
def test_large_path_agrees_with_the_small_one(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # sonar3.golog's chain is infinite: cut at epsilon, as export cuts it
    chain = explore(Engine(Loader().program(path)), order=BreadthFirst(1e-10))
    small = statistics.analyse(chain, top=0, hl=False)
    monkeypatch.setattr(statistics, "SMALL", 0)
    monkeypatch.setattr(linear, "SMALL", 0)
    large = statistics.analyse(chain, top=0, hl=False)
    assert small.length_distribution, "the chain has runs that end"
    assert set(small.length_distribution) == set(large.length_distribution)
    for k, p in small.length_distribution.items():
        assert close(float(p), float(large.length_distribution[k])), k
    assert close(float(small.length_tail), float(large.length_tail))
    for a, b in [
        # (a chain cut at epsilon has the explored part's expected actions, a lower bound)
        (small.expected_actions, large.expected_actions)
        if not chain.frontier
        else (small.expected_at_least, large.expected_at_least),
        (small.termination, large.termination),
        (small.stuck, large.stuck),
    ]:
        assert a is not None and b is not None
        assert close(float(a), float(b))  # type: ignore[arg-type]
