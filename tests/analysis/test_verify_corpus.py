"""verify-mapping against a corpus of deliberately broken mappings (domains/broken/) and the correct ones.

Each mapping in domains/broken/ describes itself in the comment lines at its top:

    // expect: stuck                       kinds verify-mapping must report (at least one)
    // expect-not: non-termination         kinds it must not report (optional)
    // known-bug expect-not verdict: ...   dsctl gets this file wrong; the checks named (expect-not,
    //   ...                                 verdict) are expected failures (xfail, strict), with the reason
    // Defect (...): what is wrong

For every file: `dsctl verify-mapping --json` exits 1 without errors or bounds and reports the
expected kinds (and not the unexpected ones); the sound/complete flags agree with the kinds it
reports, and with the kinds the file expects (the true verdict). The correct mappings verify with
exit 0. Some violations' low-level witness traces are replayed with `dsctl explain trace --map`,
and the explanation must agree with the violation.
"""

from __future__ import annotations

import functools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.analysis.verify import KINDS as VIOLATION_KINDS
from dsctl.cli import main
from tests.conftest import BROKEN, DELIVERY, ROBOT

KINDS = VIOLATION_KINDS
# A violation of these kinds makes a mapping unsound; of these, incomplete (DESIGN.md 1.4).
UNSOUND = {"initial state", "isomorphism", "precondition", "effect"}
INCOMPLETE = {"initial state", "isomorphism", "non-termination", "stuck"}
CHECKS = ("expect-not", "verdict")

BROKEN_MAPS = sorted(BROKEN.glob("*.map"))


# ---------------------------------------------------------------- the corpus headers


@dataclass
class Header:
    expect: set[str]
    expect_not: set[str] = field(default_factory=set)
    known_bugs: dict[str, str] = field(default_factory=dict)  # check -> reason
    defect: str = ""


def _kinds(text: str) -> set[str]:
    return {k.strip() for k in text.split(",") if k.strip()}


def read_header(path: Path) -> Header:
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("//"):
            break
        lines.append(line[2:])
    h = Header(set())
    last_bug: list[str] | None = None
    for raw in lines:
        text = raw.strip()
        if raw.startswith("   ") and last_bug is not None:  # continuation of a known-bug reason
            for check in last_bug:
                h.known_bugs[check] += " " + text
            continue
        last_bug = None
        if m := re.match(r"expect:(.*)$", text):
            h.expect |= _kinds(m.group(1))
        elif m := re.match(r"expect-not:(.*)$", text):
            h.expect_not |= _kinds(m.group(1))
        elif m := re.match(r"known-bug ([\w -]+):(.*)$", text):
            last_bug = m.group(1).split()
            for check in last_bug:
                h.known_bugs[check] = m.group(2).strip()
        elif text.startswith("Defect"):
            h.defect = text
    return h


def known_bug(path: Path, check: str) -> list[pytest.MarkDecorator]:
    reason = read_header(path).known_bugs.get(check)
    return [pytest.mark.xfail(strict=True, reason=reason)] if reason else []


def per_file(check: str | None = None) -> list[object]:
    return [pytest.param(p, id=p.name, marks=known_bug(p, check) if check else []) for p in BROKEN_MAPS]


# ---------------------------------------------------------------- running dsctl


@dataclass
class Result:
    exit_code: int
    data: dict

    @property
    def kinds(self) -> set[str]:
        return {v["kind"] for v in self.data["violations"]}

    def first(self, kind: str) -> dict:
        return next(v for v in self.data["violations"] if v["kind"] == kind)


def invoke(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, list(args), catch_exceptions=False)
    return res.exit_code, res.output


@functools.cache
def verify(path: Path) -> Result:
    code, out = invoke("verify-mapping", "--json", str(path))
    return Result(code, json.loads(out))


def explain(actions: list[str], mapping: Path) -> dict:
    code, out = invoke("explain", "trace", ", ".join(actions), "--map", str(mapping), "--json")
    ex = json.loads(out)
    assert code == (1 if ex.get("status") == "impossible" else 0), out  # 1: the trace is impossible
    return ex


def compact(s: str) -> str:
    return s.replace(" ", "")


# ---------------------------------------------------------------- the corpus itself


def test_corpus_covers_every_kind_and_both_domains() -> None:
    assert len(BROKEN_MAPS) >= 8
    headers = {p: read_header(p) for p in BROKEN_MAPS}
    assert set().union(*(h.expect for h in headers.values())) == set(KINDS)
    texts = {p: p.read_text(encoding="utf-8") for p in BROKEN_MAPS}
    robot = [p for p, t in texts.items() if '"../robot/robot.bat"' in t]
    delivery = [p for p, t in texts.items() if '"../delivery/delivery.bat"' in t]
    assert len(robot) >= 4 and len(delivery) >= 4
    for domain in (robot, delivery):  # each domain breaks in at least four different ways
        assert len(set().union(*(headers[p].expect for p in domain))) >= 4


@pytest.mark.parametrize("path", per_file())
def test_header_is_well_formed(path: Path) -> None:
    h = read_header(path)
    assert h.expect, "no '// expect: KIND' line"
    assert h.expect <= set(KINDS) and h.expect_not <= set(KINDS)
    assert not h.expect & h.expect_not
    assert set(h.known_bugs) <= set(CHECKS) and all(h.known_bugs.values())
    assert h.defect, "no '// Defect ...' line saying what is wrong"


# ---------------------------------------------------------------- verdicts


@pytest.mark.parametrize("path", per_file())
def test_reports_the_expected_kinds(path: Path) -> None:
    r = verify(path)
    assert r.exit_code == 1
    assert r.data["errors"] == [] and r.data["bounded"] is False
    assert r.data["violations"], "no violation listed"
    assert all(v["kind"] in KINDS for v in r.data["violations"])
    missing = read_header(path).expect - r.kinds
    assert not missing, f"{path.name}: expected {sorted(missing)}, got {sorted(r.kinds)}"


@pytest.mark.parametrize("path", per_file("expect-not"))
def test_reports_no_unexpected_kinds(path: Path) -> None:
    """(Only the violations listed, at most 50, can be looked at.)"""
    extra = read_header(path).expect_not & verify(path).kinds
    assert not extra, f"{path.name}: also reported {sorted(extra)}"


@pytest.mark.parametrize("path", per_file())
def test_flags_agree_with_the_reported_kinds(path: Path) -> None:
    r = verify(path)
    d = r.data
    if r.kinds & UNSOUND:
        assert d["sound"] is False
    if r.kinds & INCOMPLETE:
        assert d["complete"] is False
    if d["violations_not_listed"] == 0:  # every violation is listed: the flags follow from them
        assert d["sound"] is (not r.kinds & UNSOUND)
        assert d["complete"] is (not r.kinds & INCOMPLETE)


@pytest.mark.parametrize("path", per_file("verdict"))
def test_flags_are_the_true_verdict(path: Path) -> None:
    """The defect the file describes decides the verdict: a mapping that only gets stuck is sound."""
    h = read_header(path)
    d = verify(path).data
    assert (d["sound"], d["complete"]) == (not h.expect & UNSOUND, not h.expect & INCOMPLETE)


@pytest.mark.parametrize("path", [ROBOT / "goto.map", DELIVERY / "deliver.map"], ids=lambda p: p.name)
def test_correct_mappings_verify(path: Path) -> None:
    r = verify(path)
    assert r.exit_code == 0
    d = r.data
    assert (d["sound"], d["complete"], d["bounded"]) == (True, True, False)
    assert d["violations"] == [] and d["errors"] == []
    assert d["representation"] == "support"


def test_guarded_mapping_verifies() -> None:
    """deliver-guarded.map guards pick(o) with ?(Know(¬∃o2 Holding(o2))): where the high level forbids
    pick(o) because the gripper is full, the refinement has no run at all, so it is still sound."""
    r = verify(DELIVERY / "deliver-guarded.map")
    assert (r.data["sound"], r.data["complete"]) == (True, True), sorted(r.kinds)


# ---------------------------------------------------------------- replaying witnesses


def _segmentations(ex: dict) -> list[list[dict]]:
    return [ex["segments"]] + ex["alternatives"]


def _reads_as(ex: dict, done: list[str], in_progress: str | None) -> bool:
    """Some segmentation of the explanation reads the trace as the high-level actions ``done`` and
    then ``in_progress`` begun but not finished (or nothing more, for None)."""
    for segs in _segmentations(ex):
        complete = [s["hl_action"] for s in segs if s["complete"]]
        open_ = [s["hl_action"] for s in segs if not s["complete"]]
        if complete == done and open_ == ([in_progress] if in_progress else []):
            return True
    return False


def _world(v: dict) -> str:
    """The true world of a violation's reason (its atoms, as JSON writes them), which its message names
    too: '... in the true world {A, B(1, 2)}'."""
    world = ",".join(v["reason"]["world"])
    m = re.search(r"true world \{(.*)\}", v["message"])
    assert m and compact(m.group(1)) == world, v["message"]
    return world


def test_replay_stuck_witness_robot() -> None:
    """robot-big-step: the witness ends where the refinement must do move(-2); explain says the trace is
    incomplete, that goto(near) is in progress and move(-2) comes next, and no instance of move(-2)
    can follow it."""
    path = BROKEN / "robot-big-step.map"
    v = verify(path).first("stuck")
    assert "move(-2)" in v["message"] and v["reason"]["attempt"] == "move(-2)"
    ex = explain(v["ll_trace"], path)
    assert ex["status"] == "incomplete"
    assert _reads_as(ex, v["hl_trace"][:-1], v["hl_action"])
    assert "move(-2)" in ex["next"]
    assert compact(",".join(ex["steps"][-1]["worlds"][0]["world"])) == _world(v)
    n = len(v["ll_trace"])
    for y in range(-2, 3):
        after = explain(v["ll_trace"] + [f"move(-2,{y})"], path)
        assert after["status"] == "impossible" and after["failure"]["index"] == n


def test_replay_stuck_witness_delivery() -> None:
    """delivery-goto-right-only: the witness leads (in one of the worlds the trace allows) into cell 5,
    where the refinement of goto(hall) must step right into the wall."""
    path = BROKEN / "delivery-goto-right-only.map"
    v = verify(path).first("stuck")
    assert "move(1) is not possible" in v["message"]
    assert v["reason"]["type"] == "stuck" and v["reason"]["attempt"] == "move(1)"
    ex = explain(v["ll_trace"], path)
    assert ex["status"] == "incomplete"
    assert _reads_as(ex, v["hl_trace"][:-1], v["hl_action"])
    assert ex["next"] == ["move(1)"]
    worlds = [compact(",".join(w["world"])) for w in ex["steps"][-1]["worlds"]]
    assert _world(v) in worlds
    assert "Pos(5)" in _world(v)


def test_replay_stuck_witness_full_gripper() -> None:
    """delivery-grasp-blind: after a grasp that held, the refinement grasps again with a full gripper;
    explain agrees the trace is a beginning of pick(letter) that goes on with grasp(letter), and that
    grasping again (whatever nature does) cannot happen in the world where the first grasp held."""
    path = BROKEN / "delivery-grasp-blind.map"
    v = verify(path).first("stuck")
    ex = explain(v["ll_trace"], path)
    assert ex["status"] == "incomplete"
    assert _reads_as(ex, v["hl_trace"][:-1], v["hl_action"])
    assert ex["next"] == ["grasp(letter)"]
    assert ex["steps"][-1]["worlds"]
    assert all("Holding(letter)" in w["world"] for w in ex["steps"][-1]["worlds"])
    n = len(v["ll_trace"])
    for g in ("ok", "slip"):
        after = explain(v["ll_trace"] + [f"grasp(letter,{g})"], path)
        assert after["status"] == "impossible" and after["failure"]["index"] == n


def test_replay_non_termination_witness() -> None:
    """delivery-feel-only: after a slipped grasp the refinement only feels, forever. The witness and any
    number of further feel(letter, empty) are all incomplete, with feel(letter) next."""
    path = BROKEN / "delivery-feel-only.map"
    v = verify(path).first("non-termination")
    assert v["ll_trace"] and v["ll_trace"][-1] == "grasp(letter,slip)"
    cycle = re.search(r"it can go on: (.*?), …", v["details"][0])
    assert cycle and "feel(letter, empty)" in cycle.group(1)
    assert v["reason"]["type"] == "never ends" and v["reason"]["loop_closes"] is True
    assert set(v["reason"]["loop"]) == {"feel(letter,empty)"}
    trace = list(v["ll_trace"])
    for _ in range(3):
        ex = explain(trace, path)
        assert ex["status"] == "incomplete"
        assert _reads_as(ex, v["hl_trace"][:-1], v["hl_action"])
        assert ex["next"] == ["feel(letter)"]
        trace.append("feel(letter,empty)")


def test_replay_precondition_witness() -> None:
    """robot-goto-once: the witness is a whole run of the refinements of the high-level trace, whose
    last action the high level forbids; explain reads it so and says so."""
    path = BROKEN / "robot-goto-once.map"
    v = verify(path).first("precondition")
    ex = explain(v["ll_trace"], path)
    assert ex["status"] == "complete"
    assert _reads_as(ex, v["hl_trace"], None)
    assert ex["hl_trace"] == v["hl_trace"]
    assert any(f"{v['hl_action']} is not possible at the high level" in n for n in ex["notes"])


def test_replay_effect_witness() -> None:
    """delivery-drop-to-office: the witness refines ⟨pick(letter), drop(letter)⟩ in the mailroom. The
    high-level state after it says the letter is in the office; every world the trace allows has it in
    the mailroom."""
    path = BROKEN / "delivery-drop-to-office.map"
    v = verify(path).first("effect")
    ex = explain(v["ll_trace"], path)
    assert ex["status"] == "complete"
    assert ex["hl_trace"] == v["hl_trace"]
    hl_after = ", ".join(ex["hl_states"][-1])
    assert v["message"].endswith(hl_after)
    assert v["reason"]["type"] == "effect not isomorphic" and v["reason"]["hl_state"] == ex["hl_states"][-1]
    assert "In(letter,office)" in ex["hl_states"][-1]
    for w in ex["steps"][-1]["belief"]:
        assert "ObjIn(letter,mailroom)" in w["world"]
