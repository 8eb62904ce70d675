"""Every file under domains/ is a test case: it parses, and it checks as expected."""

from __future__ import annotations

from pathlib import Path

import pytest

from dsctl.lang.checks import check_paths
from tests.conftest import ROOT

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
        # the paper's printed text: its errors are the two E710s of robot-as-printed.bat (tested in detail
        # below and in the README walkthrough), wherever the file that names it is
        where = sorted({Path(str(d.span.path)).name for d in errors if d.span is not None})
        assert sorted(d.code for d in errors) == EXPECTED_AS_PRINTED[path.name], [d.message for d in errors]
        assert where == (["robot-as-printed.bat"] if errors else [])
        return
    # broken/ holds mappings broken in what they mean, not in how they are written: they check cleanly,
    # and verify-mapping's corpus tests find their defects
    assert not errors, "\n".join(f"{d.span}: {d.code} {d.message}" for d in errors)


EXPECTED_AS_PRINTED = {
    "goto-as-printed.bat": [],
    "goto-as-printed.map": ["E710", "E710"],
    "robot-as-printed.bat": ["E710", "E710"],
    "robot-as-printed.golog": ["E710", "E710"],
}


def test_every_as_printed_file_has_its_expected_errors() -> None:
    assert sorted(p.name for p in TOP if defective(p)) == sorted(EXPECTED_AS_PRINTED)


def test_as_printed_theory_reports_the_defects_check_can_see() -> None:
    _, diags = check_paths([str(ROOT / "domains" / "robot" / "robot-as-printed.bat")])
    codes = sorted(d.code for d in diags)
    assert codes == ["E710", "E710", "W101", "W210", "W210"]
    free = sorted((d.span.line, d.span.column) for d in diags if d.code == "W210" and d.span is not None)
    assert free == [(15, 44), (20, 35)]  # l in the Loc axiom, x in the likelihood axiom


@pytest.mark.parametrize("path", [p for p in FILES if p.suffix == ".trace"], ids=lambda p: p.name)
def test_trace_files_parse(path: Path) -> None:
    from dsctl.lang.parse import parse_file

    res = parse_file(path)
    assert res.tree is not None and not res.diagnostics
    assert res.tree.actions  # type: ignore[union-attr]


def _lark_trace(text: str):
    from dsctl.lang.parse.builder import Builder, wrap_file
    from dsctl.lang.parse.grammar import lark_parser

    return wrap_file("trace", "t", Builder("t").transform(lark_parser("trace").parse(text)))


def test_the_fast_trace_reader_reads_as_the_grammar_does() -> None:
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from dsctl.lang.parse.trace import fast_trace

    for path in [p for p in FILES if p.suffix == ".trace"]:
        text = path.read_text(encoding="utf-8")
        assert fast_trace(text, "t") == _lark_trace(text)

    value = st.one_of(st.integers(-30, 30).map(str), st.sampled_from(["near", "far", ".5", "−1", "2.25"]))
    action = st.tuples(st.sampled_from(["sonar", "move", "go", "a'"]), st.lists(value, max_size=3), st.booleans()).map(
        lambda t: t[0] + ("(" + ", ".join(t[1]) + ")" if t[1] or t[2] else "")
    )
    seps = st.sampled_from([", ", ",", "\n", " ", ",\n  // note\n"])

    @settings(max_examples=150, deadline=None)
    @given(st.lists(action, max_size=6), seps, st.sampled_from([("", ""), ("<", ">"), ("⟨", "⟩"), ("z = ⟨", "⟩")]))
    def same(actions: list[str], sep: str, brackets: tuple[str, str]) -> None:
        text = brackets[0] + sep.join(actions) + brackets[1]
        assert fast_trace(text, "t") == _lark_trace(text)

    same()
