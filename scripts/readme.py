"""Fill in (or check) the outputs of the commands shown in README.md and docs/*.md.

Every fenced block marked ``console`` holds one command, a line starting with ``$ ``, followed by its
output. ``python scripts/readme.py`` runs each command from the repository's top folder (100 columns,
no colour) and writes its real output into the block; ``--check`` only compares and exits 1 on a
difference. Name files to restrict it to them (``python scripts/readme.py docs/cli.md``). The test
suite runs the check, so the documentation cannot drift from what dsctl prints.
"""

from __future__ import annotations

import difflib
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```console\n\$ (?P<cmd>[^\n]*)\n(?P<out>.*?)```", re.S)


def documents() -> list[Path]:
    """Every file whose console blocks are checked: the README and all of docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def run_command(cmd: str) -> str:
    """The output (stdout and stderr, as a terminal would show them) of one documented command."""
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1", TERM="dumb", PYTHONHASHSEED="0")
    shell_cmd = re.sub(r"(^|\|\s*|&&\s*)dsctl\b", lambda m: m.group(1) + f'"{sys.executable}" -m dsctl', cmd)
    proc = subprocess.run(shell_cmd, shell=True, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    lines = [line.rstrip() for line in out.splitlines()]
    return "\n".join(lines).strip("\n") + "\n"


def blocks(text: str) -> list[re.Match[str]]:
    return list(BLOCK.finditer(text))


def process(path: Path, check: bool) -> tuple[int, int]:
    """Rewrite (or, with check, compare) the console blocks of one file: (blocks, differing blocks)."""
    name = path.relative_to(ROOT).as_posix()
    text = path.read_text(encoding="utf-8")
    out: list[str] = []
    pos = 0
    bad = 0
    found = blocks(text)
    for m in found:
        want = run_command(m.group("cmd"))
        if check and m.group("out") != want:
            bad += 1
            print(f"{name}: the output of `{m.group('cmd')}` differs:", file=sys.stderr)
            sys.stderr.writelines(
                difflib.unified_diff(m.group("out").splitlines(True), want.splitlines(True), name, "dsctl")
            )
        out.append(text[pos : m.start()])
        out.append(f"```console\n$ {m.group('cmd')}\n{want}```")
        pos = m.end()
    out.append(text[pos:])
    if not check:
        new = "".join(out)
        if new != text:
            path.write_text(new, encoding="utf-8")
    return len(found), bad


def main(argv: list[str]) -> int:
    check = "--check" in argv
    named = [ROOT / a for a in argv if not a.startswith("-")]
    total = bad = 0
    for path in named or documents():
        n, b = process(path.resolve(), check)
        total += n
        bad += b
    if check:
        if bad:
            print(
                f"{bad} of {total} command outputs differ; run `python scripts/readme.py` and look at the diff",
                file=sys.stderr,
            )
        return 1 if bad else 0
    print(f"updated {total} command outputs in {len(named or documents())} files")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
