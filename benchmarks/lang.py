"""What reading the paper's robot files costs dsctl's language front end, in CPU milliseconds, each
figure the best of several fresh processes (bytecode cached, as for an installed dsctl):

- importing ``dsctl.lang.syntax`` (the syntax node classes);
- loading the built parsers of .bat and .map from the private cache;
- the first parse of robot.bat, goto.bat and goto.map, with lark's own scanners and with dsctl's
  (``dsctl/lang/parse/lexer.py``: the same tokens);
- the same parse once the scanners are built (a second file of the language).

    python benchmarks/lang.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_CHILD = r"""
import sys, time
import dataclasses, fractions, typing, operator, re  # the standard library is not the front end's cost
t = time.process_time()
import dsctl.lang.syntax
syntax = time.process_time() - t
from dsctl.lang.parse import grammar as G
from dsctl.lang.parse.lexer import faster_lexing
from dsctl.lang.parsercache import cached_parser
t = time.process_time()
parsers = {k: cached_parser(k, G.grammar_texts(k), G.parser_options(k), lambda k=k: G.build_parser(k, G.grammar_texts(k)))
           for k in ("bat", "map")}
load = time.process_time() - t
if sys.argv[1] == "dsctl":
    parsers = {k: faster_lexing(p) for k, p in parsers.items()}
files = [("bat", "domains/robot/robot.bat"), ("bat", "domains/robot/goto.bat"), ("map", "domains/robot/goto.map")]
texts = [(k, open(f, encoding="utf-8").read()) for k, f in files]
t = time.process_time()
for k, text in texts:
    parsers[k].parse(text)
first = time.process_time() - t
t = time.process_time()
for k, text in texts:
    parsers[k].parse(text)
again = time.process_time() - t
print(syntax, load, first, again)
"""


def _measure(scanners: str, env: dict[str, str]) -> list[float]:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, scanners], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    return [float(x) * 1000 for x in out.stdout.split()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="fresh processes per figure (best is shown)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env.update(PYTHONPYCACHEPREFIX=str(Path(tmp) / "pyc"), DSCTL_CACHE_DIR=str(Path(tmp) / "parsers"))
        env["PYTHONPATH"] = str(ROOT)
        _measure("lark", env)  # compiles the bytecode and fills the parser cache
        best: dict[str, list[float]] = {}
        for _ in range(args.repeat):
            for scanners in ("lark", "dsctl"):
                got = _measure(scanners, env)
                best[scanners] = [min(a, b) for a, b in zip(best.get(scanners, got), got)]
    lark, ours = best["lark"], best["dsctl"]
    print(f"CPU ms, best of {args.repeat} processes")
    print(f"  import dsctl.lang.syntax                {ours[0]:7.1f}")
    print(f"  load the .bat and .map parsers          {ours[1]:7.1f}")
    print(f"  first parse of the robot files  lark's scanners {lark[2]:7.1f}   dsctl's {ours[2]:7.1f}")
    print(f"  the same parse again            lark's scanners {lark[3]:7.1f}   dsctl's {ours[3]:7.1f}")


if __name__ == "__main__":
    main()
