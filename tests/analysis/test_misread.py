"""Misreadings outside the explanation (issue 17, item 7): a sampled run flags where z_h disagrees
with the true world at the end of a high-level step, ``--samples`` gives the share of such runs with
its Wilson interval, and ``explain --map`` says when z_h is not executable at the high level. The
judgement is the explanation's: each sampled run is held against the explanation of its own trace."""

from __future__ import annotations

import json
import random
from fractions import Fraction
from pathlib import Path

from click.testing import CliRunner

from dsctl import api
from dsctl.analysis.confidence import wilson
from dsctl.analysis.sampling import sample_many, sample_run
from dsctl.cli import main
from tests.conftest import BROKEN, DOMAINS, dsctl

PICK = DOMAINS / "gripper" / "pick.golog"


def test_a_sampled_run_flags_its_misreading() -> None:
    """Seed 2: the grasp slips, the sensor says yes anyway; pick() ends with z_h holding, the gripper
    empty."""
    code, out = dsctl("run", PICK, "--seed", "2")
    assert code == 0, out
    assert "misread: at the end of pick() (after 2 actions): z_h says Holding, the true world ¬Holding" in out
    code, out = dsctl("run", PICK, "--seed", "2", "--json")
    run = json.loads(out)["runs"][0]
    assert run["trace"] == ["grasp(slip)", "sense(yes)"]
    assert run["misread"] == [{"hl_action": "pick()", "after": 2, "atom": "Holding", "z_h": True}]
    code, out = dsctl("run", PICK, "--seed", "3", "--json")
    run = json.loads(out)["runs"][0]
    assert run["trace"] == ["grasp(ok)", "sense(yes)"] and run["misread"] == []


def test_sampled_misreadings_are_the_explanations() -> None:
    """Every sampled run of the refined program misreads exactly where the explanation of its trace
    finds a misreading (the initial state is known, so the trace determines the actual world), and
    sample_many counts the runs that do."""
    prog = api.load_program(PICK)
    engine = api.Engine(prog, exact=True)
    rng = random.Random(7)
    flagged = 0
    for _ in range(300):
        run = sample_run(engine, rng)
        ex = api.explain(", ".join(str(a) for a in run.trace), prog, exact=True)
        assert [(m.hl_action, m.after, m.atom, m.z_h) for m in run.misreads] == [
            (m.hl_action, m.step + 1, m.atom, m.z_h) for m in ex.misread
        ]
        flagged += bool(run.misreads)
    assert flagged > 0
    s = sample_many(engine, 300, 7)
    assert s.misread_runs == flagged
    assert sample_many(api.Engine(api.load_program(DOMAINS / "gripper" / "retry.golog")), 10, 1).misread_runs is None


def test_samples_give_the_misread_frequency_with_its_wilson_interval() -> None:
    """4000 runs of pick: the share that misreads, with the 95% Wilson interval, which holds the
    exact misread probability 1/41 (the abstraction error of domains/gripper/README.md)."""
    code, out = dsctl("run", PICK, "--samples", "4000", "--seed", "1", "--json")
    assert code == 0, out
    summary = json.loads(out)["summary"]
    k = summary["misread_runs"]
    e = wilson(k, 4000)
    assert summary["misread_frequency"] == {"estimate": k / 4000, "low": e.low, "high": e.high}
    assert e.low <= 1 / 41 <= e.high
    code, out = dsctl("run", PICK, "--samples", "4000", "--seed", "1")
    assert f"misread in {k} runs ({100 * k / 4000:.1f}%), 95% Wilson interval [" in out
    assert "note: misread = z_h reads a mapped atom otherwise than the true world" in out
    # runs seeded one by one (--precision) count them too
    code, out = dsctl("run", PICK, "--samples", "500", "--seed", "1", "--precision", "0.5", "--json")
    summary = json.loads(out)["summary"]
    assert 0 < summary["misread_runs"] < 500 and summary["misread_frequency"]["low"] > 0
    # the exact analysis agrees: 1/41
    code, out = dsctl("run", PICK, "--enumerate", "--exact", "--epsilon", "1e-12", "--json")
    an = json.loads(out)
    assert Fraction(an["misread_probability"]) <= Fraction(1, 41) <= Fraction(an["misread_probability_at_most"])


def test_monitor_flags_a_misreading() -> None:
    """The monitor flags the misreading at the end of pick(), in text and JSON, as explain does."""
    res = CliRunner().invoke(main, ["--no-color", "monitor", str(PICK), "-"], input="grasp(slip)\nsense(yes)\n")
    assert res.exit_code == 0, res.output
    assert "misread: at the end of pick() (after 2 actions): z_h says Holding, the true world ¬Holding" in res.output
    res = CliRunner().invoke(main, ["monitor", str(PICK), "-", "--json"], input="grasp(slip)\nsense(yes)\n")
    end = json.loads(res.output.splitlines()[-1])
    assert end["status"] == "complete"
    assert end["misread"] == [{"hl_action": "pick()", "after": 2, "atom": "Holding", "z_h": True}]
    res = CliRunner().invoke(main, ["monitor", str(PICK), "-", "--json"], input="grasp(ok)\nsense(yes)\n")
    assert "misread" not in res.output


def test_explain_says_when_z_h_is_not_executable() -> None:
    """delivery-drop-office-only: the high level allows drop(letter) only in the office; a trace that
    drops it in the mailroom reads as a z_h the high level cannot execute, and explain says so beside
    z_h (text) and as data (JSON)."""
    mp = BROKEN / "delivery-drop-office-only.map"
    trace = "loc(1), grasp(letter, ok), feel(letter, held), drop(letter)"
    code, out = dsctl("explain", "trace", trace, "--map", mp)
    lines = out.splitlines()
    at = next(i for i, x in enumerate(lines) if x.startswith("z_h = "))
    assert lines[at + 1] == (
        "z_h is not executable: drop(letter) is not possible at the high level in At(mailroom), "
        "Holding(letter), In(parcel,hall) (action 3 of z_h)"
    )
    assert sum("not possible at the high level" in x for x in lines) == 1  # not repeated as a note
    code, out = dsctl("explain", "trace", trace, "--map", mp, "--json")
    ex = json.loads(out)
    assert ex["hl_executable"] is False
    assert ex["hl_not_possible"] == {
        "index": 2,
        "hl_action": "drop(letter)",
        "state": ["At(mailroom)", "Holding(letter)", "In(parcel,hall)"],
        "complete": True,
    }
    code, out = dsctl("explain", "trace", "grasp(slip), sense(yes)", "--program", PICK, "--json")
    ex = json.loads(out)
    assert ex["hl_executable"] is True and ex["hl_not_possible"] is None
    code, out = dsctl("explain", "trace", "sonar(3)", "--program", DOMAINS / "robot" / "robot.golog", "--json")
    assert json.loads(out)["hl_executable"] is None  # no mapping, no z_h


def test_html_reports_show_the_misreadings(tmp_path: Path) -> None:
    one, many = tmp_path / "run.html", tmp_path / "samples.html"
    code, out = dsctl("run", PICK, "--seed", "2", "--html", one)
    assert code == 0, out
    page = one.read_text(encoding="utf-8")
    assert '<div id="misread">' in page and "z_h says Holding, the true world ¬Holding" in page
    code, out = dsctl("run", PICK, "--samples", "400", "--seed", "1", "--html", many)
    assert code == 0, out
    page = many.read_text(encoding="utf-8")
    assert '<p id="misread">' in page and "95% Wilson interval" in page
