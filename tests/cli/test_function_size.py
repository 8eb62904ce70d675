"""Functions of the command line a reader can hold (issue 19, item 6): none over 100 lines (from ``def``
to its last line, nested functions included), none of cyclomatic complexity 30 or more."""

from __future__ import annotations

import ast

import pytest

from ..conftest import ROOT

CLI = ROOT / "dsctl" / "cli"
MAX_LINES = 100
MAX_COMPLEXITY = 29

_BRANCHES = (ast.If, ast.IfExp, ast.For, ast.AsyncFor, ast.While, ast.ExceptHandler, ast.With, ast.AsyncWith,
             ast.Assert, ast.comprehension, ast.match_case)  # fmt: skip


def complexity(fn: ast.AST) -> int:
    """McCabe's number as radon counts it, near enough (stricter than ruff's C901, which leaves out the
    conditional expressions and ``and``/``or``): one, plus one per branch, loop, handler, ``with``,
    case, comprehension (and its conditions) and each further operand of ``and``/``or``."""
    n = 1
    for node in ast.walk(fn):
        if isinstance(node, _BRANCHES):
            n += 1 + (len(node.ifs) if isinstance(node, ast.comprehension) else 0)
        elif isinstance(node, ast.BoolOp):
            n += len(node.values) - 1
    return n


def _functions() -> list[tuple[str, ast.FunctionDef | ast.AsyncFunctionDef]]:
    out = []
    for path in sorted(CLI.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                out.append((f"{path.name}:{node.lineno} {node.name}", node))
    return out


FUNCTIONS = _functions()


@pytest.mark.parametrize(("where", "fn"), FUNCTIONS, ids=[w for w, _ in FUNCTIONS])
def test_no_function_of_the_cli_is_too_long_or_too_branched(where: str, fn: ast.FunctionDef) -> None:
    assert fn.end_lineno is not None
    assert fn.end_lineno - fn.lineno + 1 <= MAX_LINES, where
    assert complexity(fn) <= MAX_COMPLEXITY, where


def test_the_measure_can_fail() -> None:
    assert len(FUNCTIONS) > 30
    big = ast.parse("def f(a, b):\n" + "".join(f"    if a == {i} and b:\n        pass\n" for i in range(15)))
    assert complexity(big.body[0]) == 31
    assert complexity(ast.parse("def g():\n    return [x for x in y if x if not x]\n").body[0]) == 4
