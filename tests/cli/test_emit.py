"""``emit``: the one path by which a command shows its result (text or JSON on standard output, the
HTML and CSV files through the checked, atomic writing path), and the commands that use it."""

from __future__ import annotations

import ast
import json
from pathlib import Path
from typing import Any

import pytest

from dsctl.cli.app import Outputs, State, emit
from dsctl.output.views import View

from ..conftest import ROOT

order: list[str] = []


def _view(json_line: bool = False) -> View:
    """A view that records which of its formats were built, in order."""

    def text(out: Any) -> None:
        order.append("text")
        out.print("the text", markup=False)

    def obj() -> object:
        order.append("json")
        return {"a": [1, 2]}

    def html() -> str:
        order.append("html")
        return "<p>report</p>"

    def csv() -> str:
        order.append("csv")
        return "a,b\n"

    return View(text=text, json=obj, html=html, csv=csv, json_line=json_line)


def test_files_first_then_the_text(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    order.clear()
    html, csv = tmp_path / "r.html", tmp_path / "b.csv"
    emit(State(False, False, 80), _view(), Outputs(html=html, csv=csv))
    assert order == ["html", "csv", "text"]
    assert html.read_text() == "<p>report</p>" and csv.read_text() == "a,b\n"
    captured = capsys.readouterr()
    assert captured.out == "the text\n"
    assert f"wrote HTML report to {html}" in captured.err and f"wrote beliefs to {csv}" in captured.err


def test_json_indented_or_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    order.clear()
    emit(State(False, False, 80), _view(), Outputs(as_json=True))
    out = capsys.readouterr().out
    assert order == ["json"] and out.count("\n") > 1 and json.loads(out) == {"a": [1, 2]}
    emit(State(False, False, 80), _view(json_line=True), Outputs(as_json=True))
    assert capsys.readouterr().out == '{"a":[1,2]}\n'
    emit(State(False, False, 80), View(text=lambda out: None, json=None), Outputs(as_json=True))
    assert capsys.readouterr().out == ""  # a text-only heading says nothing in JSON


def test_a_file_the_result_does_not_have_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no beliefs"):
        emit(State(False, False, 80), View(text=lambda out: None, json=dict), Outputs(csv=tmp_path / "b.csv"))
    assert not (tmp_path / "b.csv").exists()


SHOWN_BY_EMIT = ["run.py", "explain.py", "verify.py", "monitor.py", "online.py"]


@pytest.mark.parametrize("name", SHOWN_BY_EMIT)
def test_the_commands_show_their_results_through_emit(name: str) -> None:
    tree = ast.parse((ROOT / "dsctl" / "cli" / name).read_text(encoding="utf-8"))
    calls = {"emit": 0}
    wrong = []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef) or fn.name == "_input_error":  # verify's input errors: not a result
            continue
        for node in ast.walk(fn):
            if not isinstance(node, ast.Call):
                continue
            f = node.func
            if isinstance(f, ast.Name) and f.id == "emit":
                calls["emit"] += 1
            if isinstance(f, ast.Name) and f.id == "_write":
                wrong.append(f"{fn.name}:{node.lineno}: _write")
            if ast.unparse(f) in ("jsonout.dumps", "jsonout.line", "click.echo"):
                wrong.append(f"{fn.name}:{node.lineno}: {ast.unparse(f)}")
            if isinstance(f, ast.Attribute) and f.attr == "print" and "err" not in ast.unparse(f.value):
                wrong.append(f"{fn.name}:{node.lineno}: {ast.unparse(f)}")
    assert calls["emit"] > 0 and not wrong, wrong
