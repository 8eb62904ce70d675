"""dsctl's benchmarks: prints a table of figures (Markdown). Not a test: timings depend on the machine.

    python benchmarks/run.py            # everything (a few minutes)
    python benchmarks/run.py --quick    # smaller sizes

Whole-process figures run `python -m dsctl ...` as a user would (best of three); the others time
the library in-process. Where stormpy is installed, the exact-analysis families are also solved by
Storm on the chain dsctl exports, side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import tempfile
import time
from fractions import Fraction
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import families  # noqa: E402

from dsctl.analysis.chain import explore  # noqa: E402
from dsctl.analysis.sampling import sample_many, sample_run  # noqa: E402
from dsctl.analysis.statistics import analyse  # noqa: E402
from dsctl.lang.loader import Loader  # noqa: E402
from dsctl.output.export import to_drn  # noqa: E402
from dsctl.semantics.engine import Engine  # noqa: E402

ROWS: list[tuple[str, str, str, str, str]] = []


def row(what: str, size: str, states: object, seconds: float | None, figure: str) -> None:
    ROWS.append((what, size, str(states), "" if seconds is None else f"{seconds:.3f}", figure))
    print(f"  {what:<44} {size:<10} {states!s:>8} {'' if seconds is None else f'{seconds:8.3f}'} {figure}", flush=True)


def whole(args: list[str], repeat: int = 3) -> tuple[float, str]:
    """Best wall time of a whole dsctl process, and its output."""
    best = float("inf")
    out = ""
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1")
    for _ in range(repeat):
        t = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "dsctl", *args], cwd=ROOT, capture_output=True, text=True, env=env)
        best = min(best, time.perf_counter() - t)
        out = proc.stdout
    return best, out


def timed(fn, repeat: int = 1):  # type: ignore[no-untyped-def]
    best = float("inf")
    result = None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t)
    return best, result


def storm_time(chain) -> float | None:  # type: ignore[no-untyped-def]
    try:
        import stormpy
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.drn"
        p.write_text(to_drn(chain), encoding="utf-8")
        t = time.perf_counter()
        model = stormpy.build_model_from_drn(str(p))
        props = stormpy.parse_properties('P=? [F "terminated"]; R{"actions"}=? [F ("terminated" | "stuck")]')
        for prop in props:
            stormpy.model_checking(model, prop)
        return time.perf_counter() - t


def paper(quick: bool) -> None:
    print("the paper's robot")
    t, out = whole(["run", "domains/robot/robot.golog", "--enumerate", "--json"])
    states = json.loads(out)["states"]
    row("run --enumerate robot.golog (whole process)", "paper", states, t, "goal < 1 s")
    t, out = whole(["run", "domains/robot/goto.golog", "--enumerate", "--json"])
    row("run --enumerate goto.golog, refined", "paper", json.loads(out)["states"], t, "")
    t, _ = whole(["verify-mapping", "domains/robot/goto.map"])
    row("verify-mapping goto.map (whole process)", "paper", "", t, "goal < 1 s")
    prog = Loader().program(ROOT / "domains" / "robot" / "robot.golog")
    engine = Engine(prog)
    n = 2000 if quick else 10_000
    sample_many(engine, 200, 1)  # warm the caches as a long session would
    t, _ = timed(lambda: sample_many(engine, n, 2))
    row("sampling robot.golog (in-process)", f"{n} runs", "", t, f"{n / t:,.0f} runs/s (goal >= 1,000)")
    engine2 = Engine(prog)
    rng = random.Random(3)
    t, _ = timed(lambda: [sample_run(engine2, rng) for _ in range(n // 10)])
    row("sampling with beliefs kept (float weights)", f"{n // 10} runs", "", t, f"{n / 10 / t:,.0f} runs/s")
    t, _ = whole(["run", "domains/robot/robot.golog", "--samples", str(n), "--seed", "1"], repeat=1)
    row("run --samples (whole process)", f"{n} runs", "", t, f"{n / t:,.0f} runs/s")


def family(name: str, sizes: list[int], make) -> None:  # type: ignore[no-untyped-def]
    print(f"{name}: exact analysis")
    for n in sizes:
        with tempfile.TemporaryDirectory() as d:
            path = make(n, Path(d))
            prog = Loader().program(path)
            t_e, chain = timed(lambda: explore(Engine(prog)))  # noqa: B023
            t_a, an = timed(lambda: analyse(chain, top=1))  # noqa: B023
            st = storm_time(chain)
            ratio = f"; Storm {st:.3f} s on the exported chain, dsctl/Storm {(t_e + t_a) / st:.1f}" if st else ""
            row(
                f"{name} explore + analyse",
                f"n={n}",
                chain.n_states,
                t_e + t_a,
                f"{chain.n_states / t_e:,.0f} states/s explored; E[actions] {an.expected_actions:.2f}{ratio}",
            )


def explain_long(quick: bool) -> None:
    print("explaining a long trace")
    with tempfile.TemporaryDirectory() as d:
        prog_path = families.patrol(Path(d))
        prog = Loader().program(prog_path)
        n = 2000 if quick else 10_000
        run = sample_run(Engine(prog), random.Random(5), max_actions=n, keep_beliefs=False)
        trace = Path(d) / "long.trace"
        trace.write_text(", ".join(str(a) for a in run.trace), encoding="utf-8")
        t, out = whole(["explain", "trace", str(trace), "--program", str(prog_path), "--json"], repeat=1)
        ex = json.loads(out)
        row(
            "explain trace (whole process, --json)",
            f"{len(run.trace)} actions",
            "",
            t,
            f"{ex['status']}, {len(ex['hl_trace'])} high-level actions (goal < 2 s)",
        )
        t, out = whole(["explain", "trace", str(trace), "--program", str(prog_path)], repeat=1)
        row("explain trace (whole process, table)", f"{len(run.trace)} actions", "", t, "")


def verify_places(sizes: list[int]) -> None:
    print("verify-mapping: a corridor with k named places")
    for k in sizes:
        with tempfile.TemporaryDirectory() as d:
            path = families.places(k, Path(d))
            t, out = whole(["verify-mapping", str(path), "--json"], repeat=1)
            v = json.loads(out)
            row(
                "verify-mapping places (whole process)",
                f"k={k}",
                v["pairs"],
                t,
                f"sound {v['sound']}, complete {v['complete']}, {v['ll_states']} low-level states",
            )


def verify_gripper(bounds: list[int]) -> None:
    print("verify-mapping: the noisy gripper at θ = 0.95 (infinitely many pairs, explored best-first)")
    for n in bounds:
        t, out = whole(
            ["verify-mapping", "domains/gripper/pick.map", "--threshold", "0.95", "--max-pairs", str(n), "--json"],
            repeat=1,
        )
        v = json.loads(out)
        pick = next(a for a in v["actions"] if a["action"] == "pick()")
        row(
            "verify-mapping pick.map -t 0.95 (whole process)",
            f"{n} pairs",
            v["ll_states"],
            t,
            f"{v['pairs_expanded'] / t:,.0f} pairs/s; depth {v['depth']}, margin {v['margin']:.4f}, "
            f"error of pick {pick['error']:.4f}",
        )


def gripper() -> None:
    """The belief-threshold loop whose chain never closes: time to the --epsilon stopping rule."""
    print("the gripper's retry loop (an infinite chain, stopped at --epsilon)")
    for eps in ("1e-10", "1e-30"):
        for mode in ([], ["--exact"]):
            t, out = whole(["run", "domains/gripper/retry.golog", "--enumerate", "--epsilon", eps, *mode, "--json"])
            d = json.loads(out)
            label = f"run --enumerate retry.golog {'exact' if mode else 'float'}"
            row(
                label,
                f"eps {eps}",
                d["states"],
                t,
                f"unexplored {float(Fraction(str(d['unexplored_probability']))):.1e} (goal < 3 s)",
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes")
    args = ap.parse_args()
    print(f"dsctl benchmarks, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    paper(args.quick)
    gripper()
    family("corridor", [10, 20, 40] if args.quick else [10, 20, 40, 80, 160], families.corridor)
    family("grid", [3, 4] if args.quick else [3, 4, 5, 6, 8], families.grid)
    explain_long(args.quick)
    verify_places([2, 3] if args.quick else [2, 3, 4, 6, 8])
    verify_gripper([200] if args.quick else [200, 2000])
    print()
    print("| benchmark | size | states | seconds | figure |")
    print("| --- | --- | --- | --- | --- |")
    for r in ROWS:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
