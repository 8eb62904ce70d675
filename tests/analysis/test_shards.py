"""Sampling seeded run by run (run --samples with --jobs, --precision, --cluster): the result does not
depend on how the runs are spread, the 95% intervals cover the exact values of --enumerate as often
as they should, and the stopping rule of --precision is deterministic."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from dsctl.analysis import confidence as ci
from dsctl.analysis.chain import explore
from dsctl.analysis.shards import BATCH, InProcess, Merge, SamplingJob, run_seed, sample_shard, sample_sharded
from dsctl.analysis.statistics import analyse
from dsctl.cli import main
from dsctl.lang.loader import load_program
from dsctl.semantics.engine import Engine
from tests.conftest import ROOT, usage_error

ROBOT = ROOT / "domains" / "robot" / "robot.golog"
GRIPPER = ROOT / "domains" / "gripper" / "gripper.bat"

# grasp works with .8, the sensor is right with .9: the test passes after sense(yes) (probability
# .74), so a run terminates after 3 actions with .74 and is stuck after 2 with .26
COIN = """theory "{bat}";
grasp(); sense(); ?(B(Holding) > .5); drop()
"""


@pytest.fixture(scope="module")
def gripper_program(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("coin") / "coin.golog"
    p.write_text(COIN.format(bat=GRIPPER.as_posix()), encoding="utf-8")
    return p


def engine_of(path: Path) -> Engine:
    prog, _ = load_program(path, None)
    return Engine(prog)


def dsctl(*args: str) -> tuple[int, str]:
    r = CliRunner().invoke(main, list(args))
    return r.exit_code, r.output


def fingerprint(s: object) -> tuple[object, ...]:
    return (s.runs, s.seed, dict(s.status), dict(s.lengths), s.trace_ids, s.outcomes, dict(s.hl_traces))  # type: ignore[attr-defined]


# ---------------------------------------------------------------- the same for every K


@pytest.mark.parametrize("name", ["robot.golog", "goto.golog"])
def test_jobs_give_the_same_runs(name: str) -> None:
    """1 and 2 processes, and the in-process shards, give the same runs in the same order (goto.golog
    refined through its mapping: its high-level traces too)."""
    path = ROBOT.parent / name
    e = engine_of(path)
    job = SamplingJob(str(path))
    one = sample_sharded(e, job, 200, 11, jobs=1)
    two = sample_sharded(e, job, 200, 11, jobs=2)
    assert fingerprint(one) == fingerprint(two)
    assert one.runs == 200 and len(set(one.trace_ids)) > 80  # really different runs, not one repeated
    assert bool(one.hl_traces) == (name == "goto.golog")


@settings(max_examples=8, deadline=None, derandomize=True)
@given(st.lists(st.integers(1, 59), max_size=6))
def test_shard_boundaries_do_not_matter(cuts: list[int]) -> None:
    """However the run indices are cut into shards, merging them in order gives the same summary as
    one shard."""
    e = engine_of(ROBOT)
    points = [0, *sorted(set(cuts)), 60]
    merged = Merge()
    for a, b in zip(points, points[1:]):
        merged.add(sample_shard(e, 5, a, b, None, "random", 1000))
    whole = Merge()
    whole.add(sample_shard(e, 5, 0, 60, None, "random", 1000))
    assert (merged.outcomes, merged.status, merged.traces, merged.ids) == (
        whole.outcomes,
        whole.status,
        whole.traces,
        whole.ids,
    )


def test_run_seeds_depend_on_seed_and_index() -> None:
    seeds = {run_seed(s, i) for s in range(20) for i in range(50)}
    assert len(seeds) == 1000
    assert run_seed(3, 7) == run_seed(3, 7)


def test_cli_jobs_1_and_2_print_the_same(gripper_program: Path) -> None:
    args = ["run", str(gripper_program), "--samples", "500", "--seed", "4"]
    c1, o1 = dsctl(*args, "--jobs", "1")
    c2, o2 = dsctl(*args, "--jobs", "2")
    assert c1 == c2 == 0
    assert o1 == o2
    assert "(per-run seeds from 4)" in o1 and "95% confidence intervals" in o1
    j1 = json.loads(dsctl(*args, "--jobs", "1", "--json")[1])
    j2 = json.loads(dsctl(*args, "--jobs", "2", "--json")[1])
    assert j1 == j2
    conf = j1["summary"]["confidence"]
    assert conf["level"] == 0.95 and conf["terminated"]["method"] == "wilson"
    assert conf["mean_length"]["method"] == "t"
    assert conf["terminated"]["low"] < j1["summary"]["termination_rate"] < conf["terminated"]["high"]


def test_without_the_new_options_sampling_is_unchanged() -> None:
    """Plain --samples keeps its one generator (the goldens hold its output byte for byte): no intervals."""
    code, out = dsctl("run", str(ROBOT), "--samples", "50", "--seed", "1")
    assert code == 0 and "95%" not in out and "(seed 1)" in out
    code, out = dsctl("run", str(ROBOT), "--samples", "50", "--seed", "1", "--json")
    assert "confidence" not in json.loads(out)["summary"]


def test_usage_errors() -> None:
    assert "give --samples N" in usage_error("E010", "run", str(ROBOT), "--jobs", "2")
    assert "not for --enumerate" in usage_error("E010", "run", str(ROBOT), "--enumerate", "--jobs", "2")
    assert "exclude each other" in usage_error(
        "E010", "run", str(ROBOT), "--samples", "9", "--jobs", "2", "--cluster", "tcp://x:1"
    )
    assert "--solver storm solves the chain" in usage_error(
        "E010", "run", str(ROBOT), "--samples", "9", "--solver", "storm"
    )
    code, out = dsctl("run", str(ROBOT), "--precision", "0")
    assert code == 2 and "Invalid value for '--precision'" in out


# ---------------------------------------------------------------- intervals


def test_wilson_known_values() -> None:
    """Against the textbook values (Agresti and Coull 1998; Newcombe 1998, method 3)."""
    e = ci.wilson(0, 10)
    assert (e.low, round(e.high, 4)) == (0.0, 0.2775)
    e = ci.wilson(5, 10)
    assert (round(e.low, 4), round(e.high, 4)) == (0.2366, 0.7634)
    e = ci.wilson(81, 263)
    assert (round(e.low, 4), round(e.high, 4)) == (0.2553, 0.3662)
    assert ci.wilson(10, 10).high == 1.0


def test_t_interval_against_scipy() -> None:
    from scipy import stats

    data = [(2, 26), (3, 74)]
    e = ci.mean_interval(data)
    xs = [v for v, c in data for _ in range(c)]
    lo, hi = stats.t.interval(0.95, len(xs) - 1, loc=sum(xs) / len(xs), scale=stats.sem(xs))
    assert math.isclose(e.low, lo, rel_tol=1e-12) and math.isclose(e.high, hi, rel_tol=1e-12)
    assert ci.mean_interval([(4, 1)]).high == math.inf


def test_exact_coverage_of_wilson() -> None:
    """The coverage of the Wilson interval, summed exactly over the binomial distribution, is close to
    95% where the test below uses it (n = 100, p = .74 and .26)."""
    n = 100
    for p in (0.74, 0.26):
        cover = sum(
            math.comb(n, x) * p**x * (1 - p) ** (n - x)
            for x in range(n + 1)
            if ci.wilson(x, n).low <= p <= ci.wilson(x, n).high
        )
        assert 0.93 <= cover <= 0.97, cover


def test_intervals_cover_the_exact_values(gripper_program: Path) -> None:
    """200 samples of 100 runs each, seeds fixed (so the test cannot flake): the 95% intervals contain
    the exact values of --enumerate in about 95% of the samples (a binomial of 200 draws at .95 stays
    within [.90, .99] with probability above .999)."""
    e = engine_of(gripper_program)
    an = analyse(explore(e), top=0)
    p_term, p_stuck, mean = float(an.termination), float(an.stuck), float(an.expected_actions)  # type: ignore[arg-type]
    assert math.isclose(p_term, 0.74) and math.isclose(mean, 2.74)
    job = SamplingJob(str(gripper_program))
    hits = {"terminated": 0, "stuck": 0, "mean": 0}
    m = 200
    for seed in range(m):
        s = sample_sharded(e, job, 100, seed, jobs=1)
        assert s.intervals is not None
        probs, mu = s.intervals.probabilities, s.intervals.mean_length
        hits["terminated"] += probs["terminated"].low <= p_term <= probs["terminated"].high
        hits["stuck"] += probs["stuck"].low <= p_stuck <= probs["stuck"].high
        hits["mean"] += mu.low <= mean <= mu.high
    for k, h in hits.items():
        assert 0.90 <= h / m <= 0.99, (k, h / m)


# ---------------------------------------------------------------- --precision


def test_precision_stops_deterministically(gripper_program: Path) -> None:
    """Batches of BATCH runs until every half-width is at most the precision: the same runs as that
    many runs without the rule (a prefix of the same sequence), for 1 and 2 processes."""
    e = engine_of(gripper_program)
    job = SamplingJob(str(gripper_program))
    s1 = sample_sharded(e, job, None, 9, precision=0.02)
    s2 = sample_sharded(e, job, None, 9, jobs=2, precision=0.02)
    assert fingerprint(s1) == fingerprint(s2)
    assert s1.intervals is not None and s1.intervals.met
    assert s1.runs % BATCH == 0 and s1.intervals.batches == s1.runs // BATCH
    probs, mean = s1.intervals.probabilities, s1.intervals.mean_length
    assert all(p.half_width <= 0.02 for p in probs.values()) and mean.half_width <= 0.02 * mean.value
    # one batch fewer was not enough
    fewer = sample_sharded(e, job, s1.runs - BATCH, 9)
    assert fewer.intervals is not None
    assert not ci.precise_enough(fewer.intervals.probabilities.values(), fewer.intervals.mean_length, 0.02)
    plain = sample_sharded(e, job, s1.runs, 9)
    assert fingerprint(plain) == fingerprint(s1)


def test_precision_not_reached_within_samples(gripper_program: Path) -> None:
    code, out = dsctl("run", str(gripper_program), "--precision", "0.001", "--samples", "1500", "--seed", "2")
    assert code == 0
    assert "precision 0.001 not reached after 1500 runs (2 batches)" in out
    code, out = dsctl("run", str(gripper_program), "--precision", "0.05", "--seed", "2", "--json")
    prec = json.loads(out)["summary"]["precision"]
    assert prec == {"target": 0.05, "met": True, "batches": 1}


def test_in_process_executor_matches_direct_shards() -> None:
    e = engine_of(ROBOT)
    job = SamplingJob(str(ROBOT))
    shards = list(InProcess(e, job, 3, None).map([(0, 10), (10, 25)]))
    assert [len(s.runs) for s in shards] == [10, 15] and shards[1].start == 10


# ---------------------------------------------------------------- Dask


def test_dask_cluster_gives_the_same_output(gripper_program: Path) -> None:
    distributed = pytest.importorskip("distributed", reason="the optional extra dask is not installed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        args = ["run", str(gripper_program), "--samples", "400", "--seed", "8", "--json"]
        c1, o1 = dsctl(*args, "--jobs", "1")
        c2, o2 = dsctl(*args, "--cluster", cluster.scheduler_address)
    assert c1 == c2 == 0
    assert json.loads(o1) == json.loads(o2)


def test_dask_unreachable_scheduler(monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("distributed", reason="the optional extra dask is not installed")
    monkeypatch.setattr("dsctl.analysis.shards.CONNECT_TIMEOUT", 1)
    code, out = dsctl("run", str(ROBOT), "--samples", "9", "--cluster", "tcp://127.0.0.1:9")
    assert code == 2 and "cannot connect to the Dask scheduler" in out


def test_an_error_in_a_worker_is_reported_as_in_process(tmp_path: Path) -> None:
    """A model error met by a worker process comes back as the same diagnostic, with exit status 1."""
    textbook = ROOT / "domains" / "textbook"
    bat = (textbook / "toggle.bat").read_text(encoding="utf-8").replace("flip(no) & u = .1", "flip(no) & u = .2")
    (tmp_path / "toggle.bat").write_text(bat, encoding="utf-8")
    (tmp_path / "toggle.golog").write_text((textbook / "toggle.golog").read_text(encoding="utf-8"), encoding="utf-8")
    args = ["run", str(tmp_path / "toggle.golog"), "--samples", "10", "--seed", "1"]
    c1, o1 = dsctl(*args, "--jobs", "1")
    c2, o2 = dsctl(*args, "--jobs", "2")
    assert c1 == c2 == 1
    assert o1 == o2 and "error[E715]" in o1 and "at step 1 of the run" in o1


def test_one_run_has_an_unbounded_mean_interval() -> None:
    code, out = dsctl("run", str(ROBOT), "--samples", "1", "--seed", "1", "--jobs", "1")
    assert code == 0 and "mean run length  19.00  unbounded (fewer than 2 runs)" in out
    code, out = dsctl("run", str(ROBOT), "--samples", "1", "--seed", "1", "--jobs", "1", "--json")
    mean = json.loads(out)["summary"]["confidence"]["mean_length"]
    assert mean == {"estimate": 19.0, "low": None, "high": None, "method": "t"}
