"""Shared roots and helpers of the tests: the repository's folders, and the command line run in-process."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any

from click.testing import CliRunner

from dsctl.cli import main
from dsctl.numbers import Rational

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = ROOT / "domains"
ROBOT = DOMAINS / "robot"
TEXTBOOK = DOMAINS / "textbook"
DELIVERY = DOMAINS / "delivery"
BROKEN = DOMAINS / "broken"
GOLDEN = ROOT / "tests" / "golden"


def dsctl(*args: object) -> tuple[int, str]:
    """Run dsctl in-process without colour; its exit code and output."""
    res = CliRunner().invoke(main, ["--no-color", *(str(a) for a in args)], catch_exceptions=False)
    return res.exit_code, res.output


def usage_error(code: str, *args: object) -> str:
    """Run dsctl and require the usage error ``code`` (exit 2 with ``error[CODE]``): exit 2 alone would also
    pass for an option click does not know, such as one that was renamed."""
    exit_code, out = dsctl(*args)
    assert exit_code == 2, out
    assert f"error[{code}]" in out, out
    return out


def dsctl_json(*args: object) -> tuple[int, Any]:
    """Run dsctl with ``--json``; its exit code and the parsed output."""
    code, out = dsctl(*args, "--json")
    return code, json.loads(out)


def write(folder: Path, files: dict[str, str]) -> None:
    """Write ``files`` (name to text) into ``folder``."""
    for name, text in files.items():
        (folder / name).write_text(text, encoding="utf-8")


def num(v: object) -> Fraction | float:
    """A number of a result (an exact or a float value), for arithmetic in assertions."""
    assert isinstance(v, (Rational, float, int)) and not isinstance(v, bool), v
    return v
