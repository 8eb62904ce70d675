"""Fill in (or check) the outputs of the commands shown in README.md.

Every fenced block marked ``console`` holds one command, a line starting with ``$ ``, followed by its
output. ``python scripts/readme.py`` runs each command from the repository's top folder (100 columns,
no colour) and writes its real output into the block; ``--check`` only compares and exits 1 on a
difference. The test suite runs the check, so the README cannot drift from what dsctl prints.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```console\n\$ (?P<cmd>[^\n]*)\n(?P<out>.*?)```", re.S)


def run_command(cmd: str) -> str:
    """The output (stdout and stderr, as a terminal would show them) of one README command."""
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1", TERM="dumb", PYTHONHASHSEED="0")
    shell_cmd = re.sub(r"(^|\|\s*|&&\s*)dsctl\b", lambda m: m.group(1) + f'"{sys.executable}" -m dsctl', cmd)
    proc = subprocess.run(shell_cmd, shell=True, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    lines = [line.rstrip() for line in out.splitlines()]
    return "\n".join(lines).strip("\n") + "\n"


def blocks(text: str) -> list[re.Match[str]]:
    return list(BLOCK.finditer(text))


def main(argv: list[str]) -> int:
    path = ROOT / "README.md"
    text = path.read_text(encoding="utf-8")
    check = "--check" in argv
    out: list[str] = []
    pos = 0
    bad = 0
    for m in blocks(text):
        want = run_command(m.group("cmd"))
        if check and m.group("out") != want:
            bad += 1
            print(f"README.md: the output of `{m.group('cmd')}` differs:", file=sys.stderr)
            import difflib

            sys.stderr.writelines(
                difflib.unified_diff(m.group("out").splitlines(True), want.splitlines(True), "README.md", "dsctl")
            )
        out.append(text[pos : m.start()])
        out.append(f"```console\n$ {m.group('cmd')}\n{want}```")
        pos = m.end()
    out.append(text[pos:])
    if check:
        return 1 if bad else 0
    path.write_text("".join(out), encoding="utf-8")
    print(f"updated {len(blocks(text))} command outputs in README.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
