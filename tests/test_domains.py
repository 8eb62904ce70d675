"""Every file under domains/ is a test case: it parses, and it checks as expected."""

from __future__ import annotations

from pathlib import Path

import pytest

from dsctl.loader import check_paths

ROOT = Path(__file__).resolve().parents[1]
FILES = sorted(p for p in (ROOT / "domains").rglob("*") if p.suffix in (".bat", ".golog", ".map", ".trace"))
TOP = [p for p in FILES if p.suffix != ".trace"]


def defective(p: Path) -> bool:
    return "-as-printed" in p.name


def test_there_are_domain_files() -> None:
    assert any(p.name == "robot.golog" for p in FILES)
    assert len(FILES) >= 10


@pytest.mark.parametrize("path", TOP, ids=lambda p: str(p.relative_to(ROOT)))
def test_domain_file_checks(path: Path) -> None:
    _, diags = check_paths([str(path)])
    errors = [d for d in diags if d.is_error]
    if defective(path):
        return  # the defects each shows are tested below and in the README walkthrough
    if path.parent.name == "broken":
        return  # broken mappings check cleanly or not; verify-mapping's corpus tests judge them
    assert not errors, "\n".join(f"{d.span}: {d.code} {d.message}" for d in errors)


def test_as_printed_theory_reports_the_defects_check_can_see() -> None:
    _, diags = check_paths([str(ROOT / "domains" / "robot" / "robot-as-printed.bat")])
    codes = sorted(d.code for d in diags)
    assert codes == ["E710", "E710", "W101", "W210", "W210"]
    free = sorted((d.span.line, d.span.column) for d in diags if d.code == "W210")
    assert free == [(15, 44), (20, 35)]  # l in the Loc axiom, x in the likelihood axiom


@pytest.mark.parametrize("path", [p for p in FILES if p.suffix == ".trace"], ids=lambda p: p.name)
def test_trace_files_parse(path: Path) -> None:
    from dsctl.parse import parse_file

    res = parse_file(path)
    assert res.tree is not None and not res.diagnostics
    assert res.tree.actions  # type: ignore[union-attr]
