"""The delivery domain (domains/delivery/): it checks, its high-level program terminates with
probability 1 through the mapping, a table of traces explains as expected (verdicts, failures and
segmentations), and every sampled run of the refined program explains as a complete run whose
segments are the high-level actions the run tagged its steps with (hypothesis)."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import DELIVERY, dsctl

HL_PROGRAM = DELIVERY / "deliver.golog"
LL_PROGRAM = DELIVERY / "delivery.golog"
MAPPING = DELIVERY / "deliver.map"
HL_TRACE = ["goto(mailroom)", "pick(letter)", "goto(office)", "drop(letter)"]


def run_json(*args: object) -> dict:
    code, out = dsctl(*args, "--json")
    data = json.loads(out)
    assert code == (1 if data.get("status") == "impossible" else 0), out  # 1: an impossible trace
    return data


# ---------------------------------------------------------------- check and exact analysis


def test_domain_checks_clean() -> None:
    files = [HL_PROGRAM, LL_PROGRAM, MAPPING, DELIVERY / "deliver-guarded.map"]
    code, out = dsctl("check", "--json", *files)
    d = json.loads(out)
    assert code == 0, out
    assert (d["errors"], d["warnings"]) == (0, 0), d["diagnostics"]
    names = {Path(f).name for f in d["files"]}
    assert {"delivery.bat", "deliver-hl.bat", "deliver.map", "deliver.golog", "delivery.golog"} <= names


def test_traces_check_clean() -> None:
    traces = sorted(DELIVERY.glob("*.trace"))
    assert len(traces) >= 4
    code, out = dsctl("check", "--json", *traces)
    assert code == 0 and json.loads(out)["errors"] == 0, out


def test_high_level_program_terminates_with_probability_1() -> None:
    d = run_json("run", HL_PROGRAM, "--enumerate", "--exact")
    assert d["representation"] == "support" and d["exact"] is True and d["bounded"] is False
    assert Fraction(d["termination_probability"]) == 1
    assert Fraction(d["stuck_probability"]) == 0
    assert d["hl_traces"] == [{"trace": HL_TRACE, "probability": "1", "status": "terminated"}]
    per_action = {h["hl_action"]: h for h in d["hl_actions"]}
    assert list(per_action) == HL_TRACE
    assert all(Fraction(h["executions"]) == 1 for h in per_action.values())
    # goto(mailroom) only senses; a grasp holds with 0.7, and each try is a grasp and a feel
    assert Fraction(per_action["goto(mailroom)"]["expected_actions"]) == 1
    assert Fraction(per_action["pick(letter)"]["expected_actions"]) == Fraction(2) / Fraction(7, 10)
    assert Fraction(per_action["drop(letter)"]["expected_actions"]) == 1
    total = sum(Fraction(h["expected_actions"]) for h in per_action.values())
    assert Fraction(d["expected_actions"]) == total


def test_low_level_program_has_the_same_chain() -> None:
    hl = run_json("run", HL_PROGRAM, "--enumerate")
    ll = run_json("run", LL_PROGRAM, "--enumerate")
    assert ll["termination_probability"] == pytest.approx(1)
    assert (ll["states"], ll["transitions"]) == (hl["states"], hl["transitions"])
    assert ll["expected_actions"] == pytest.approx(hl["expected_actions"])
    assert [t["trace"] for t in ll["traces"]] == [t["trace"] for t in hl["traces"]]


# ---------------------------------------------------------------- a table of traces


@dataclass
class Case:
    name: str
    trace: str  # a .trace file in domains/delivery/, or the actions inline
    args: tuple[object, ...]
    status: str
    failure: tuple[int, str] | None = None  # index and kind
    hl_trace: list[str] = field(default_factory=list)
    segments: list[tuple[str, int, int, bool]] = field(default_factory=list)
    segmentations: int = 1
    alternatives: list[list[tuple[str, int, int, bool]]] = field(default_factory=list)
    next: list[str] | None = None
    segment_bug: str | None = None  # dsctl gets the segmentation of this case wrong

    def command(self) -> list[object]:
        t = DELIVERY / self.trace
        return ["explain", "trace", t if t.suffix == ".trace" else self.trace, *self.args]


HL = ("--program", HL_PROGRAM)
LL = ("--program", LL_PROGRAM, "--map", MAPPING)
MAP = ("--map", MAPPING)
SEGMENTS_PAST_FAILURE = (
    "the segmentation of an impossible trace covers the impossible step (and can "
    "count a high-level action as finished by it)"
)

CASES = [
    Case(
        "most likely run",
        "z_deliver.trace",
        HL,
        "complete",
        hl_trace=HL_TRACE,
        segments=[
            ("goto(mailroom)", 0, 1, True),
            ("pick(letter)", 1, 3, True),
            ("goto(office)", 3, 8, True),
            ("drop(letter)", 8, 9, True),
        ],
    ),
    Case(
        "slip and a repeated reading",
        "z_retry.trace",
        HL,
        "complete",
        hl_trace=HL_TRACE,
        segments=[
            ("goto(mailroom)", 0, 1, True),
            ("pick(letter)", 1, 5, True),
            ("goto(office)", 5, 15, True),
            ("drop(letter)", 15, 16, True),
        ],
    ),
    Case(
        "low-level program, read through the mapping",
        "z_deliver.trace",
        LL,
        "complete",
        hl_trace=HL_TRACE,
        segments=[
            ("goto(mailroom)", 0, 1, True),
            ("pick(letter)", 1, 3, True),
            ("goto(office)", 3, 8, True),
            ("drop(letter)", 8, 9, True),
        ],
    ),
    Case(
        "stops while moving",
        "loc(1), grasp(letter,ok), feel(letter,held), loc(1), move(1,2)",
        HL,
        "incomplete",
        hl_trace=HL_TRACE[:2],
        next=["loc()"],
        segments=[("goto(mailroom)", 0, 1, True), ("pick(letter)", 1, 3, True), ("goto(office)", 3, 5, False)],
    ),
    Case(
        "stops before the drop",
        "loc(0), grasp(letter,slip), feel(letter,empty), grasp(letter,ok), "
        "feel(letter,held), loc(0), move(1,1), loc(1), move(1,1), loc(2), move(1,1), loc(3), move(1,1), "
        "loc(4), loc(5)",
        HL,
        "incomplete",
        hl_trace=HL_TRACE[:3],
        next=["drop(letter)"],
        segments=[("goto(mailroom)", 0, 1, True), ("pick(letter)", 1, 5, True), ("goto(office)", 5, 15, True)],
    ),
    Case(
        "program does not allow a move",
        "loc(1), move(1,1)",
        HL,
        "impossible",
        failure=(1, "program"),
        hl_trace=HL_TRACE[:1],
        segments=[("goto(mailroom)", 0, 1, True)],
    ),
    Case(
        "program does not allow the parcel",
        "loc(1), grasp(parcel,ok)",
        HL,
        "impossible",
        failure=(1, "program"),
        hl_trace=HL_TRACE[:1],
        segments=[("goto(mailroom)", 0, 1, True)],
    ),
    Case(
        "program has terminated",
        "loc(1), grasp(letter,ok), feel(letter,held), loc(1), move(1,2), loc(3), "
        "move(1,2), loc(5), drop(letter), loc(5)",
        HL,
        "impossible",
        failure=(9, "program"),
        hl_trace=HL_TRACE,
        segments=[
            ("goto(mailroom)", 0, 1, True),
            ("pick(letter)", 1, 3, True),
            ("goto(office)", 3, 8, True),
            ("drop(letter)", 8, 9, True),
        ],
    ),
    Case(
        "belief would become empty",
        "z_lost.trace",
        HL,
        "impossible",
        failure=(3, "belief"),
        hl_trace=HL_TRACE[:2],
        segments=[("goto(mailroom)", 0, 1, True), ("pick(letter)", 1, 3, True)],
    ),
    Case(
        "likelihood 0",
        "z_slip.trace",
        HL,
        "impossible",
        failure=(2, "likelihood"),
        hl_trace=HL_TRACE[:1],
        segments=[("goto(mailroom)", 0, 1, True), ("pick(letter)", 1, 2, False)],
    ),
    Case(
        "ambiguous: a whole goto(mailroom), or the start of another goto",
        "loc(1)",
        MAP,
        "complete",
        hl_trace=HL_TRACE[:1],
        segments=[("goto(mailroom)", 0, 1, True)],
        segmentations=3,
        alternatives=[[("goto(hall)", 0, 1, False)], [("goto(office)", 0, 1, False)]],
    ),
    Case(
        "ambiguous and incomplete: on the way to the hall or the office",
        "loc(0), move(1,1)",
        MAP,
        "incomplete",
        next=["loc()"],
        segments=[("goto(hall)", 0, 2, False)],
        segmentations=2,
        alternatives=[[("goto(office)", 0, 2, False)]],
    ),
]


def _segs(segs: list[dict]) -> list[tuple[str, int, int, bool]]:
    return [(s["hl_action"], s["start"], s["end"], s["complete"]) for s in segs]


_explained: dict[str, dict] = {}


def explained(case: Case) -> dict:
    if case.name not in _explained:
        _explained[case.name] = run_json(*case.command())
    return _explained[case.name]


def test_table_covers_every_verdict() -> None:
    assert len(CASES) >= 6
    assert {c.status for c in CASES} == {"complete", "incomplete", "impossible"}
    assert {c.failure[1] for c in CASES if c.failure} >= {"program", "belief", "likelihood"}
    assert any(c.segmentations > 1 for c in CASES)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.name)
def test_verdict(case: Case) -> None:
    ex = explained(case)
    assert ex["status"] == case.status
    if case.failure is None:
        assert ex["failure"] is None
        assert len(ex["steps"]) == len(ex["trace"])
    else:
        assert (ex["failure"]["index"], ex["failure"]["kind"]) == case.failure
        assert len(ex["steps"]) == case.failure[0]  # the longest explainable prefix
        assert ex["probability"] == 0
    if case.next is not None:
        assert ex["next"] == case.next


@pytest.mark.parametrize(
    "case",
    [
        pytest.param(
            c, id=c.name, marks=[pytest.mark.xfail(strict=True, reason=c.segment_bug)] if c.segment_bug else []
        )
        for c in CASES
    ],
)
def test_segmentation(case: Case) -> None:
    ex = explained(case)
    assert ex["hl_trace"] == case.hl_trace
    assert _segs(ex["segments"]) == case.segments
    assert ex["segmentations"] == case.segmentations
    assert sorted(_segs(a) for a in ex["alternatives"]) == sorted(case.alternatives)
    # the segments cut the explained steps into consecutive pieces, each step tagged with its piece
    n = len(ex["steps"])
    ends = [0] + [s["end"] for s in ex["segments"]]
    assert [s["start"] for s in ex["segments"]] == ends[:-1] and ends[-1] == n
    for s in ex["segments"]:
        assert all(ex["steps"][i]["hl_action"] == s["hl_action"] for i in range(s["start"], s["end"]))


def test_render_impossible_trace() -> None:
    code, out = dsctl("explain", "trace", DELIVERY / "z_slip.trace", *HL)
    assert code == 1 and "impossible at step 2" in out


def test_long_inline_trace() -> None:
    text = ", ".join(["loc(0)"] * 40)  # 318 characters
    code, out = dsctl("explain", "trace", text, "--map", MAPPING, "--json")
    assert code == 0 and json.loads(out)["status"] == "complete"


# ---------------------------------------------------------------- sampled runs explain as themselves


@pytest.mark.slow
@settings(max_examples=20, deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**31 - 1))
def test_sampled_runs_explain_as_complete_with_their_tags(seed: int) -> None:
    d = run_json("run", HL_PROGRAM, "--seed", seed)
    (r,) = d["runs"]
    assert r["status"] == "terminated"
    assert r["hl_trace"] == HL_TRACE
    tags = [s["hl_action"] for s in r["steps"]]
    text = ", ".join(r["trace"])
    if len(text) < 200:
        ex = run_json("explain", "trace", text, *HL)
    else:  # a long inline trace makes dsctl crash (test_long_inline_trace); use a file
        with tempfile.TemporaryDirectory() as tmp:
            f = Path(tmp) / "run.trace"
            f.write_text(text, encoding="utf-8")
            ex = run_json("explain", "trace", f, *HL)
    assert ex["status"] == "complete"
    assert ex["segmentations"] == 1
    assert ex["hl_trace"] == r["hl_trace"]
    assert [s["hl_action"] for s in ex["segments"]] == HL_TRACE
    explained_tags = [None] * len(r["trace"])
    for s in ex["segments"]:
        assert s["complete"]
        for i in range(s["start"], s["end"]):
            explained_tags[i] = s["hl_action"]
    assert explained_tags == tags
    # the trace can have happened from the run's true world, and perhaps from the other initial cell too
    assert ex["probability"] >= r["probability"] * (1 - 1e-9)
