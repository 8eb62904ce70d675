"""dsctl's benchmarks: prints a table of figures (Markdown). Not a test: timings depend on the machine.

    python benchmarks/run.py            # everything (a few minutes)
    python benchmarks/run.py --quick    # smaller sizes

Whole-process figures are the CPU time (user + system) of `python -m dsctl ...` run from this
checkout, best of three, as an installed dsctl runs: with every module's bytecode already compiled.
pip compiles an installed package's bytecode once, at install time; here the benchmark does it once
before the first measurement (`compileall` of dsctl/, into its __pycache__ folders), and the child
processes run with PYTHONDONTWRITEBYTECODE unset, so that they read that bytecode (and the
libraries' own). With PYTHONDONTWRITEBYTECODE=1, as in a development shell, every process compiles
every dsctl module again, about 0.1 s more: `--cold` measures that instead. The other figures time
the library in-process. Where stormpy is installed, the exact-analysis families are also solved by
Storm on the chain dsctl exports, side by side.
"""

from __future__ import annotations

import argparse
import json
import math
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


COLD = False  # --cold: each process compiles every dsctl module again (see the docstring)
_COMPILED = False


def _child_env() -> dict[str, str]:
    """The environment of a measured dsctl process (see the docstring)."""
    global _COMPILED
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1")
    env.pop("PYTHONPYCACHEPREFIX", None)
    if COLD:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        return env
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if not _COMPILED:
        subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "dsctl")], env=env, check=True)
        _COMPILED = True
    return env


def whole(args: list[str], repeat: int = 3) -> tuple[float, str]:
    """Best CPU time (user + system) of a whole dsctl process, and its output. CPU time, not wall
    time: on a machine shared with other work it is what the process itself costs."""
    import resource

    best = float("inf")
    out = ""
    env = _child_env()
    cmd = [sys.executable, "-m", "dsctl", *args]
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = min(best, cpu)
        out = proc.stdout
    return best, out


def timed(fn, repeat: int = 1):  # type: ignore[no-untyped-def]
    """Best CPU time of ``fn()`` in this process (single-threaded work: robust to other load)."""
    best = float("inf")
    result = None
    for _ in range(repeat):
        t = time.process_time()
        result = fn()
        best = min(best, time.process_time() - t)
    return best, result


def storm_time(chain) -> float | None:  # type: ignore[no-untyped-def]
    try:
        import stormpy
    except ImportError:
        return None
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.drn"
        p.write_text(to_drn(chain), encoding="utf-8")
        c = time.process_time()
        model = stormpy.build_model_from_drn(str(p))
        props = stormpy.parse_properties('P=? [F "terminated"]; R{"actions"}=? [F ("terminated" | "stuck")]')
        for prop in props:
            stormpy.model_checking(model, prop)
        return max(time.process_time() - c, 1e-6)  # CPU time, as for dsctl


TARGETS: list[tuple[str, str, bool]] = []


def target(what: str, value: float, limit: float, unit: str, at_most: bool = True) -> None:
    """Record a target of the issue: met, or by how much it is missed."""
    met = value <= limit if at_most else value >= limit
    if met:
        verdict = "met"
    elif at_most:
        verdict = f"missed by {value / limit:.2f}x"
    else:
        verdict = f"missed by {limit / value:.2f}x"
    sign = "<=" if at_most else ">="
    TARGETS.append((what, f"{value:,.3g} {unit} (target {sign} {limit:,.3g} {unit})", met))
    print(f"  target {what}: {value:,.3g} {unit}, {verdict}", flush=True)


def paper(quick: bool) -> None:
    how = "every module compiled again in each process" if COLD else "bytecode compiled once beforehand, as installed"
    print(f"the paper's robot (whole process, CPU time, best of three; {how})")
    t, _ = whole(["check", "domains/robot/goto.golog", "domains/robot/robot.golog"])
    row("check goto.golog robot.golog", "paper", "", t, "")
    t, _ = whole(["run", "domains/robot/robot.golog", "--seed", "1"])
    row("run --seed 1 robot.golog", "paper", "", t, "")
    t, out = whole(["run", "domains/robot/robot.golog", "--enumerate", "--json"])
    states = json.loads(out)["states"]
    row("run --enumerate robot.golog", "paper", states, t, "target < 0.5 s")
    target("run --enumerate robot.golog", t, 0.5, "s")
    t, out = whole(["run", "domains/robot/goto.golog", "--enumerate", "--json"])
    row("run --enumerate goto.golog, refined", "paper", json.loads(out)["states"], t, "")
    t, _ = whole(["explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/robot.golog"])
    row("explain trace z_l.trace", "paper", "", t, "target < 0.25 s")
    target("explain trace of the paper's trace", t, 0.25, "s")
    short = "sonar(3), move(-1,-1), sonar(2), move(1,1)"
    t, _ = whole(["explain", "trace", short, "--program", "domains/robot/robot.golog"])
    row(f"explain trace '{short}'", "paper", "", t, "target < 0.25 s")
    target("explain trace of an impossible inline trace", t, 0.25, "s")
    t, _ = whole(["verify-mapping", "domains/robot/goto.map"])
    row("verify-mapping goto.map", "paper", "", t, "target < 0.4 s")
    target("verify-mapping goto.map", t, 0.4, "s")
    prog = Loader().program(ROOT / "domains" / "robot" / "robot.golog")
    engine = Engine(prog)
    n = 2000 if quick else 10_000
    sample_many(engine, 200, 1)  # warm the caches as a long session would
    t, _ = timed(lambda: sample_many(engine, n, 2))
    row("sampling robot.golog (in-process, --jobs 1)", f"{n} runs", "", t, f"{n / t:,.0f} runs/s")
    target("sampling the robot in-process at --jobs 1", n / t, 20_000, "runs/s", at_most=False)
    engine2 = Engine(prog)
    rng = random.Random(3)
    t, _ = timed(lambda: [sample_run(engine2, rng) for _ in range(n // 10)])
    row("sampling with beliefs kept (float weights)", f"{n // 10} runs", "", t, f"{n / 10 / t:,.0f} runs/s")
    t, _ = whole(["run", "domains/robot/robot.golog", "--samples", str(n), "--seed", "1"], repeat=1)
    row("run --samples (whole process)", f"{n} runs", "", t, f"{n / t:,.0f} runs/s")


def one_size(name: str, n: int) -> dict[str, object]:
    """Explore and analyse one member of a family in this process (a child of the benchmark, so
    that its peak memory is its own), then let Storm build and check the chain dsctl exports."""
    import resource

    # analysing a chain of more than markov.SMALL states imports numpy and scipy: once per process
    # (about 0.3 s), not counted, as loading stormpy is not counted for Storm
    import numpy  # noqa: F401
    import scipy.sparse.linalg  # noqa: F401

    with tempfile.TemporaryDirectory() as d:
        path = getattr(families, name)(n, Path(d))
        prog = Loader().program(path)
        t_e, chain = timed(lambda: explore(Engine(prog), max_states=10**7))
        t_a, an = timed(lambda: analyse(chain, top=1))
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        st = storm_time(chain)
        return {
            "states": chain.n_states,
            "transitions": chain.n_transitions,
            "explore": t_e,
            "analyse": t_a,
            "expected": float(an.expected_actions),
            "storm": st,
            "peak_mb": peak,
        }


def slope(points: list[tuple[int, float]]) -> float:
    """The least-squares slope of log time over log states: time grows as states^slope."""
    xs = [math.log(s) for s, _ in points]
    ys = [math.log(max(t, 1e-9)) for _, t in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def family(name: str, sizes: list[int]) -> None:
    """One family, size by size, each in a process of its own; dsctl's explore + analyse side by side
    with Storm's build + check of the same chain (DRN), as a ratio."""
    print(f"{name}: explore + analyse (dsctl) beside DRN build + check (Storm), CPU seconds")
    print(
        f"  {'size':>7} {'states':>8} {'trans':>8} {'explore':>8} {'analyse':>8} {'total':>8} "
        f"{'states/s':>9} {'peak MB':>8} {'Storm':>7} {'dsctl/Storm':>11}",
        flush=True,
    )
    points = []
    for n in sizes:
        proc = subprocess.run(
            [sys.executable, __file__, "--one", name, str(n)], capture_output=True, text=True, cwd=ROOT
        )
        if proc.returncode != 0:
            print(proc.stderr[-2000:])
            continue
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        states, t_e, t_a, st = r["states"], r["explore"], r["analyse"], r["storm"]
        total = t_e + t_a
        ratio = f"{total / st:11.1f}" if st else f"{'':>11}"
        storm = f"{st:7.3f}" if st else f"{'-':>7}"
        print(
            f"  {n:>7} {states:>8} {r['transitions']:>8} {t_e:8.3f} {t_a:8.3f} {total:8.3f} "
            f"{states / total:9,.0f} {r['peak_mb']:8.0f} {storm} {ratio}",
            flush=True,
        )
        ROWS.append(
            (
                f"{name} explore + analyse",
                f"n={n}",
                str(states),
                f"{total:.3f}",
                f"explore {t_e:.2f} s, analyse {t_a:.2f} s, {states / total:,.0f} states/s, peak {r['peak_mb']:.0f} MB"
                + (f"; Storm {st:.3f} s, dsctl/Storm {total / st:.1f}" if st else "")
                + f"; E[actions] {r['expected']:.2f}",
            )
        )
        points.append((states, t_e, total, st))
    big = [p for p in points if p[0] >= 1000]
    if len(big) >= 2:
        e_explore = slope([(p[0], p[1]) for p in big])
        e_total = slope([(p[0], p[2]) for p in big])
        span = f"{big[0][0]}-{big[-1][0]}"
        row(f"{name} growth, explore", span, "", None, f"time ~ states^{e_explore:.2f}")
        row(f"{name} growth, explore + analyse", span, "", None, f"time ~ states^{e_total:.2f}")
        target(f"{name}: exploration growth exponent", e_explore, 1.1, "")
        target(f"{name}: explore + analyse growth exponent", e_total, 1.1, "")
    for states, _t_e, total, st in points:
        if states >= 10_000 and st:
            target(f"{name} at {states} states: explore+analyse / Storm DRN build+check", total / st, 10, "x")
        if states >= 100_000:
            target(f"{name} at {states} states: explore+analyse", total, 30, "s")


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
    ap.add_argument(
        "--only", choices=["paper", "gripper", "corridor", "grid", "explain", "verify"], help="one part only"
    )
    ap.add_argument("--sizes", help="the sizes of the families, comma-separated (e.g. 640,2560)")
    ap.add_argument(
        "--cold", action="store_true", help="whole-process figures with every module compiled again in each process"
    )
    ap.add_argument("--one", nargs=2, metavar=("FAMILY", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one_size(args.one[0], int(args.one[1]))))
        return
    global COLD
    COLD = args.cold
    print(f"dsctl benchmarks, {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    parts = [args.only] if args.only else ["paper", "gripper", "corridor", "grid", "explain", "verify"]
    if "paper" in parts:
        paper(args.quick)
    if "gripper" in parts:
        gripper()
    chosen = [int(x) for x in args.sizes.split(",")] if args.sizes else None
    if "corridor" in parts:
        # n cells give about 18 n states: 5,600 cells about 100,000
        family("corridor", chosen or ([10, 40, 160, 640] if args.quick else [10, 40, 160, 640, 1280, 2560, 5600]))
    if "grid" in parts:
        # a k x k grid gives about 163 k states (the runs keep to the bottom row and the right
        # column): k = 620 about 100,000
        family("grid", chosen or ([3, 5, 8, 16] if args.quick else [3, 8, 16, 32, 64, 128, 256, 620]))
    if "explain" in parts:
        explain_long(args.quick)
    if "verify" in parts:
        verify_places([2, 3] if args.quick else [2, 3, 4, 6, 8])
        verify_gripper([200] if args.quick else [200, 2000])
    print()
    print("| benchmark | size | states | seconds | figure |")
    print("| --- | --- | --- | --- | --- |")
    for r in ROWS:
        print("| " + " | ".join(r) + " |")
    if TARGETS:
        print()
        print("| target | measured | met |")
        print("| --- | --- | --- |")
        for what, value, met in TARGETS:
            print(f"| {what} | {value} | {'yes' if met else 'no'} |")


if __name__ == "__main__":
    main()
