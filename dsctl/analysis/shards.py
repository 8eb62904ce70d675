"""Sampling in shards: one seed per run, so that the runs can be spread over processes (``--jobs``) or
a Dask cluster (``--cluster``) and the result is the same however they are spread.

Run ``i`` draws from its own generator, seeded with ``run_seed(seed, i)`` (a hash of the base seed
and the index); a shard is a range of run indices; the shards' results are merged in index order,
so the summary (the counts, the traces by first occurrence, the per-run outcomes) depends only on
the seed and the number of runs, never on how many workers there were or which finished first.
With ``precision``, runs are drawn in batches of ``BATCH`` until every 95% confidence interval is
narrow enough (``confidence.precise_enough``), checked after each batch: the number of runs, too,
depends only on the seed.

Workers rebuild the engine from a ``SamplingJob`` (the program's path and the options), once per
process: what is sent to them is paths and numbers, never a model.
"""

from __future__ import annotations

import hashlib
import random
import re
import secrets
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from ..diagnostics import DsctlError, InputError, error
from ..numbers import Num as Number
from ..semantics.engine import Engine
from ..semantics.model import World
from . import confidence as ci
from .sampling import SampleSummary, sample_run

BATCH = 1000  # runs between two checks of --precision (independent of the number of workers)
DEFAULT_CAP = 1_000_000  # at most this many runs with --precision and no --samples
SHARD = 2000  # at most this many runs in one task
CONNECT_TIMEOUT = 10  # seconds to reach a Dask scheduler
STATUSES = ("terminated", "stuck", "limit", "diverged")


def run_seed(seed: int, index: int) -> int:
    """The seed of run ``index``: 64 bits of a hash of the base seed and the index (unlike
    ``seed + index``, neighbouring base seeds do not share runs)."""
    digest = hashlib.blake2b(f"dsctl-run:{seed}:{index}".encode(), digest_size=8).digest()
    return int.from_bytes(digest, "big")


def fresh_seed() -> int:
    """A base seed when the user gave none (it is reported, so the result can be reproduced)."""
    return secrets.randbelow(2**32)


@dataclass(frozen=True)
class SamplingJob:
    """What a worker needs to rebuild the engine and sample: paths and options only."""

    program: str
    mapping: str | None = None
    refine: bool = True
    exact: bool = False
    world: str | None = None
    strategy: str = "random"
    max_actions: int = 1000


@dataclass
class Shard:
    """The runs ``start .. start + len(runs) - 1``: per run (trace number, status, probability,
    high-level trace number or -1), the traces numbered by first occurrence within the shard."""

    start: int
    traces: list[tuple[str, ...]]
    hl_traces: list[tuple[str, ...]]
    runs: list[tuple[int, str, Number, int]]
    representation: str
    error: tuple[str, list[Any]] | None = None  # (exception class name, diagnostics) of a failed shard
    misread: int | None = None  # runs with a misreading of z_h (None: no mapping)


def sample_shard(
    engine: Engine, seed: int, start: int, stop: int, world: World | None, strategy: str, limit: int
) -> Shard:
    """Runs ``start`` to ``stop - 1``, run ``i`` with its own generator seeded by ``run_seed(seed, i)``."""
    keep = not engine.machine.support_decidable
    tids: dict[tuple[str, ...], int] = {}
    hids: dict[tuple[str, ...], int] = {}
    runs: list[tuple[int, str, Number, int]] = []
    misread = 0
    rng = random.Random()
    for i in range(start, stop):
        rng.seed(run_seed(seed, i))
        run = sample_run(engine, rng, world=world, strategy=strategy, max_actions=limit, keep_beliefs=keep)
        tr = tuple(str(a) for a in run.trace)
        h = -1
        if engine.mapping is not None:
            h = hids.setdefault(tuple(str(a) for a in run.hl_trace()), len(hids))
            misread += bool(run.misreads)
        runs.append((tids.setdefault(tr, len(tids)), run.status, run.probability, h))
    mapped = engine.mapping is not None and engine.hl_model is not None
    return Shard(
        start, list(tids), list(hids), runs, "support" if not keep else "beliefs", misread=misread if mapped else None
    )


# ---------------------------------------------------------------- workers


_ENGINES: dict[SamplingJob, tuple[Engine, World | None]] = {}


def _engine_for(job: SamplingJob) -> tuple[Engine, World | None]:
    got = _ENGINES.get(job)
    if got is None:
        from pathlib import Path

        from ..lang.loader import load_program

        prog, _ = load_program(Path(job.program), Path(job.mapping) if job.mapping else None)
        engine = Engine(prog, refine=job.refine, exact=job.exact)
        w = engine.parse_world(job.world) if job.world is not None else None
        got = _ENGINES[job] = (engine, w)
    return got


def shard_task(job: SamplingJob, seed: int, start: int, stop: int) -> Shard:
    """A worker's task (a module-level function, so processes and Dask can call it by name)."""
    try:
        engine, w = _engine_for(job)
        return sample_shard(engine, seed, start, stop, w, job.strategy, job.max_actions)
    except DsctlError as exc:  # dsctl's exceptions do not survive pickling: send their diagnostics
        return Shard(start, [], [], [], "", (type(exc).__name__, exc.diagnostics))


def _worker_init() -> None:
    """Ctrl-C is the parent's to handle: a worker ignores it (and is stopped by the parent)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _raise(shard: Shard) -> None:
    if shard.error is not None:
        from .. import diagnostics

        name, diags = shard.error
        cls = getattr(diagnostics, name, DsctlError)
        raise cls(diags)


class Executor:
    """Runs shards; ``map`` yields them in the order of ``ranges``."""

    def map(self, ranges: list[tuple[int, int]]) -> Iterator[Shard]:  # pragma: no cover - abstract
        raise NotImplementedError

    def close(self, abort: bool = False) -> None:
        return None


class InProcess(Executor):
    def __init__(self, engine: Engine, job: SamplingJob, seed: int, world: World | None):
        self.engine, self.job, self.seed, self.world = engine, job, seed, world

    def map(self, ranges: list[tuple[int, int]]) -> Iterator[Shard]:
        for a, b in ranges:
            yield sample_shard(self.engine, self.seed, a, b, self.world, self.job.strategy, self.job.max_actions)


class Processes(Executor):
    """``jobs`` worker processes (started by forkserver where there is one: forking a process with
    threads, such as a progress bar's, is unsafe)."""

    def __init__(self, jobs: int, job: SamplingJob, seed: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init)
        self.job, self.seed = job, seed

    def map(self, ranges: list[tuple[int, int]]) -> Iterator[Shard]:
        futures = [self.pool.submit(shard_task, self.job, self.seed, a, b) for a, b in ranges]
        for f in futures:
            yield f.result()

    def close(self, abort: bool = False) -> None:
        if abort:  # Ctrl-C or an error: do not wait for the shards that run
            procs = list(getattr(self.pool, "_processes", {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                proc.terminate()
            return
        self.pool.shutdown(wait=True)


_ADDRESS = re.compile(
    r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(?P<port>[0-9]{1,5})"
)


def cluster_address(address: str) -> str:
    """``address`` as a Dask scheduler's address dsctl can connect to (``[tcp://]host:port``), or an
    E014 that says what is wrong with it. Checked before Dask sees it: a malformed address made the
    half-built client fail again when it was collected at exit, with a traceback after 20 s, and a
    tls:// address an internal error, since dsctl has no options for TLS certificates (issue 18,
    item 7)."""
    if address.startswith("inproc://"):  # a scheduler in this same process (the API, tests)
        return address
    m = _ADDRESS.fullmatch(address)
    hint = "give the scheduler's address as tcp://host:port (tcp://127.0.0.1:8786)"
    if m is None:
        raise InputError(error("E014", f"--cluster {address!r} is not a scheduler address", hint=hint))
    scheme = (m.group("scheme") or "tcp").lower()
    if scheme in ("tls", "wss"):
        raise InputError(
            error(
                "E014",
                f"--cluster {address!r}: dsctl connects to a scheduler over tcp:// only; "
                f"{scheme}:// needs TLS certificates, which it has no options for",
                hint=hint,
            )
        )
    if scheme != "tcp":
        raise InputError(error("E014", f"--cluster {address!r}: dsctl connects over tcp:// only", hint=hint))
    if not 1 <= int(m.group("port")) <= 65535:
        raise InputError(error("E014", f"--cluster {address!r}: port {m.group('port')} is not 1 to 65535", hint=hint))
    return f"tcp://{m.group('host')}:{int(m.group('port'))}"


class Cluster(Executor):
    """A Dask cluster at ``address`` (the optional extra ``dask``). Its workers need dsctl installed and
    the program's files at the same paths (a shared file system)."""

    def __init__(self, address: str, job: SamplingJob, seed: int):
        address = cluster_address(address)
        try:
            from distributed import Client
        except ImportError:
            raise InputError(
                error(
                    "E013",
                    "--cluster needs Dask's distributed scheduler, which is not installed",
                    hint="pip install 'dsctl[dask]'",
                )
            ) from None
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise InputError(error("E014", f"cannot connect to the Dask scheduler at {address}: {exc}")) from None
        self.job, self.seed = job, seed
        self.futures: list[Any] = []

    def map(self, ranges: list[tuple[int, int]]) -> Iterator[Shard]:
        self.futures = [self.client.submit(shard_task, self.job, self.seed, a, b, pure=False) for a, b in ranges]
        for f in self.futures:
            yield f.result()

    def close(self, abort: bool = False) -> None:
        if abort:
            self.client.cancel(list(self.futures))
        self.client.close()


# ---------------------------------------------------------------- merging


@dataclass
class Merge:
    """The shards' runs, merged in index order."""

    status: Counter[str] = field(default_factory=Counter)
    lengths: Counter[int] = field(default_factory=Counter)
    traces: Counter[tuple[str, ...]] = field(default_factory=Counter)
    hl: Counter[tuple[str, ...]] = field(default_factory=Counter)
    ids: dict[tuple[str, ...], int] = field(default_factory=dict)
    outcomes: list[tuple[int, str, Number]] = field(default_factory=list)
    representation: str = "support"
    runs: int = 0
    misread: int | None = None

    def add(self, shard: Shard) -> None:
        _raise(shard)
        assert shard.start == self.runs, "shards must be merged in order"
        self.representation = shard.representation
        if shard.misread is not None:
            self.misread = (self.misread or 0) + shard.misread
        for t, status, p, h in shard.runs:
            tr = shard.traces[t]
            self.status[status] += 1
            self.lengths[len(tr)] += 1
            self.traces[tr] += 1
            self.outcomes.append((self.ids.setdefault(tr, len(self.ids)), status, p))
            if h >= 0:
                self.hl[shard.hl_traces[h]] += 1
        self.runs += len(shard.runs)

    def estimates(self) -> tuple[dict[str, ci.Estimate], ci.Estimate]:
        n = self.runs
        probs = {k: ci.wilson(self.status[k], n) for k in STATUSES}
        return probs, ci.mean_interval(self.lengths.items())


def _ranges(start: int, stop: int, parts: int) -> list[tuple[int, int]]:
    n = stop - start
    if n <= 0:
        return []
    size = max(1, -(-n // parts))
    return [(a, min(a + size, stop)) for a in range(start, stop, size)]


def sample_sharded(
    engine: Engine,
    job: SamplingJob,
    n: int | None,
    seed: int | None,
    *,
    jobs: int = 1,
    cluster: str | None = None,
    precision: float | None = None,
    world: World | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SampleSummary:
    """``n`` runs seeded per run (with ``precision``: batches until precise enough, at most ``n``, by
    default ``DEFAULT_CAP``), in this process, in ``jobs`` processes, or on the Dask cluster at
    ``cluster``; ``progress(done, total)`` after each shard."""
    base = fresh_seed() if seed is None else seed
    cap = n if n is not None else DEFAULT_CAP
    executor: Executor
    if cluster is not None:
        executor = Cluster(cluster, job, base)
        workers = max(1, len(executor.client.scheduler_info().get("workers", {})))
    elif jobs > 1:
        executor = Processes(jobs, job, base)
        workers = jobs
    else:
        executor = InProcess(engine, job, base, world)
        workers = 1
    merge = Merge()
    batches = 0
    met: bool | None = None
    aborted = True
    try:
        done = 0
        while done < cap:
            stop = min(cap, done + BATCH) if precision is not None else cap
            # a few shards per worker, of at most SHARD runs (for progress, balance and a quick
            # Ctrl-C); their sizes never change the result
            parts = max(workers * (1 if precision is not None else 4), -(-(stop - done) // SHARD))
            for shard in executor.map(_ranges(done, stop, parts)):
                merge.add(shard)
                if progress is not None:
                    progress(merge.runs, cap)
            done = stop
            batches += 1
            if precision is not None:
                probs, mean = merge.estimates()
                met = ci.precise_enough(probs.values(), mean, precision)
                if met:
                    break
        aborted = False
    finally:
        executor.close(abort=aborted)
    probs, mean = merge.estimates()
    s = SampleSummary(
        merge.runs,
        base,
        merge.status,
        merge.lengths,
        merge.traces,
        merge.hl,
        merge.representation if merge.runs else ("support" if engine.machine.support_decidable else "beliefs"),
        merge.outcomes,
        list(merge.ids),
    )
    s.intervals = Intervals(probs, mean, precision, met, batches if precision is not None else None)
    s.misread_runs = merge.misread if engine.mapping is not None and engine.hl_model is not None else None
    return s


@dataclass
class Intervals:
    """The 95% confidence intervals of a sharded sample, and how the stopping rule went."""

    probabilities: dict[str, ci.Estimate]
    mean_length: ci.Estimate
    precision: float | None = None
    met: bool | None = None
    batches: int | None = None


__all__ = ["BATCH", "DEFAULT_CAP", "Intervals", "SamplingJob", "Shard", "run_seed", "sample_shard", "sample_sharded"]
