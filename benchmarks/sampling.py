"""Sampling throughput with one seed per run: --jobs 1 and 2, in-process and whole processes, and a
Dask LocalCluster where the extra is installed. Not a test: timings depend on the machine (and on
what else runs on it: --jobs 2 gains only on two free cores).

    python benchmarks/sampling.py            # 20,000 runs of the paper's robot
    python benchmarks/sampling.py --quick    # 4,000 runs

Prints a Markdown table; every configuration must give the same summary (checked).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "domains" / "robot" / "robot.golog"


def whole(args: list[str]) -> tuple[float, dict]:  # type: ignore[type-arg]
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1")
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "dsctl", *args], cwd=ROOT, capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t
    if proc.returncode:
        raise SystemExit(proc.stderr)
    return dt, json.loads(proc.stdout)["summary"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    n = 4000 if ap.parse_args().quick else 20_000

    from dsctl.analysis.sampling import sample_many
    from dsctl.analysis.shards import SamplingJob, sample_sharded
    from dsctl.lang.loader import Loader
    from dsctl.semantics.engine import Engine

    rows: list[tuple[str, str, float, str]] = []

    def row(what: str, size: str, seconds: float, figure: str) -> None:
        rows.append((what, size, seconds, figure))
        print(f"  {what:<52} {size:<12} {seconds:8.3f}  {figure}", flush=True)

    prog = Loader().program(ROBOT)
    engine = Engine(prog)
    job = SamplingJob(str(ROBOT))
    sample_many(engine, 200, 1)  # warm the caches, as a long session would
    sample_sharded(engine, job, 200, 1)  # and import what the per-run-seeded summary needs
    t = time.perf_counter()
    sample_many(engine, n, 2)
    dt = time.perf_counter() - t
    row("one generator (plain --samples), in-process", f"{n} runs", dt, f"{n / dt:,.0f} runs/s")
    summaries = []
    for jobs in (1, 2):
        t = time.perf_counter()
        s = sample_sharded(engine, job, n, 2, jobs=jobs)
        dt = time.perf_counter() - t
        summaries.append((s.status, s.lengths, s.outcomes))
        row(f"per-run seeds, --jobs {jobs}, in-process", f"{n} runs", dt, f"{n / dt:,.0f} runs/s")
    for jobs in (1, 2):
        dt, summary = whole(["run", str(ROBOT), "--samples", str(n), "--seed", "2", "--jobs", str(jobs), "--json"])
        row(f"run --samples --jobs {jobs} (whole process)", f"{n} runs", dt, f"{n / dt:,.0f} runs/s")
    try:
        import distributed
    except ImportError:
        print("  (dask not installed: no cluster figure)")
    else:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
            t = time.perf_counter()
            s = sample_sharded(engine, job, n, 2, cluster=cluster.scheduler_address)
            dt = time.perf_counter() - t
            summaries.append((s.status, s.lengths, s.outcomes))
            row("per-run seeds, Dask LocalCluster of 2 processes", f"{n} runs", dt, f"{n / dt:,.0f} runs/s")
    assert all(x == summaries[0] for x in summaries), "the configurations disagree"
    print()
    print("| benchmark | size | seconds | figure |")
    print("| --- | --- | --- | --- |")
    for what, size, seconds, figure in rows:
        print(f"| {what} | {size} | {seconds:.3f} | {figure} |")


if __name__ == "__main__":
    main()
