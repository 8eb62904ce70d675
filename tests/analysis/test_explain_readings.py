"""Readings of traces: a complete trace reads as complete, and an explanation says when the next
action is impossible."""

from __future__ import annotations

from pathlib import Path

from tests.conftest import ROBOT, TEXTBOOK, dsctl_json, write

TOGGLE = TEXTBOOK / "toggle.bat"

HL = "fluent Q;\naction A;\naction Bb;\n[a] Q <-> Q;\ninitially Q;\n"
LL = "fluent P;\naction a;\n[a] P <-> P;\ninitially P;\n"


def test_the_reading_of_a_complete_trace_is_complete(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "hl.bat": HL,
            "ll.bat": LL,
            "amb.map": 'high "hl.bat";\nlow "ll.bat";\nfluent Q |-> P;\naction A |-> a(); a()\naction Bb |-> a()\n',
            "nil.map": 'high "hl.bat";\nlow "ll.bat";\nfluent Q |-> P;\naction A |-> a()\naction Bb |-> nil\n',
            "nil.golog": 'mapping "nil.map";\nA(); Bb()\n',
        },
    )
    _, e = dsctl_json("explain", "trace", "a()", "--map", str(tmp_path / "amb.map"))
    assert e["status"] == "complete" and e["hl_trace"] == ["Bb()"]
    _, e = dsctl_json("explain", "trace", "a()", "--program", str(tmp_path / "nil.golog"))
    assert e["hl_trace"] == ["A()", "Bb()"]
    assert e["segments"][-1] == {
        "hl_action": "Bb()",
        "start": 1,
        "end": 1,
        "complete": True,
        "belief": {"Q": 1.0},
        "actual_agrees": True,
    }


def test_an_explanation_says_when_the_next_action_is_impossible(tmp_path: Path) -> None:
    (tmp_path / "i.golog").write_text(f'theory "{ROBOT / "robot.bat"}";\nmove(2); sonar()\n')
    _, e = dsctl_json("explain", "trace", "", "--program", str(tmp_path / "i.golog"))
    assert e["status"] == "incomplete" and any("stuck" in n for n in e["notes"])
