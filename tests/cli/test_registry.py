"""Every command a module of dsctl/cli/ declares is one ``dsctl`` has: a command module that cli/__init__.py
forgets to import would silently not exist (and docs/cli.md's test, which iterates the registered
commands, would not see it either)."""

from __future__ import annotations

import json
import re
import subprocess
import sys

from tests.conftest import ROOT

# @main.command(...) or @main.group(...), then (after its options) the decorated function: its name is the
# command's unless the decorator names it
_DECLARED = re.compile(r'^@main\.(?:command|group)\((?:"([\w-]+)")?.*?^def (\w+)', re.MULTILINE | re.DOTALL)


def declared_commands() -> dict[str, str]:
    """The top-level commands declared in dsctl/cli/, by name, with the module that declares each."""
    found: dict[str, str] = {}
    for path in sorted((ROOT / "dsctl" / "cli").glob("*.py")):
        for named, func in _DECLARED.findall(path.read_text(encoding="utf-8")):
            found[named or func.replace("_", "-")] = path.stem
    return found


def test_every_declared_command_is_registered() -> None:
    declared = declared_commands()
    assert {"check", "show", "run", "explain", "verify-mapping", "export", "monitor", "simulate"} <= set(declared)
    # a fresh interpreter: this test process may have imported the command modules one by one already
    code = "import json; from dsctl.cli import main; print(json.dumps(sorted(main.commands)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    registered = set(json.loads(out.stdout))
    missing = {name: module for name, module in declared.items() if name not in registered}
    assert not missing, f"declared but not registered (import the module in dsctl/cli/__init__.py): {missing}"
    assert registered == set(declared), registered ^ set(declared)
