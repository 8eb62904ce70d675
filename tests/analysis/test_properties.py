"""Temporal properties (``check-property``, issue 21): values derived by hand in exact rationals on
the gripper, programs with choices against the outcome queries of ``run --enumerate`` and against
strategies worked out by hand, and every template against Storm on dsctl's own DRN export labelled
with the property's formulas, on five domains."""

from __future__ import annotations

import json
import tempfile
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from dsctl import api
from dsctl.analysis import properties as P
from dsctl.analysis.chain import explore
from dsctl.diagnostics import InputError
from tests.conftest import DOMAINS, dsctl

GRIP = DOMAINS / "gripper"
_DIR = Path(tempfile.mkdtemp(prefix="dsctl-properties-"))
(_DIR / "gripper.bat").write_text((GRIP / "gripper.bat").read_text(encoding="utf-8"), encoding="utf-8")


def program(text: str, name: str) -> Path:
    path = _DIR / f"{name}.golog"
    path.write_text(f'theory "gripper.bat";\n{text}\n', encoding="utf-8")
    return path


def values(path: Path, *props: str, exact: bool = True) -> list[Any]:
    code, out = dsctl("check-property", path, *props, *(["--exact"] if exact else []), "--json")
    assert code in (0, 1, 3), out
    return json.loads(out)["results"]


def fr(v: object) -> Fraction:
    assert isinstance(v, str), v
    return Fraction(v)


# ---------------------------------------------------------------- by hand

GRASP = GRIP / "grasp.golog"  # grasp(); sense()


def test_templates_by_hand_on_one_grasp() -> None:
    """``grasp(); sense()``: the grasp holds with 4/5. A slip read as 'yes' (1/5 · 1/10 = 1/50) leaves
    the agent believing it holds with .72/.74 = 36/37 >= .9 while it does not: false confidence; after
    the grasp alone the belief is .8 < .9, so no other state has it. The initial state is judged
    (not holding), X is after the grasp, step bounds count actions, the end stays."""
    got = values(
        GRASP,
        "P=? [ F Holding ]",
        "P=? [ F (~Holding & B(Holding) >= 0.9) ]",
        "P=? [ G ~Holding ]",
        "P=? [ X Holding ]",
        "P=? [ F<=0 Holding ]",
        "P=? [ F<=1 Holding ]",
        'P=? [ ~Holding U "terminated" ]',
        'P=? [ ~"terminated" U Holding ]',
        'P=? [ G<=1 ~"terminated" ]',
        'P=? [ F "stuck" ]',
        'P=? [ F "diverged" ]',
        'R=? [ F "terminated" ]',
        "R=? [ F Holding ]",
        "R=? [ C<=1 ]",
        "R=? [ C<=5 ]",
        'P=? [ F ("terminated" & Know(Holding)) ]',
        'P=? [ F ("terminated" & B(Holding) > 0.5) ]',
    )
    want: list[str | None] = [
        "4/5", "1/50", "1/5", "4/5", "0", "4/5", "1/5", "4/5", "1", "0", "0", "2", None, "1", "2", "0", "37/50",
    ]  # fmt: skip
    assert [g["value"] for g in got] == want
    assert all(g["value_at_most"] == g["value"] for g in got)
    assert not any(g["bounded"] for g in got)


def test_bounded_verdicts_and_exit_statuses() -> None:
    code, out = dsctl("check-property", GRASP, "P>=0.8 [ F Holding ]", "--exact")
    assert code == 0, out
    assert "holds" in out
    code, out = dsctl("check-property", GRASP, "P>=0.8 [ F Holding ]", "P>0.8 [ F Holding ]", "--json", "--exact")
    assert code == 1, out
    res = json.loads(out)["results"]
    assert [r["holds"] for r in res] == [True, False]
    assert all(r["bounded"] for r in res)
    # in floats a value at the bound decides nothing: exact arithmetic decides it
    code, out = dsctl("check-property", GRASP, "P>=0.8 [ F Holding ]", "P>0.8 [ F Holding ]", "--json")
    assert code == 3 and [r["holds"] for r in json.loads(out)["results"]] == [None, None], out
    # stopped early the bounds decide only what they can: the retry loop at --epsilon 0.01
    retry = GRIP / "retry.golog"
    got = values(retry, 'P>=0.5 [ F "terminated" ]', "P<0.01 [ F (~Holding & B(Holding) >= 0.9) ]")
    assert got[0]["holds"] is True
    code, out = dsctl("check-property", retry, "--epsilon", "0.1", 'P>=0.99 [ F "terminated" ]', "--json")
    res = json.loads(out)["results"][0]
    assert res["holds"] is None and code == 3, out
    assert res["value"] < 0.99 <= res["value_at_most"]


def test_the_ended_run_stays_and_R_is_a_lower_bound_when_stopped_early() -> None:
    retry = GRIP / "retry.golog"
    res = values(retry, 'R=? [ F "terminated" ]', exact=False)[0]
    assert res["value_at_most"] is None and res["value"] > 2
    # a run that ends stays in its final state: after it ends, X judges it there again
    assert [v["value"] for v in values(program("nil", "nil"), 'P=? [ X "terminated" ]', "P=? [ G<=3 ~Holding ]")] == [
        "1",
        "1",
    ]


# ---------------------------------------------------------------- programs with choices


def test_choices_by_hand_the_strategy_sees_what_the_agent_observed() -> None:
    """``grasp(); sense(); (nil | drop(); grasp())``. F Holding: the first grasp holds with 4/5;
    grasping again after either reading adds 1/5 · 4/5: max 24/25, min (never again) 4/5; G ~Holding
    is its complement. F at the end with Holding is the outcome query: min 84/125, max 116/125
    (tests/analysis/test_choices.py derives them)."""
    p = program("grasp(); sense(); (nil | drop(); grasp())", "choice")
    got = values(
        p,
        "P=? [ F Holding ]",
        "Pmax=? [ F Holding ]",
        "P=? [ G ~Holding ]",
        'P=? [ F ("terminated" & Holding) ]',
        'R=? [ F "terminated" ]',
    )
    assert got[0]["value"] == {"min": "4/5", "max": "24/25"}
    assert got[0]["min_at_most"] == "4/5" and got[0]["max_at_most"] == "24/25"
    assert got[1]["value"] == "24/25"
    assert got[2]["value"] == {"min": "1/25", "max": "1/5"}
    assert got[3]["value"] == {"min": "84/125", "max": "116/125"}
    assert got[4]["value"] == {"min": "2", "max": "4"}
    code, out = dsctl("run", p, "--enumerate", "--exact", "--query", "Holding", "--json")
    assert json.loads(out)["queries"][0]["probability"] == got[3]["value"]


def test_a_bound_must_hold_under_every_strategy() -> None:
    p = program("grasp(); sense(); (nil | drop(); grasp())", "choice-bound")
    code, out = dsctl("check-property", p, "P>=0.8 [ F Holding ]", "--exact", "--json")
    assert code == 0 and json.loads(out)["results"][0]["holds"] is True
    code, out = dsctl("check-property", p, "P>=0.9 [ F Holding ]", "--exact", "--json")
    assert code == 1 and json.loads(out)["results"][0]["holds"] is False


# ---------------------------------------------------------------- the syntax


@pytest.mark.parametrize(
    ("prop", "column"),
    [
        ("Q=? [ F Holding ]", 1),
        ("P [ F Holding ]", 3),
        ("P=? F Holding", 5),
        ("P=? [ F Holding", 16),
        ("P=? [ Holding ]", 7),
        ('P=? [ F "done" ]', 9),
        ("P=? [ F Holdin ]", 9),
        ("P>=2 [ F Holding ]", 4),
        ("P=? [ F<=99999999999 Holding ]", 10),
        ("Pmax>=0.5 [ F Holding ]", 1),
        ('P=? [ F B("terminated") > 0.5 ]', 11),
        ("P=? [ X<=2 Holding ]", 8),
        ("P=? [ F (Holding & B(Holding) > 0.5 & exists g: Grip (Holding & B(Holding) > 0)) ]", 39),
    ],
)
def test_bad_properties_are_located_usage_errors(prop: str, column: int) -> None:
    code, out = dsctl("check-property", GRASP, prop)
    assert code == 2, out
    assert f"<property 1>:1:{column}:" in out, out
    assert "^" in out
    assert "QterminatedQ" not in out  # (how a label is read is not the user's business)


def test_state_formulas_through_a_mapping() -> None:
    """pick.golog runs pick() through pick.map: the high level's Holding is the low level's."""
    pick = GRIP / "pick.golog"
    hl, ll = values(pick, "P=? [ F Holding ]", 'P=? [ F ("terminated" & ~Holding) ]', exact=False)
    retry = values(GRIP / "retry.golog", "P=? [ F Holding ]", exact=False)[0]
    assert hl["value"] == pytest.approx(retry["value"], abs=1e-12)
    assert 0 < ll["value"] < 0.05


def test_the_api_parses_and_checks() -> None:
    prog = api.load_program(GRASP)
    prop = P.parse("P=? [ F Holding ]", prog.theory)
    chain = explore(api.Engine(prog, exact=True, representation="beliefs"), keep_weights=True)
    (r,) = P.check(chain, [prop])
    assert r.value == Fraction(4, 5)
    with pytest.raises(InputError):
        P.parse("P=? [ F Nope ]", prog.theory)


# ---------------------------------------------------------------- against Storm

stormpy = pytest.importorskip("stormpy")

TEMPLATES: list[tuple[str, str]] = [
    # (dsctl's property, Storm's on the labelled export: "start" is the start state, which picks the
    # true initial world and which dsctl does not judge; X is checked state by state)
    ("P=? [ F {a} ]", 'P=? [ F "psi" ]'),
    ("P=? [ G {b} ]", 'P=? [ G ("psi" | "start") ]'),
    ("P=? [ {b} U {a} ]", 'P=? [ ("phi" | "start") U "psi" ]'),
    ("P=? [ X {a} ]", 'X "psi"'),
    ("P=? [ F<=3 {a} ]", 'P=? [ F{{"actions"}}<=3 "psi" ]'),
    ("P=? [ F<=8 {a} ]", 'P=? [ F{{"actions"}}<=8 "psi" ]'),
    ('R=? [ F "terminated" ]', 'R{{"actions"}}=? [ F "terminated" ]'),
    ("R=? [ C<=4 ]", 'C R{{"actions"}}=? [ C<=4 ]'),
    ('P=? [ F ("terminated" & {a}) ]', 'P=? [ F "psi" ]'),
    ('P=? [ ~"terminated" U {a} ]', 'P=? [ ("phi" | "start") U "psi" ]'),
]

DOMAIN_ATOMS = [
    (GRIP / "grasp.golog", "Holding", "~Holding | B(Holding) < 0.9"),
    (DOMAINS / "textbook" / "toggle.golog", "Know(On)", "~On -> B(On) < 0.5"),
    (DOMAINS / "robot" / "robot.golog", "Loc(2)", "~Know(Loc(2))"),
    (DOMAINS / "robot" / "goto.golog", "Know(At(far))", "~(At(near) & ~Know(At(near)))"),
    (DOMAINS / "delivery" / "delivery.golog", "Know(Holding(letter))", "~Holding(letter) | Know(Holding(letter))"),
]


def _storm(chain: Any, prop: Any, storm_prop: str) -> float:
    from dsctl.analysis.storm import _env
    from dsctl.output.export.drn import mdp_to_drn

    mdp, labels, init = P.labelled_model(chain, prop)
    labels["start"] = {0}
    for name, states in labels.items():
        if not states:  # a label without states is not in the DRN model
            storm_prop = storm_prop.replace(f'"{name}"', "false")
    path = _DIR / "labelled.drn"
    path.write_text(mdp_to_drn(mdp, labels), encoding="utf-8")
    model = stormpy.build_model_from_drn(str(path))
    env = _env(False)
    if storm_prop.startswith("C "):
        # cumulative actions: from each initial state (the start's own step takes none and Storm
        # counts steps)
        f = stormpy.parse_properties(storm_prop[2:])[0]
        res = stormpy.model_checking(model, f, environment=env)
        return sum(float(q) * float(res.get_value(s)) for s, q in init)
    if storm_prop.startswith("X "):
        f = stormpy.parse_properties(f"P=? [ {storm_prop} ]")[0]
        res = stormpy.model_checking(model, f, environment=env)
        return sum(float(q) * float(res.get_value(s)) for s, q in init)
    f = stormpy.parse_properties(storm_prop)[0]
    res = stormpy.model_checking(model, f, environment=env, only_initial_states=True)
    return float(res.get_value(0))


@pytest.mark.parametrize(("path", "a", "b"), DOMAIN_ATOMS, ids=[p.stem for p, _, _ in DOMAIN_ATOMS])
def test_every_template_agrees_with_storm(path: Path, a: str, b: str) -> None:
    prog = api.load_program(path)
    low = prog.mapping.low if prog.mapping is not None else prog.theory
    props = [P.parse(t.format(a=a, b=b), low, prog.mapping) for t, _ in TEMPLATES]
    weights = any(p.needs_weights for p in props)
    chain = explore(api.Engine(prog, representation="beliefs" if weights else "auto"), keep_weights=weights)
    assert not chain.frontier and chain.deterministic
    results = P.check(chain, props)
    checked = 0
    for (_, storm_prop), prop, r in zip(TEMPLATES, props, results):
        want = _storm(chain, prop, storm_prop.format())
        assert r.value == pytest.approx(want, abs=1e-9), (prop.text, r.value, want)
        checked += 1
    assert checked == len(TEMPLATES)


# ---------------------------------------------------------------- witnesses (issue 21, item 3)


def test_witness_of_false_confidence_replays_with_explain() -> None:
    """The most probable way to false confidence on one grasp: the grasp slips and the sensor says
    yes (1/5 · 1/10); the replay line is a trace ``explain trace`` accepts as a run of the program."""
    code, out = dsctl("check-property", GRASP, "P=? [ F (~Holding & B(Holding) >= 0.9) ]", "--exact", "--json")
    w = json.loads(out)["results"][0]["witness"]
    assert w == {"trace": ["grasp(slip)", "sense(yes)"], "probability": "1/50", "satisfies": True, "ends": "decided"}
    code, out = dsctl("check-property", GRASP, "P=? [ F (~Holding & B(Holding) >= 0.9) ]")
    replay = next(x.strip() for x in out.splitlines() if x.strip().startswith("replay: "))
    assert replay == f"replay: dsctl explain trace 'grasp(slip), sense(yes)' --program {GRASP}"
    code, out = dsctl("explain", "trace", "grasp(slip), sense(yes)", "--program", GRASP)
    assert code == 0 and "complete" in out, out


def test_a_failed_bound_shows_its_counterexample() -> None:
    """P>=0.9 [ F Holding ] fails (4/5): the most probable run that never holds is the slip read
    as 'no' (1/5 · 9/10), a whole run."""
    code, out = dsctl("check-property", GRASP, "P>=0.9 [ F Holding ]", "--exact", "--json")
    assert code == 1
    w = json.loads(out)["results"][0]["witness"]
    assert w == {"trace": ["grasp(slip)", "sense(no)"], "probability": "9/50", "satisfies": False, "ends": "terminated"}
    code, out = dsctl("check-property", GRASP, "P>=0.5 [ F Holding ]", "--json")
    assert code == 0 and json.loads(out)["results"][0]["witness"] is None


def test_hostile_property_text_reaches_the_terminal_escaped() -> None:
    code, out = dsctl("check-property", GRASP, "P=? [ F Holding\x1b[2J ]")
    assert code == 2 and "\x1b" not in out, out
    code, out = dsctl("check-property", GRASP, "P>=1e-99999999 [ F Holding ]")
    assert code == 2, out


def test_choices_against_every_strategy_written_as_a_program() -> None:
    """The agent of ``grasp(); sense(); (nil | drop(); grasp())`` sees its reading (B(Holding) is
    36/37 after 'yes', 4/13 after 'no'): its four strategies are four programs without choices.
    The minimum and maximum of every property over the program with choices (the decision
    process) are the least and greatest of the four values (the plain chain), for properties judged
    in the true world, in the belief, at the end and within a step bound."""
    props = [
        "P=? [ F Holding ]",
        'P=? [ F ("terminated" & Holding) ]',
        "P=? [ G ~Holding ]",
        "P=? [ F<=3 Holding ]",
        "P=? [ F (~Holding & B(Holding) >= 0.9) ]",
        "P=? [ ~Holding U B(Holding) > 0.5 ]",
        'R=? [ F "terminated" ]',
        "R=? [ C<=3 ]",
    ]
    strategies = {
        "keep": "nil",
        "again": "drop(); grasp()",
        "again-after-no": "if B(Holding) > 0.5 then nil else drop(); grasp() fi",
        "again-after-yes": "if B(Holding) > 0.5 then drop(); grasp() else nil fi",
    }
    fixed = [
        [fr(v["value"]) for v in values(program(f"grasp(); sense(); {body}", f"strategy-{name}"), *props)]
        for name, body in strategies.items()
    ]
    both = values(program("grasp(); sense(); (nil | drop(); grasp())", "strategies"), *props)
    for k, got in enumerate(both):
        column = [f[k] for f in fixed]
        assert (fr(got["value"]["min"]), fr(got["value"]["max"])) == (min(column), max(column)), props[k]
    assert len({tuple(f) for f in fixed}) == 4  # the four strategies differ


def test_html_report_has_the_property_table_in_the_terminals_words() -> None:
    out_path = _DIR / "properties.html"
    code, out = dsctl("check-property", GRASP, "P>=0.9 [ F Holding ]", "--exact", "--html", out_path, "--force")
    assert code == 1, out
    html = out_path.read_text(encoding="utf-8")
    assert '<table id="properties">' in html
    assert "4/5" in html and "fails" in html
    assert "grasp(slip), sense(no)" in html  # the counterexample
    code, out = dsctl("check-property", GRASP, "P=? [ F Holding ]", "--html", GRASP)
    assert code == 2 and "E007" in out


def test_a_float_value_at_the_bound_decides_nothing(tmp_path: Path) -> None:
    """P = 18/25 exactly: in floats 0.7200000000000001, which 'P>0.72' must not call holding (the exact
    answer is fails); a bound further away is decided in floats as in exact arithmetic."""
    prog = tmp_path / "gs.golog"
    prog.write_text(f'theory "{GRIP / "gripper.bat"}";\ngrasp(); sense()\n', encoding="utf-8")
    prop = "P>0.72 [ F (Holding & B(Holding) >= 0.95) ]"
    assert dsctl("check-property", prog, prop, "--exact")[0] == 1  # fails: 18/25 is not above 18/25
    code, out = dsctl("check-property", prog, prop)
    assert code == 3 and "undecided" in out
    assert dsctl("check-property", prog, "P>0.71 [ F (Holding & B(Holding) >= 0.95) ]")[0] == 0
    assert dsctl("check-property", prog, "P>=1e-3 [ F Holding ]")[0] == 0
