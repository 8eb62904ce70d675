"""The Python interface: loading files through its shared loader."""

from __future__ import annotations

from pathlib import Path

from dsctl import api
from tests.conftest import write

THEORY = "fluent On;\naction flip;\naction look;\n[a] On <-> a = flip & ~On | a != flip & On;\ninitially ~On;\n"


def test_the_shared_loader_never_returns_a_stale_file(tmp_path: Path) -> None:
    write(tmp_path, {"t.bat": THEORY, "p.golog": 'theory "t.bat";\nflip()\n'})
    first = api.load_program(tmp_path / "p.golog")
    assert [a.name for a in first.theory.actions.values()] == ["flip", "look"]
    assert api.load_program(tmp_path / "p.golog") is first  # unchanged files are read once

    (tmp_path / "p.golog").write_text('theory "t.bat";\nlook(); flip()\n', encoding="utf-8")
    second = api.load_program(tmp_path / "p.golog")
    assert second is not first and type(second.main).__name__ == "PSeq"

    (tmp_path / "t.bat").write_text(THEORY.replace("action look;\n", "action look;\naction wait;\n"), encoding="utf-8")
    third = api.load_program(tmp_path / "p.golog")
    assert [a.name for a in third.theory.actions.values()] == ["flip", "look", "wait"]
    assert api.load_theory(tmp_path / "t.bat") is third.theory  # the program and its theory still shared
