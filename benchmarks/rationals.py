"""Exact arithmetic backends side by side: Python's Fraction, gmpy2's mpq, python-flint's fmpq.

    python benchmarks/rationals.py            # every workload, best of three
    python benchmarks/rationals.py --quick    # best of one, smaller corridors

The first row is the floor every command pays (start-up: imports, parsing); a backend's import is
part of it. Each workload is a whole `python -m dsctl ...` process in exact mode, run once per installed
backend (chosen with DSCTL_RATIONALS), timed as CPU seconds (user + system, best of the repeats).
The outputs (JSON) of every backend must be byte-identical to Fraction's: the script says so for
each workload and exits 1 if one differs. Bytecode is compiled once into a temporary folder first,
as an installed dsctl has it. Not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import families  # noqa: E402

BACKENDS = {"fraction": "fractions", "gmpy2": "gmpy2", "flint": "flint"}


def installed() -> list[str]:
    return [b for b, mod in BACKENDS.items() if mod == "fractions" or importlib.util.find_spec(mod)]


def workloads(folder: Path, quick: bool) -> list[tuple[str, list[str]]]:
    out = [
        ("check robot.golog (start-up: imports, parsing)", ["check", "domains/robot/robot.golog"]),
        ("run --enumerate --exact sonar3.golog", ["run", "--enumerate", "--exact", "domains/textbook/sonar3.golog"]),
        ("run --enumerate --exact robot.golog", ["run", "--enumerate", "--exact", "domains/robot/robot.golog"]),
    ]
    for n in (10, 20) if quick else (10, 20, 40):
        sub = folder / f"corridor{n}"
        sub.mkdir()
        prog = families.corridor(n, sub)
        out.append((f"run --enumerate --exact corridor n={n}", ["run", "--enumerate", "--exact", str(prog)]))
    out.append(("verify-mapping goto.map --exact", ["verify-mapping", "domains/robot/goto.map", "--exact"]))
    # float beliefs against the exact θ (with --exact, a θ below 1 explores without end: beliefs
    # that are never θ-sure keep new exact weights)
    out.append(
        (
            "verify-mapping pick.map --threshold 0.95",
            ["verify-mapping", "domains/gripper/pick.map", "--threshold", "0.95"],
        )
    )
    return out


def run(args: list[str], backend: str, env: dict[str, str]) -> tuple[float, bytes, int]:
    """CPU seconds of one whole process, its standard output and exit status."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        [sys.executable, "-m", "dsctl", *args, "--json"],
        cwd=ROOT,
        env={**env, "DSCTL_RATIONALS": backend},
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        check=False,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, proc.stdout, proc.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="best of one, smaller corridors")
    ap.add_argument(
        "--repeat", type=int, default=None, help="runs per workload and backend (default 3, 1 with --quick)"
    )
    opts = ap.parse_args()
    repeat = opts.repeat or (1 if opts.quick else 3)
    backends = installed()
    missing = [b for b in BACKENDS if b not in backends]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(folder / "pycache")
        for b in backends:  # compile bytecode, import every backend once
            run(["check", "domains/robot/robot.golog"], b, env)
        print(f"backends: {', '.join(backends)}" + (f" (not installed: {', '.join(missing)})" if missing else ""))
        print(f"CPU seconds of the whole process, best of {repeat}; ratio = Fraction / backend\n")
        header = "| workload | " + " | ".join(backends) + " | outputs |"
        print(header)
        print("|" + " --- |" * (len(backends) + 2))
        differ = False
        for title, args in workloads(folder, opts.quick):
            cells, reference = [], None
            same = True
            base = None
            for b in backends:
                best, out, rc = min(run(args, b, env) for _ in range(repeat))
                if reference is None:
                    reference, base = (out, rc), best
                    cells.append(f"{best:.2f}")
                else:
                    same = same and (out, rc) == reference
                    cells.append(f"{best:.2f} ({base / best:.1f}x)" if best else f"{best:.2f}")
            differ = differ or not same
            verdict = "identical" if same else "DIFFER"
            print(f"| {title} | " + " | ".join(cells) + f" | {verdict} |", flush=True)
    if differ:
        print("\nsome backend's output differs from Fraction's", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
