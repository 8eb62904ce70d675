"""Programs with the agent's choices (issue 17, item 1): every analysis gives the minimum and the
maximum over the agent's strategies (strategies that see its belief, not the true world), with
bounds where exploration stops early, and never an internal error. Checked by hand with exact
rationals on a small case, and over random programs against their fixed resolutions: each choice
replaced by one branch, each pi by one value, each star by a fixed number of rounds, a program
without choices whose value the plain Markov chain gives and which the minimum and maximum must
bracket."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import DOMAINS, dsctl

GRIP = DOMAINS / "gripper"
_DIR = Path(tempfile.mkdtemp(prefix="dsctl-choices-"))
(_DIR / "gripper.bat").write_text((GRIP / "gripper.bat").read_text(encoding="utf-8"), encoding="utf-8")


def program(text: str, name: str) -> Path:
    path = _DIR / f"{name}.golog"
    path.write_text(f'theory "gripper.bat";\n{text}\n', encoding="utf-8")
    return path


def run_json(*args: object) -> dict:
    code, out = dsctl("run", *args, "--json")
    assert code == 0, out
    return json.loads(out)


def fr(v: object) -> Fraction:
    assert isinstance(v, str), v
    return Fraction(v)


# ---------------------------------------------------------------- by hand


def test_the_reported_command_gives_min_and_max() -> None:
    """``(grasp() | drop()); sense()`` with ``--query Holding`` was an internal error (exit 70):
    a grasp holds with 4/5, a drop never."""
    p = program("(grasp() | drop()); sense()", "reported")
    code, out = dsctl("run", p, "--enumerate", "--query", "Holding")
    assert code == 0, out
    assert "Holding  min 0, max 0.8  (over the agent's choices)" in out
    got = run_json(p, "--enumerate", "--exact", "--query", "Holding")["queries"][0]
    assert got["probability"] == {"min": "0", "max": "4/5"}
    assert got["probability_at_most"] == {"min": "0", "max": "4/5"}


def test_min_and_max_by_hand_need_the_belief() -> None:
    """``grasp(); sense(); (nil | drop(); grasp())``, query Holding. After 'yes' the agent believes
    it holds with .72/.74 = 36/37, after 'no' with .08/.26 = 4/13; grasping again holds with 4/5.
    The best strategy keeps after 'yes' and grasps again after 'no': .72 + .26 * 4/5 = 116/125;
    the worst does the opposite: .74 * 4/5 + .08 = 84/125. (A strategy that saw the true world would
    reach .8 + .2 * .8 = 24/25: the agent's strategies must not.) Each fixed resolution (always
    keep, always grasp again) gives 4/5, in between."""
    yes, no = Fraction(74, 100), Fraction(26, 100)
    hi = yes * Fraction(36, 37) + no * Fraction(4, 5)
    lo = yes * Fraction(4, 5) + no * Fraction(4, 13)
    assert (hi, lo) == (Fraction(116, 125), Fraction(84, 125))
    p = program("grasp(); sense(); (nil | drop(); grasp())", "hand")
    out = run_json(p, "--enumerate", "--exact", "--query", "Holding", "--query", "B(Holding) > 0.5")
    assert out["queries"][0]["probability"] == {"min": str(lo), "max": str(hi)}
    # B(Holding) > 0.5 at the end: after 'yes' keeping, or grasping again (belief .8 then), always
    # holds; after 'no' keeping leaves 4/13 < .5: min .74, max 1
    assert out["queries"][1]["probability"] == {"min": "37/50", "max": "1"}
    assert out["expected_actions"] == {"min": "2", "max": "4"}
    for fixed in ("grasp(); sense(); nil", "grasp(); sense(); drop(); grasp()"):
        got = run_json(program(fixed, "hand-fixed"), "--enumerate", "--exact", "--query", "Holding")
        assert fr(got["queries"][0]["probability"]) == Fraction(4, 5)


def test_bounded_min_and_max_each_get_their_bounds() -> None:
    """A belief-threshold loop never closes: at --epsilon each of the minimum and the maximum lies in
    an interval of its own, in the text, the JSON and the HTML report alike."""
    p = program("grasp(); sense(); while B(Holding) < 0.95 do (grasp() | drop()); sense() done", "loop")
    out = run_json(p, "--enumerate", "--exact", "--epsilon", "1e-4", "--query", "Holding")
    q = out["queries"][0]
    lo, top = q["probability"], q["probability_at_most"]
    assert fr(lo["min"]) <= fr(top["min"]) <= fr(top["max"]) and fr(lo["min"]) <= fr(lo["max"]) <= fr(top["max"])
    assert fr(top["max"]) - fr(lo["max"]) <= Fraction(1, 10**4)
    # exact bounds are written as exact numbers, "1" too (it was the integer 1)
    assert out["termination_probability_at_most"] == "1" and isinstance(out["stuck_probability_at_most"], str)
    # termination: a first 'yes' (.74) ends the loop; after a 'no' the agent may drop for ever (min
    # 37/50, and no unexplored run can change that: the minimum's upper bound is 37/50 too), or drop
    # and grasp again until it believes it holds (max 1, on a cycle of the explored part)
    assert out["termination_probability"] == {"min": "37/50", "max": "1"}
    assert out["termination_probability_min_at_most"] == "37/50"
    assert fr(out["stuck_probability_min_at_most"]) <= fr(out["stuck_probability_at_most"])
    assert fr(out["stuck_probability_at_most"]) <= fr(out["unexplored_probability"]["max"])
    # the retry strategy (always grasp) holds at the end with 40/41 (domains/gripper/README.md)
    assert fr(lo["max"]) <= Fraction(40, 41) <= fr(top["max"])
    code, text = dsctl("run", p, "--enumerate", "--epsilon", "1e-4", "--query", "Holding")
    assert code == 0, text
    line = next(x for x in text.splitlines() if x.startswith("Holding"))
    assert "min " in line and "; max " in line and "(over the agent's choices)" in line
    line = next(x for x in text.splitlines() if x.startswith("termination probability"))
    assert line.endswith("min 0.74; max 1  (over the agent's choices)"), line
    html = _DIR / "loop.html"
    code, text = dsctl("run", p, "--enumerate", "--epsilon", "1e-4", "--query", "Holding", "--html", html)
    assert code == 0, text
    page = html.read_text(encoding="utf-8")
    html.unlink()
    assert '<table id="queries">' in page and "; max " in page
    assert "<tr><th>termination probability</th><td>min 0.74; max 1  (over the agent&#x27;s choices)</td></tr>" in page


def test_html_gives_the_lower_bound_of_expected_actions_not_infinity() -> None:
    """Where exploration stops early the expected number of actions is known only from below: the
    HTML report said ∞ for the retry loop (980/369, about 2.656), the terminal 'at least 2.6558'."""
    html = _DIR / "retry.html"
    code, text = dsctl("run", GRIP / "retry.golog", "--enumerate", "--html", html)
    assert code == 0, text
    page = html.read_text(encoding="utf-8")
    html.unlink()
    row = page.split("<th>expected number of actions</th>", 1)[1].split("</tr>", 1)[0]
    assert "at least 2.6558" in row and "add more" in row
    assert "∞" not in page


# ---------------------------------------------------------------- random programs and their resolutions

CONDS = ("B(Holding) > 0.5", "Know(Holding)", "¬Know(¬Holding)", "B(Holding) < 0.9")


@dataclass(frozen=True)
class Prog:
    kind: str  # act | test | seq | choice | if | star | pi | while
    parts: tuple[Prog, ...] = ()
    text: str = ""


def progs(depth: int, tests: bool = True) -> st.SearchStrategy[Prog]:
    """Random programs over the gripper; ``tests``: with tests of their own (``?(φ)``), else only
    the conditions of if and while."""
    acts = st.sampled_from(["grasp()", "drop()", "sense()", "nil"]).map(lambda a: Prog("act", text=a))
    leaf = st.one_of(acts, st.sampled_from(CONDS).map(lambda c: Prog("test", text=c))) if tests else acts
    if depth == 0:
        return leaf
    sub = progs(depth - 1, tests)
    return st.one_of(
        leaf,
        st.tuples(sub, sub).map(lambda p: Prog("seq", p)),
        st.tuples(sub, sub).map(lambda p: Prog("choice", p)),
        st.tuples(st.sampled_from(CONDS), sub, sub).map(lambda p: Prog("if", p[1:], p[0])),
        sub.map(lambda p: Prog("star", (p,))),
        st.tuples(sub, sub).map(lambda p: Prog("pi", p)),
        st.tuples(st.sampled_from(CONDS), sub).map(lambda p: Prog("while", p[1:], p[0])),
    )


def show(p: Prog, pick: list[bool] | None = None, var: str | None = None) -> str:
    """The program's text, or (``pick`` given: the bits that resolve it, used up in order) the text
    of one fixed resolution. A pi binds g over Grip: ``pi g: Grip . if g = ok then d1 else d2 fi``;
    resolved, g is one value."""

    def bit() -> bool:
        assert pick is not None
        return pick.pop(0) if pick else False

    def go(p: Prog, env: dict[int, str]) -> str:
        if p.kind == "act":
            return p.text
        if p.kind == "test":
            return f"?({p.text})"
        if p.kind == "seq":
            return f"{go(p.parts[0], env)}; {go(p.parts[1], env)}"
        if p.kind == "choice":
            if pick is None:
                return f"({go(p.parts[0], env)} | {go(p.parts[1], env)})"
            return go(p.parts[0] if bit() else p.parts[1], env)
        if p.kind == "if":
            return f"if {p.text} then {go(p.parts[0], env)} else {go(p.parts[1], env)} fi"
        if p.kind == "while":
            return f"while {p.text} do {go(p.parts[0], env)} done"
        if p.kind == "star":
            if pick is None:
                return f"({go(p.parts[0], env)})*"
            rounds = int(bit()) + int(bit())
            return "; ".join(["nil", *(go(p.parts[0], env) for _ in range(rounds))])
        assert p.kind == "pi"
        n = len(env)
        name = f"g{n}"
        value = name if pick is None else ("ok" if bit() else "slip")
        body = f"if {value} = ok then {go(p.parts[0], env | {n: value})} else {go(p.parts[1], env | {n: value})} fi"
        return f"pi {name}: Grip . ({body})" if pick is None else body

    return go(p, {})


def has_choice(p: Prog) -> bool:
    return p.kind in ("choice", "star", "pi") or any(has_choice(c) for c in p.parts)


QUERIES = ("Holding", "B(Holding) > 0.5")
BOUND = ("--max-actions", "5", "--max-states", "3000")


def number(v: object) -> Fraction:
    """An exact ("p/q") or a float result, as a fraction (a float converts exactly)."""
    if isinstance(v, float):
        return Fraction(v)
    return fr(v)


def interval(v: object) -> tuple[Fraction, Fraction]:
    if isinstance(v, dict):
        return number(v["min"]), number(v["max"])
    return number(v), number(v)


def values(out: dict) -> dict[str, tuple[tuple[Fraction, Fraction], tuple[Fraction, Fraction]]]:
    """Each value as (lower bounds, upper bounds), each a (min, max) pair (equal without choices)."""
    got = {}
    for q in out.get("queries", []):
        got[q["query"]] = (interval(q["probability"]), interval(q["probability_at_most"]))
    lo = interval(out["termination_probability"])
    top = interval(out["termination_probability_at_most"]) if out["bounded"] else lo
    # termination_probability_at_most bounds the maximum (and so the minimum too)
    got["termination"] = (lo, (top[1], top[1]))
    return got


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(progs(3, tests=False), st.lists(st.booleans(), min_size=0, max_size=24), st.booleans(), st.booleans())
def test_min_and_max_bracket_every_fixed_resolution(p: Prog, bits: list[bool], best_first: bool, exact: bool) -> None:
    """For a random program with choices: min <= the value of a fixed resolution <= max, for the
    termination probability and the queries. Each value is an interval where exploration stopped
    ([v, v + u]): then the lower bound of the minimum is at most the upper bound of the fixed value,
    and its lower bound at most the upper bound of the maximum.

    The programs have no tests of their own: a branch that begins with a failing test is no option
    of the agent's (it takes another), so a resolution that picks it would be no strategy of its."""
    if not has_choice(p):
        p = Prog("choice", (p, Prog("act", text="grasp()")))
    stop = ("--epsilon", "1e-3") if best_first else ()
    how = ("--exact",) if exact else ()
    slack = Fraction(0) if exact else Fraction(1, 10**9)  # floats: the solvers' rounding
    qs = [a for q in QUERIES for a in ("--query", q)]
    code, out = dsctl("run", program(show(p), "random"), "--enumerate", *how, *BOUND, *stop, *qs, "--json")
    assert code in (0, 1), out  # 1: the model breaks a rule of the semantics (a located error), never 70
    if code == 1:
        return
    mm = values(json.loads(out))
    fixed_text = show(p, list(bits))
    code, out = dsctl("run", program(fixed_text, "fixed"), "--enumerate", *how, *BOUND, *stop, *qs, "--json")
    assert code == 0, (fixed_text, out)
    fx = values(json.loads(out))
    for key, ((min_lo, max_lo), (min_hi, max_hi)) in mm.items():
        (f_lo, _), (f_hi, _) = fx[key]
        assert min_lo <= max_lo + slack and min_hi <= max_hi + slack, key
        assert min_lo <= f_hi + slack, (key, fixed_text)
        assert f_lo <= max_hi + slack, (key, fixed_text)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(progs(2), st.sampled_from(["beliefs", "support", "auto"]), st.sampled_from(["random", "first", "last"]))
def test_no_option_is_an_internal_error_on_choices(p: Prog, rep: str, choice: str) -> None:
    """Every way of running a program with choices (queries, representations, floats and exact,
    bounded, text, JSON, HTML, sampled with each strategy) ends in a result or a located error
    (exit 1 or 2), never an internal error (exit 70)."""
    if not has_choice(p):
        p = Prog("choice", (p, Prog("act", text="drop()")))
    path = program(show(p), "options")
    html = _DIR / "options.html"
    qs = ("--query", "Holding", "--query", "Know(Holding)")
    for args in (
        ("--enumerate", *qs, *BOUND),
        ("--enumerate", "--exact", *qs, *BOUND, "--json"),
        ("--enumerate", "--epsilon", "1e-3", *qs, "--max-states", "3000"),
        ("--enumerate", "--exact", "--epsilon", "1e-3", *qs, "--max-states", "3000", "--json"),
        ("--enumerate", *qs, *BOUND, "--html", html),
        ("--enumerate", "--solver", "storm", *qs, *BOUND, "--json"),  # exit 2 (E015) without stormpy
        ("--samples", "20", "--seed", "1", "--max-actions", "8"),
        ("--samples", "20", "--seed", "1", "--max-actions", "8", "--json"),
        ("--seed", "2", "--max-actions", "8"),
    ):
        code, out = dsctl("run", path, "--representation", rep, "--choice", choice, *args)
        assert code in (0, 1, 2), (args, out)
        assert "internal error" not in out
        html.unlink(missing_ok=True)


@pytest.mark.parametrize("exact", [False, True])
def test_a_refined_program_with_choices_has_its_misread_probability(exact: bool) -> None:
    """A high-level program with choices run through its mapping: queries with min and max, and the
    misread probability (under the random strategy)."""
    (_DIR / "gripper-hl.bat").write_text((GRIP / "gripper-hl.bat").read_text(encoding="utf-8"), encoding="utf-8")
    (_DIR / "pick.map").write_text((GRIP / "pick.map").read_text(encoding="utf-8"), encoding="utf-8")
    hl = _DIR / "hl.golog"
    hl.write_text('mapping "pick.map";\n(pick() | drop()); (drop() | pick())\n', encoding="utf-8")
    args = ["--enumerate", "--query", "Holding", "--epsilon", "1e-6", *(["--exact"] if exact else [])]
    out = run_json(hl, *args)
    q = out["queries"][0]
    assert set(q["probability"]) == {"min", "max"} and set(q["probability_at_most"]) == {"min", "max"}
    # dropping twice never misreads; a pick misreads with 1/41 (its abstraction error), and a pick
    # that held cannot misread later: the maximum is 1/41
    if exact:
        lo, top = interval(out["misread_probability"]), interval(out["misread_probability_at_most"])
        assert lo[0] == top[0] == 0
        assert lo[1] <= Fraction(1, 41) <= top[1] and top[1] - lo[1] < Fraction(1, 10**5)
    code, text = dsctl("run", hl, *args)
    assert code == 0 and "misread probability" in text, text


def hl_progs(depth: int) -> st.SearchStrategy[Prog]:
    """Random high-level programs over Σ_pick (pick, drop), refined through pick.map."""
    leaf = st.sampled_from(["pick()", "drop()", "nil"]).map(lambda a: Prog("act", text=a))
    if depth == 0:
        return leaf
    sub = hl_progs(depth - 1)
    return st.one_of(
        leaf,
        st.tuples(sub, sub).map(lambda p: Prog("seq", p)),
        st.tuples(sub, sub).map(lambda p: Prog("choice", p)),
        sub.map(lambda p: Prog("star", (p,))),
    )


def misread_values(out: dict) -> tuple[tuple[Fraction, Fraction], tuple[Fraction, Fraction]]:
    return interval(out["misread_probability"]), interval(out["misread_probability_at_most"])


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hl_progs(2), st.lists(st.booleans(), min_size=0, max_size=12))
def test_misread_min_and_max_bracket_every_fixed_resolution(p: Prog, bits: list[bool]) -> None:
    """The misread probability of a refined program with choices is its minimum and maximum over the
    agent's strategies (it was the random strategy's alone); a fixed resolution's lies between."""
    if not has_choice(p):
        p = Prog("choice", (p, Prog("act", text="pick()")))
    for name in ("gripper-hl.bat", "pick.map"):
        (_DIR / name).write_text((GRIP / name).read_text(encoding="utf-8"), encoding="utf-8")

    def analyse(text: str, name: str) -> dict:
        path = _DIR / f"{name}.golog"
        path.write_text(f'mapping "pick.map";\n{text}\n', encoding="utf-8")
        return run_json(path, "--enumerate", "--exact", "--epsilon", "1e-4", "--max-actions", "12")

    (min_lo, max_lo), (min_hi, max_hi) = misread_values(analyse(show(p), "hl-random"))
    assert min_lo <= max_lo and min_hi <= max_hi
    fixed = show(p, list(bits))
    (f_lo, _), (f_hi, _) = misread_values(analyse(fixed, "hl-fixed"))
    assert min_lo <= f_hi and f_lo <= max_hi, fixed


def test_the_agents_decision_states_are_not_merged_by_rounding(tmp_path: Path) -> None:
    """With choices the agent's decision states are grouped by belief: in floats two beliefs that agree
    to 12 digits but differ exactly were one decision state, and the expected actions moved from the
    exact 18.8754 to 18.2334 (the same chain of 398 states)."""
    low = """sort G = {set, clear, keep};
fluent Holding;
action mix(nature g: G);
□[a] Holding ≡ a = mix(set) ∨ Holding ∧ a ≠ mix(clear);
□Poss(a) ≡ ⊤;
□l(a, u) ≡ a = mix(set) ∧ u = .5 ∨ a = mix(clear) ∧ u = .05 ∨ a = mix(keep) ∧ u = .45;
□oi(a, a') ≡ ∃g, h (a = mix(g) ∧ a' = mix(h)) ∨ a = a';
initially { 0.95: Holding, 0.05: ¬Holding };
"""
    (tmp_path / "low.bat").write_text(low, encoding="utf-8")
    p = tmp_path / "l.golog"
    p.write_text('theory "low.bat";\nwhile B(Holding) >= 0.9 do (mix() | nil); (mix() | nil) done\n', encoding="utf-8")
    args = ("run", p, "--enumerate", "--max-states", "400", "--json")
    floats = json.loads(dsctl(*args)[1])
    exact = json.loads(dsctl(*args, "--exact")[1])
    assert floats["states"] == exact["states"]
    f, e = floats["expected_actions_at_least"], exact["expected_actions_at_least"]
    for k in ("min", "max"):
        assert abs(f[k] - float(Fraction(e[k]))) < 1e-9, (f, e)
