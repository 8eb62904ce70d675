"""A float degree of belief within 1e-9 of the number it is compared with counts as equal to it (the TIE
rule of semantics/belief.py), so that 0.35 / 0.5 >= 0.7 holds in floats as it does exactly. Where the
exact degree is not on the threshold, exact arithmetic decides otherwise: then no float result may be
called proved or exact. A prior of 0.6999999999 against ?(B(F) >= 0.7): floats take the test as true,
exact arithmetic as false (the program is stuck, the refinement incomplete)."""

from __future__ import annotations

import json
from pathlib import Path

from tests.conftest import dsctl, write

LOW = """fluent F;
fluent Done;
action act();
□[a] F ≡ F;
□[a] Done ≡ a = act() ∨ Done;
□Poss(a) ≡ ⊤;
□l(a, u) ≡ u = 1;
initially { 0.6999999999: F ∧ ¬Done, 0.3000000001: ¬F ∧ ¬Done };
"""
HIGH = """fluent G;
action A();
□[a] G ≡ a = A() ∨ G;
□Poss(a) ≡ ⊤;
□l(a, u) ≡ u = 1;
□oi(a, a') ≡ a = a';
initially ¬G;
"""


def _files(tmp_path: Path) -> None:
    write(
        tmp_path,
        {
            "low.bat": LOW,
            "high.bat": HIGH,
            "m.map": 'high "high.bat";\nlow "low.bat";\nfluent G ↦ Done;\naction A ↦ ?(B(F) >= 0.7); act()\n',
            "p.golog": 'theory "low.bat";\n?(B(F) >= 0.7); act()\n',
        },
    )


def test_verify_mapping_is_not_proved_by_a_tie(tmp_path: Path) -> None:
    _files(tmp_path)
    assert dsctl("verify-mapping", tmp_path / "m.map", "--exact")[0] == 1  # stuck: incomplete
    code, out = dsctl("verify-mapping", tmp_path / "m.map")
    assert code == 3, out  # was 0, "sound: yes complete: yes"
    assert "comparisons of a float degree of belief within 1e-9 of a number; --exact decides" in out


def test_the_analysis_says_a_tie_decided_it(tmp_path: Path) -> None:
    _files(tmp_path)
    code, out = dsctl("run", tmp_path / "p.golog", "--enumerate", "--json")
    assert json.loads(out)["rounding_ties"] == 1
    code, out = dsctl("run", tmp_path / "p.golog", "--enumerate")
    assert "decided by rounding:" in out and "--exact decides" in out
    code, out = dsctl("run", tmp_path / "p.golog", "--enumerate", "--exact", "--json")
    assert json.loads(out)["rounding_ties"] == 0 and json.loads(out)["stuck_probability"] == "1"


def test_a_property_is_not_decided_by_a_tie(tmp_path: Path) -> None:
    _files(tmp_path)
    prop = 'P>=0.9 [ F "terminated" ]'
    assert dsctl("check-property", tmp_path / "p.golog", prop, "--exact")[0] == 1  # fails: it is stuck
    code, out = dsctl("check-property", tmp_path / "p.golog", prop)
    assert code == 3 and "undecided" in out, out  # was 0, holds


def test_an_exact_tie_is_decided_in_floats_as_exact_arithmetic_does(tmp_path: Path) -> None:
    """.35 / .5 is exactly 0.7 (0.69999999999999996 in floats): the rule makes floats agree with exact
    arithmetic, and the program terminates in both."""
    write(
        tmp_path,
        {
            "low.bat": LOW.replace(
                "0.6999999999: F ∧ ¬Done, 0.3000000001: ¬F ∧ ¬Done", ".35: F ∧ ¬Done, .15: ¬F ∧ ¬Done"
            ),
            "p.golog": 'theory "low.bat";\n?(B(F) >= 0.7); act()\n',
        },
    )
    code, out = dsctl("run", tmp_path / "p.golog", "--enumerate", "--exact", "--json")
    assert json.loads(out)["termination_probability"] == "1"
    code, out = dsctl("run", tmp_path / "p.golog", "--enumerate", "--json")
    assert json.loads(out)["termination_probability"] == 1
