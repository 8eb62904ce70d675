"""Bounds on what an input may make dsctl do (issue 17, item 3; issue 18, item 3): ``check`` in every
world reachable from the initial ones up to --max-worlds, the initial belief bounded (E901, before a
world is built) by --max-states or a default, and a line cap on every reader of lines (E902).

No timings: the tests count the worlds built, or run dsctl under a 1 GiB address-space limit and
check that it answers with the clean error instead of running out of memory."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from dsctl.diagnostics import ModelError
from dsctl.lang.checks import check_paths, model_checks
from dsctl.lang.loader import Loader
from dsctl.semantics.initial import MAX_INITIAL, initial_count
from dsctl.semantics.model import Model
from tests.conftest import DOMAINS, ROOT, dsctl, dsctl_json

GRIPPER = DOMAINS / "gripper" / "gripper.bat"

# a uniform prior over a million worlds (the largest sort) in a few hundred bytes
BIG = """sort N = 1..1000000;
fluent Loc: N;
action stay();
□[a] Loc = x ≡ Loc = x;
□Poss(a) ≡ ⊤;
initially uniform { Loc = x for x in 1..1000000 };
"""
BIG_HL = """fluent Done;
action finish();
□[a] Done ≡ a = finish() ∨ Done;
□Poss(a) ≡ ⊤;
initially ¬Done;
"""
BIG_MAP = """high "hl.bat";
low "big.bat";
fluent Done ↦ ⊥;
action finish ↦ stay()
"""


def theory(path: Path) -> Model:
    ld = Loader("forall", None)
    ld.load(str(path))
    (th,) = [f.theory for f in ld.files.values() if f.theory is not None]
    return Model(th)


def gripper_variant(tmp_path: Path) -> Path:
    """gripper.bat with a sensor whose likelihoods sum to 1.1 once the gripper holds: only after a
    grasp that worked, never in the initial world."""
    text = GRIPPER.read_text(encoding="utf-8")
    old = "a = sense(yes) ∧ Holding ∧ u = .9"
    assert old in text
    p = tmp_path / "gripper.bat"
    p.write_text(text.replace(old, "a = sense(yes) ∧ Holding ∧ u = 1"), encoding="utf-8")
    return p


def likelihood_line(path: Path) -> int:
    lines = path.read_text(encoding="utf-8").splitlines()
    return next(i for i, line in enumerate(lines, 1) if line.startswith("□l(a, u)"))


# ---------------------------------------------------------------- check in every reachable world


def test_check_finds_a_likelihood_sum_one_grasp_away(tmp_path: Path) -> None:
    p = gripper_variant(tmp_path)
    code, out = dsctl_json("check", p)
    assert code == 1
    (d,) = [d for d in out["diagnostics"] if d["severity"] == "error"]
    assert d["code"] == "E715"
    assert "sense()" in d["message"] and "sum to 1.1" in d["message"] and "{Holding}" in d["message"]
    assert d["context"] == ["reached from an initial world by grasp(ok)"]
    assert (d["path"], d["line"]) == (str(p), likelihood_line(p))
    assert d["notes"] == ["sense(yes): 1, sense(no): 0.1"]


def test_check_text_names_the_world_and_the_action(tmp_path: Path) -> None:
    p = gripper_variant(tmp_path)
    code, out = dsctl("check", p)
    assert code == 1
    assert f"{p}:{likelihood_line(p)}:1: error[E715]" in out
    assert "reached from an initial world by grasp(ok)" in out


def test_the_original_gripper_checks_ok_in_every_reachable_world() -> None:
    code, out = dsctl("check", GRIPPER)
    assert code == 0 and out.rstrip().endswith(": ok")


def test_max_worlds_cuts_the_farthest_worlds_with_a_warning(tmp_path: Path) -> None:
    p = gripper_variant(tmp_path)
    # the initial world alone: the error one grasp away is not reached, and the warning says so
    code, out = dsctl_json("check", p, "--max-worlds", 1)
    assert code == 0
    (d,) = out["diagnostics"]
    assert d["code"] == "W901" and d["severity"] == "warning"
    assert "1 world only (--max-worlds 1)" in d["message"]
    assert "the initial worlds, not all of those one action away" in d["message"]
    # two worlds are all there are: the error is found and nothing is cut
    code, out = dsctl_json("check", p, "--max-worlds", 2)
    assert code == 1
    assert [d["code"] for d in out["diagnostics"]] == ["E715"]


def test_breadth_first_says_how_deep_every_world_was_checked(tmp_path: Path) -> None:
    p = tmp_path / "count.bat"
    p.write_text(
        "sort N = 0..9;\nfluent C: N;\naction inc();\n"
        "□[a] C = x ≡ a = inc() ∧ (C = 9 ∧ x = 9 ∨ C < 9 ∧ x = C + 1) ∨ a ≠ inc() ∧ C = x;\n"
        "□Poss(a) ≡ ⊤;\ninitially C = 0;\n",
        encoding="utf-8",
    )
    assert dsctl("check", p)[0] == 0
    diags = model_checks(theory(p).theory, max_worlds=4)
    (d,) = diags
    assert d.code == "W901"
    assert "evaluated in 4 worlds only" in d.message
    assert "every world up to 3 actions from the initial ones" in d.message


def test_many_instances_to_try_mean_fewer_worlds(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import dsctl.lang.checks as checks

    p = tmp_path / "count.bat"
    p.write_text(
        "sort N = 0..9;\nfluent C: N;\naction inc(); action dec();\n"
        "□[a] C = x ≡ a = inc() ∧ (C = 9 ∧ x = 9 ∨ C < 9 ∧ x = C + 1) ∨ a ≠ inc() ∧ C = x;\n"
        "□Poss(a) ≡ ⊤;\ninitially C = 0;\n",
        encoding="utf-8",
    )
    monkeypatch.setattr(checks, "MAX_TRIES", 6)  # two instances in each world: three worlds
    (d,) = model_checks(theory(p).theory)
    assert d.code == "W901"
    assert "evaluated in 3 worlds only (2 instances of the actions to try in each)" in d.message
    assert "every world up to 2 actions from the initial ones" in d.message


def test_an_effect_leaving_its_sort_away_from_the_start_is_a_warning(tmp_path: Path) -> None:
    p = tmp_path / "walk.bat"
    p.write_text(
        "sort N = 0..3;\nfluent C: N;\naction inc();\n"
        "□[a] C = x ≡ a = inc() ∧ x = C + 1 ∨ a ≠ inc() ∧ C = x;\n"
        "□Poss(a) ≡ ⊤;\ninitially C = 0;\n",
        encoding="utf-8",
    )
    code, out = dsctl_json("check", p)
    assert code == 0
    (d,) = out["diagnostics"]
    assert d["code"] == "W713" and "C(4) would hold" in d["message"]
    assert d["context"] == ["reached from an initial world by inc() (3 times)"]


def test_check_of_a_million_initial_worlds_checks_max_worlds_of_them(tmp_path: Path) -> None:
    p = tmp_path / "big.bat"
    p.write_text(BIG, encoding="utf-8")
    assert len(BIG.encode()) < 400 and initial_count(theory(p).theory) == 1_000_000
    built: list[int] = []
    _, diags = check_paths([str(p)], max_worlds=200, progress=lambda n, d: built.append(n))
    (d,) = diags
    assert d.code == "W901"
    assert "the first 200 of the 1000000 initial worlds" in d.message
    assert built and max(built) <= 200  # told of the work, which stops at the bound


# ---------------------------------------------------------------- the initial belief is bounded


def test_the_initial_belief_is_refused_before_a_world_is_built(tmp_path: Path) -> None:
    p = tmp_path / "big.bat"
    p.write_text(BIG, encoding="utf-8")
    m = theory(p)
    with pytest.raises(ModelError) as err:
        m.initial_belief()
    (d,) = err.value.diagnostics
    assert d.code == "E901" and f"1000000 worlds, more than the bound of {MAX_INITIAL}" in d.message
    assert d.span is not None and d.span.line == 6
    assert len(m._worlds) == 1  # the empty world only: nothing was built before the refusal


def test_building_the_initial_belief_tells_its_progress(tmp_path: Path) -> None:
    p = tmp_path / "t.bat"
    p.write_text(BIG.replace("1000000", "5000"), encoding="utf-8")
    m = theory(p)
    told: list[int] = []
    m.progress = told.append
    assert len(m.initial_belief()) == 5000
    assert told == [0, 1024, 2048, 3072, 4096]


def test_a_sampled_run_and_an_explanation_tell_their_progress() -> None:
    import random

    from dsctl.analysis.explain import explain_trace
    from dsctl.analysis.sampling import sample_run
    from dsctl.semantics.engine import Engine

    prog = Loader("forall", None).program(DOMAINS / "gripper" / "grasp.golog")
    engine = Engine(prog)
    told: list[int] = []
    run = sample_run(engine, random.Random(1), progress=told.append)
    assert told == [1, 2] == [len(run.steps) - 1, len(run.steps)]
    told.clear()
    trace = [engine.model.ground_named("grasp", ("ok",)), engine.model.ground_named("sense", ("yes",))]
    explain_trace(trace, engine=engine, model=engine.model, progress=told.append)
    assert told == [1, 2]


def test_max_states_bounds_the_initial_belief(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text(BIG.replace("1000000", "10"), encoding="utf-8")
    (tmp_path / "t.golog").write_text('theory "t.bat";\nstay()\n', encoding="utf-8")
    prog = tmp_path / "t.golog"
    for args in (("run", prog, "--enumerate"), ("run", prog, "--seed", 1), ("export", prog, "--format", "drn")):
        code, out = dsctl(*args, "--max-states", 5)
        assert code == 1, (args, out)
        assert "error[E901]: the initial belief has 10 worlds, more than the bound of 5 (--max-states 5)" in out
        assert dsctl(*args, "--max-states", 10)[0] == 0, args
    code, out = dsctl("export", prog, "--format", "drn", "--stream", "--max-states", 5)
    assert code == 1 and "E901" in out


def limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


def run_limited(*args: object, stdin: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with open(stdin if stdin is not None else os.devnull, "rb") as f:
        return subprocess.run(
            [sys.executable, "-m", "dsctl", "--no-color", *(str(a) for a in args)],
            stdin=f,
            capture_output=True,
            text=True,
            preexec_fn=limited,
            env=env,
            cwd=ROOT,
        )


@pytest.fixture
def big(tmp_path: Path) -> Path:
    (tmp_path / "big.bat").write_text(BIG, encoding="utf-8")
    (tmp_path / "hl.bat").write_text(BIG_HL, encoding="utf-8")
    (tmp_path / "big.map").write_text(BIG_MAP, encoding="utf-8")
    (tmp_path / "big.golog").write_text('theory "big.bat";\nstay(); stay()\n', encoding="utf-8")
    (tmp_path / "big.trace").write_text("stay()\nstay()\n", encoding="utf-8")
    return tmp_path


@pytest.mark.parametrize(
    "args",
    [
        ("run", "big.golog", "--seed", 1),
        ("run", "big.golog", "--enumerate"),
        ("export", "big.golog", "--format", "prism"),
        ("explain", "trace", "big.trace", "--program", "big.golog"),
        ("verify-mapping", "big.map"),
        ("monitor", "big.golog", "big.trace"),
    ],
    ids=lambda a: a if isinstance(a, str) else None,
)
def test_a_million_world_prior_is_refused_clearly_in_1_gib(big: Path, args: tuple[object, ...]) -> None:
    r = run_limited(*[big / a if str(a).startswith("big.") else a for a in args])
    assert r.returncode in (1, 2), r.stderr[-2000:]
    out = r.stdout + r.stderr
    assert "error[E901]: the initial belief has 1000000 worlds, more than the bound of" in out, out[-2000:]
    assert f"{big / 'big.bat'}:6:" in out  # located at the initially axiom
    assert "Traceback" not in out and "MemoryError" not in out


def test_check_of_a_million_world_prior_answers_in_1_gib(big: Path) -> None:
    r = run_limited("check", big / "big.bat", "--json")
    assert r.returncode == 0, r.stderr[-2000:]
    (d,) = json.loads(r.stdout)["diagnostics"]
    assert d["code"] == "W901" and "the first 10000 of the 1000000 initial worlds" in d["message"]


# ---------------------------------------------------------------- lines


def test_monitor_refuses_a_20_mb_line_in_1_gib(tmp_path: Path) -> None:
    long = tmp_path / "long.txt"
    long.write_text("sense(" + "x" * 20_000_000 + ")\n", encoding="utf-8")
    prog = DOMAINS / "gripper" / "grasp.golog"
    for how in ("file", "stdin"):
        r = run_limited("monitor", prog, long) if how == "file" else run_limited("monitor", prog, stdin=long)
        assert r.returncode == 1, (how, r.stderr[-2000:])
        assert "error[E902]: line 1 of the actions is longer than 1048576 characters" in r.stdout + r.stderr
        assert "Traceback" not in r.stderr


def test_the_simulator_answers_a_long_request_with_an_error_and_goes_on() -> None:
    from dsctl.sim import MAX_LINE

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    request = "{" + "x" * (3 * MAX_LINE) + "}\n" + json.dumps({"action": "drop", "args": []}) + "\n"
    r = subprocess.run(
        [sys.executable, "-m", "dsctl.sim", str(GRIPPER)],
        input=request,
        capture_output=True,
        text=True,
        preexec_fn=limited,
        env=env,
    )
    assert r.returncode == 1, r.stderr  # a message was refused (and answered): the simulator says so at the end
    answers = [json.loads(line) for line in r.stdout.splitlines()]
    assert answers == [{"error": f"<stdin>:1: the message is longer than {MAX_LINE} bytes"}, {"nature": []}]
