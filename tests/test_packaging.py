"""The grammars live at the top of the source tree, in grammars/, the only copy: a built wheel puts
exactly those files inside the package (dsctl/grammars/), and dsctl installed from it reads them there,
whatever folder it runs in. A source tree reads grammars/ itself."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from dsctl.lang.parse.grammar import grammar_dir
from tests.conftest import ROOT

GRAMMARS = ROOT / "grammars"


def test_the_source_tree_has_one_copy_of_the_grammars() -> None:
    assert sorted(p.name for p in GRAMMARS.glob("*.lark")) == [
        "bat.lark",
        "common.lark",
        "golog.lark",
        "map.lark",
        "program.lark",
        "trace.lark",
    ]
    assert not list((ROOT / "dsctl").rglob("*.lark"))  # no second copy inside the package's sources
    assert grammar_dir() == GRAMMARS.resolve()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(ROOT)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    wheels = list(out.glob("dsctl-*.whl"))
    if build.returncode != 0 or len(wheels) != 1:
        pytest.skip(f"a wheel could not be built here (pip said: {build.stderr.strip()[-300:]})")
    return wheels[0]


def test_a_wheel_carries_the_grammars_inside_the_package(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as z:
        shipped = {n.removeprefix("dsctl/grammars/"): z.read(n) for n in z.namelist() if n.endswith(".lark")}
    assert shipped == {p.name: p.read_bytes() for p in GRAMMARS.glob("*.lark")}


def test_dsctl_installed_from_the_wheel_reads_its_own_grammars(wheel: Path, tmp_path: Path) -> None:
    target = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--quiet", "--target", str(target), str(wheel)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    program = ROOT / "domains" / "robot" / "robot.golog"
    code = (
        "import sys\n"
        "from dsctl.lang.parse.grammar import grammar_dir\n"
        "from dsctl.cli import main\n"
        "print(grammar_dir())\n"
        f"main(['check', {str(program)!r}])\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    run = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr
    first, rest = run.stdout.split("\n", 1)
    assert Path(first) == (target / "dsctl" / "grammars").resolve()
    assert "0 errors" in rest
