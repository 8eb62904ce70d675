"""docs/ARCHITECTURE.md's claims about the code, held by tests: the direction of the imports between
the stages (lazy imports inside functions included), rich only in output/, numpy and scipy only in
analysis/, and every diagnostic code dsctl raises in the page's table of codes."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGE = ROOT / "dsctl"

# The stages, lowest first: a module may import its own stage and the stages below it, never one above.
# lang and semantics stand side by side (the front end's languages, and one step of the semantics):
# neither imports the other. The front ends (cli, api, the entry point, the online loop and the shipped
# simulator) stand on top.
LEVEL = {
    "base": 0,  # span.py, numbers.py, diagnostics.py, sources.py, and the package's __init__
    "core": 1,
    "lang": 2,
    "semantics": 2,
    "analysis": 3,
    "output": 4,
    "front": 5,
}
BASE = {"span", "numbers", "diagnostics", "sources", ""}
FRONT = {"cli", "api", "start", "__main__", "online", "sim"}

# Imports that break the direction today, each with what it is for; remove a line when its import goes.
KNOWN: dict[tuple[str, str], str] = {
    ("dsctl.lang.checks", "dsctl.semantics"): "dsctl check evaluates the axioms in the model's worlds",
    ("dsctl.semantics.engine", "dsctl.lang"): "Engine.parse_world parses the user's --world text",
    ("dsctl.output.render.console", "dsctl.start"): "start.reader_gone, for a closed standard output",
}
# Third-party packages that only some stages may import.
ONLY_IN = {"rich": {"output"}, "numpy": {"analysis"}, "scipy": {"analysis"}}
KNOWN_THIRD_PARTY: dict[tuple[str, str], str] = {}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def stage(module: str) -> str:
    """The stage of a module of dsctl: its first part below dsctl, or base / front."""
    first = module.split(".")[1] if "." in module else ""
    if first in BASE:
        return "base"
    if first in FRONT:
        return "front"
    assert first in LEVEL, f"{module}: a package of dsctl that ARCHITECTURE.md does not place in a stage"
    return first


def imports(path: Path) -> list[tuple[str, int]]:
    """Every module ``path`` imports, anywhere in it (inside functions and TYPE_CHECKING blocks too),
    as absolute names, with the line."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    found: list[tuple[str, int]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found.append((name, node.lineno))
            # ``from . import check`` imports the module dsctl.cli.check (and ``from .. import __version__`` a name)
            found += [
                (f"{name}.{a.name}", node.lineno)
                for a in node.names
                if node.module is None and _is_module(f"{name}.{a.name}")
            ]
    return found


def _is_module(name: str) -> bool:
    path = ROOT.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


MODULES = sorted(PACKAGE.rglob("*.py"))


def test_every_module_is_in_a_stage() -> None:
    assert len(MODULES) > 100
    for path in MODULES:
        stage(module_name(path))


def test_imports_point_down_the_stages() -> None:
    wrong: list[str] = []
    used: set[tuple[str, str]] = set()
    for path in MODULES:
        here = module_name(path)
        for name, line in imports(path):
            if not (name == "dsctl" or name.startswith("dsctl.")):
                continue
            there = stage(name)
            if there == stage(here) or LEVEL[there] < LEVEL[stage(here)]:
                continue  # (lang and semantics share a level: neither may import the other)
            key = next((k for k in KNOWN if here == k[0] and (name + ".").startswith(k[1] + ".")), None)
            if key is not None:
                used.add(key)
                continue
            wrong.append(f"{path.relative_to(ROOT)}:{line}: {stage(here)} imports {name} ({there})")
    assert not wrong, "imports against the direction of the stages:\n" + "\n".join(wrong)
    assert used == set(KNOWN), f"no longer imported, remove from KNOWN: {set(KNOWN) - used}"


def test_third_party_packages_stay_in_their_stages() -> None:
    wrong: list[str] = []
    used: set[tuple[str, str]] = set()
    for path in MODULES:
        here = module_name(path)
        for name, line in imports(path):
            top = name.split(".")[0]
            if top in ONLY_IN and stage(here) not in ONLY_IN[top]:
                if (here, top) in KNOWN_THIRD_PARTY:
                    used.add((here, top))
                    continue
                wrong.append(f"{path.relative_to(ROOT)}:{line}: {name} outside {sorted(ONLY_IN[top])}")
    assert not wrong, "\n".join(wrong)
    assert used == set(KNOWN_THIRD_PARTY), f"no longer imported, remove: {set(KNOWN_THIRD_PARTY) - used}"


def _code_ranges() -> list[tuple[str, int, int]]:
    """The codes ARCHITECTURE.md's table covers: each row's first column, ranges (E700–E743) and single codes."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    table = text[text.index("## Diagnostic codes") :]
    table = table[: table.index("\n## ", 5)] if "\n## " in table[5:] else table
    ranges: list[tuple[str, int, int]] = []
    for row in table.splitlines():
        if not row.startswith("| ") or row.startswith("| range") or row.startswith("| ---"):
            continue
        first = row.split("|")[1]
        for a, b in re.findall(r"([EW]\d{3})(?:–([EW]\d{3}))?", first):
            ranges.append((a[0], int(a[1:]), int((b or a)[1:])))
    return ranges


def test_every_diagnostic_code_is_in_the_table() -> None:
    ranges = _code_ranges()
    assert len(ranges) >= 10
    codes: dict[str, str] = {}
    for path in MODULES:
        for code in re.findall(r"""["']([EW]\d{3})["']""", path.read_text(encoding="utf-8")):
            codes.setdefault(code, str(path.relative_to(ROOT)))
    assert len(codes) > 50
    missing = {
        c: where
        for c, where in sorted(codes.items())
        if not any(c[0] == k and lo <= int(c[1:]) <= hi for k, lo, hi in ranges)
    }
    assert not missing, f"codes dsctl raises that docs/ARCHITECTURE.md's table does not cover: {missing}"


@pytest.mark.parametrize("claim", ["only `output` imports rich", "numpy and scipy are\nfor the analysis"])
def test_the_page_still_makes_the_claims_these_tests_hold(claim: str) -> None:
    assert claim in (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
