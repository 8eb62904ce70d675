"""Hostile input: big numbers, long traces, escape codes, unsafe output paths, runs that never end.

Each section is one deliverable of the hardening work; the fuzzer in test_fuzz.py runs the hostile
corpus of this file through every command as well.
"""

from __future__ import annotations

import json
import math
import re
import tempfile
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dsctl.analysis.chain import explore
from dsctl.analysis.statistics import Analysis, Interval, analyse
from dsctl.cli import main
from dsctl.lang.loader import Loader
from dsctl.lang.parse import parse_text
from dsctl.lang.syntax import TraceFile
from dsctl.numbers import int_of
from dsctl.semantics.engine import Engine
from tests.hostile import HOSTILE, assert_inert

ROOT = Path(__file__).resolve().parents[2]

# ---------------------------------------------------------------- the trace reader is linear


def _cpu(fn: object, *args: object) -> float:
    """The least CPU time of three calls, without the garbage collector (whose passes grow with
    everything the test process holds, not with the input)."""
    import gc

    best = float("inf")
    gc.collect()
    gc.disable()
    try:
        for _ in range(3):
            t = time.process_time()
            fn(*args)  # type: ignore[operator]
            best = min(best, time.process_time() - t)
    finally:
        gc.enable()
    return best


def _traces(n: int) -> list[str]:
    """Traces of about ``n`` characters on one line: valid ones with blanks around arguments, and
    ones the fast reader must give up on (an argument of blanks that is no value)."""
    padded = "<" + ", ".join(["sonar(  3  )", "move( -1 ,  0 )"] * (n // 30)) + ">"
    blanks = "a(" + " " * n + "!)"
    blank_then_two = "a(" + " " * n + "1 1)"
    return [padded, blanks, blank_then_two]


def test_trace_reader_is_linear_in_its_input() -> None:
    # Four times the input (one line of about 1 MB) takes about four times the work: at most 8 times,
    # a generous ratio (linear gives 4, quadratic 16). The reader used to be quadratic on an argument
    # of blanks: about 30 s of CPU for 100 KB.
    for small, big in zip(_traces(250_000), _traces(1_000_000)):
        assert len(big) > 990_000
        t_small = _cpu(parse_text, small, "trace", "<linear>.trace")
        t_big = _cpu(parse_text, big, "trace", "<linear>.trace")
        assert t_big <= 8 * t_small + 0.05, (big[:20], t_small, t_big)


def test_padded_trace_reads_its_values() -> None:
    res = parse_text("<sonar(  3  ), move( − 1 ,\t0 )>", "trace", "<padded>.trace")
    assert isinstance(res.tree, TraceFile)
    assert [(a.name, a.args) for a in res.tree.actions] == [("sonar", (3,)), ("move", (-1, 0))]


# ---------------------------------------------------------------- no lost probability: diverged runs

TOGGLE = ROOT / "domains" / "textbook" / "toggle.bat"

_ATOMS = ["flip()", "look()", "nil", "?(Know(On))", "?(¬Know(On))", "?(B(On) > .5)"]
_CONDS = ["Know(On)", "¬Know(On)", "Know(¬On)", "true", "B(On) >= .9"]


@st.composite
def programs(draw: st.DrawFn, depth: int = 0) -> str:
    """A random program over the noisy toggle: actions, tests that may fail, branches and loops
    (some of which never end, with or without acting), and choices of the agent."""
    kinds = ["atom"] if depth >= 3 else ["atom", "seq", "if", "while", "choice"]
    kind = draw(st.sampled_from(kinds))
    if kind == "atom":
        return draw(st.sampled_from(_ATOMS))
    if kind == "seq":
        return f"{draw(programs(depth + 1))}; {draw(programs(depth + 1))}"
    if kind == "if":
        c = draw(st.sampled_from(_CONDS))
        return f"if {c} then {draw(programs(depth + 1))} else {draw(programs(depth + 1))} fi"
    if kind == "while":
        return f"while {draw(st.sampled_from(_CONDS))} do {draw(programs(depth + 1))} done"
    return f"({draw(programs(depth + 1))} | {draw(programs(depth + 1))})"


def _analyse(text: str, exact: bool, max_states: int = 200, max_actions: int | None = None) -> Analysis:
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "p.golog"
        p.write_text(f'theory "{TOGGLE}";\n{text}\n', encoding="utf-8")
        engine = Engine(Loader().program(p), exact=exact, representation="beliefs")
        return analyse(explore(engine, max_states=max_states, max_actions=max_actions), top=3)


def _ends(an: Analysis) -> list[Any]:
    return [an.termination, an.stuck, an.diverged, an.unexplored]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(programs(), st.sampled_from([None, 3]))
def test_every_run_ends_somehow(text: str, max_actions: int | None) -> None:
    # termination + stuck + diverged + unexplored = 1: exactly in exact arithmetic for a program
    # without choices; for each strategy of the agent otherwise, so the minima and maxima bracket 1
    an = _analyse(text, exact=True, max_actions=max_actions)
    if not an.has_choices:
        assert sum(_ends(an), Fraction(0)) == 1, (text, _ends(an))
        fl = _analyse(text, exact=False, max_actions=max_actions)
        assert math.isclose(sum(_ends(fl)), 1.0, abs_tol=1e-9)
    else:
        vals = [v if isinstance(v, Interval) else Interval(v, v) for v in _ends(an)]
        for i, v in enumerate(vals):
            assert 0 <= v.min <= v.max <= 1
            others = [w for j, w in enumerate(vals) if j != i]
            assert v.min + sum(w.max for w in others) >= 1, (text, vals)
            assert v.max + sum(w.min for w in others) <= 1, (text, vals)


def test_a_silent_loop_is_diverged() -> None:
    an = _analyse("look(); flip(); look(); if Know(On) then while true do nil done fi", exact=True)
    assert (an.termination, an.stuck, an.diverged, an.unexplored) == (Fraction(1, 10), 0, Fraction(9, 10), 0)
    assert [(t.status, t.probability) for t in an.traces] == [
        ("diverged", Fraction(9, 10)),
        ("terminated", Fraction(1, 10)),
    ]


def test_acting_for_ever_is_diverged() -> None:
    an = _analyse("while true do look() done", exact=True)
    assert (an.termination, an.stuck, an.diverged) == (0, 0, 1)


def test_half_the_runs_loop_for_ever() -> None:
    # the example: half the runs loop for ever; the other half terminates
    an = _analyse("flip(); look(); while Know(On) & B(On) > 2 | Know(¬On) do nil done", exact=True)
    assert an.termination + an.diverged == 1 and an.diverged > 0  # type: ignore[operator]


def test_diverged_in_text_and_json(tmp_path: Path) -> None:
    p = tmp_path / "p.golog"
    p.write_text(f'theory "{TOGGLE}";\nlook(); flip(); look(); if Know(On) then while true do nil done fi\n')
    out = CliRunner().invoke(main, ["run", str(p), "--enumerate", "--exact"]).output
    assert "diverged probability        9/10" in out and "[diverged]" in out
    js = json.loads(CliRunner().invoke(main, ["run", str(p), "--enumerate", "--exact", "--json"]).output)
    assert js["diverged_probability"] == "9/10"
    assert {t["status"] for t in js["traces"]} == {"diverged", "terminated"}


# ---------------------------------------------------------------- numbers of any size

BIG = "9" * 5000
BIGGER = "1" + "0" * 5000  # BIG + 1

BIG_BAT = f"""sort R = {BIG}..{BIGGER};
fluent F(R);
action go(x: R);
[a] F(x) <-> exists y (a = go(y) & x = y) | F(x) & ~exists y (a = go(y));
Poss(a) <-> true;
initially F({BIG});
"""
BIG_HIGH = f"""sort R = {BIG}..{BIGGER};
fluent G(R);
action hop(x: R);
[a] G(x) <-> a = hop(x) | ~exists y (a = hop(y)) & G(x);
Poss(a) <-> true;
l(a, u) <-> u = 1;
oi(a, a') <-> a = a';
initially G({BIG});
"""
BIG_MAP = f"""high "high.bat";
low "t.bat";
fluent G(x) |-> F(x) & x = {BIG} | F(x) & x = {BIGGER};
action hop(x) |-> go(x); ?(Know(F({BIGGER})) | Know(F({BIG})))
"""


def _run(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, list(args))
    assert res.exit_code != 70, res.output
    return res.exit_code, res.output


def _big_domain(tmp: Path) -> None:
    (tmp / "t.bat").write_text(BIG_BAT)
    (tmp / "t.golog").write_text(f'theory "t.bat";\ngo({BIGGER}); if Know(F({BIGGER})) then go({BIG}) fi\n')
    (tmp / "t.trace").write_text(f"go({BIGGER}), go({BIG})\n")
    (tmp / "t.json.trace").write_text(f'[["go", {BIGGER}], "go({BIG})"]\n')
    (tmp / "high.bat").write_text(BIG_HIGH)
    (tmp / "t.map").write_text(BIG_MAP)
    (tmp / "h.golog").write_text(f'mapping "t.map";\nhop({BIGGER})\n')


def test_5000_digit_literals_in_every_kind_of_file(tmp_path: Path) -> None:
    _big_domain(tmp_path)
    t = str(tmp_path)
    code, out = _run("check", f"{t}/t.bat", f"{t}/t.golog", f"{t}/t.trace", f"{t}/t.map", f"{t}/h.golog")
    assert code == 0, out
    code, out = _run("run", f"{t}/t.golog", "--json", "--seed", "1")
    assert code == 0 and json.loads(out)["runs"][0]["trace"] == [f"go({BIGGER})", f"go({BIG})"]
    for args in (
        ["run", f"{t}/t.golog"],
        ["run", f"{t}/t.golog", "--world", f"F({BIG})"],
        ["run", f"{t}/t.golog", "--enumerate"],
        ["run", f"{t}/h.golog", "--enumerate", "--exact", "--json"],
        ["explain", "trace", f"{t}/t.trace", "--program", f"{t}/t.golog"],
        ["explain", "trace", f"{t}/t.json.trace", "--program", f"{t}/t.golog", "--json"],
        ["explain", "trace", f"go({BIGGER})", "--map", f"{t}/t.map"],
        ["verify-mapping", f"{t}/t.map"],
        ["show", f"{t}/t.bat"],
        ["export", f"{t}/t.golog", "--format", "prism"],
        ["export", f"{t}/t.golog", "--format", "drn"],
        ["export", f"{t}/t.golog", "--format", "dot"],
    ):
        code, out = _run(*args)
        assert code in (0, 1), (args, out[-500:])
        assert BIG in out or BIGGER in out or "terminat" in out or "sound: yes" in out, args
    code, out = _run("explain", "trace", f"{t}/t.json.trace", "--program", f"{t}/t.golog", "--json")
    assert json.loads(out)["status"] == "complete"


def test_a_number_too_long_to_read_is_located(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text("sort D = {a};\nfluent F;\ninitially F & 1 = " + "7" * 100_001 + ";\n")
    code, out = _run("check", str(tmp_path / "t.bat"))
    assert code == 1 and "t.bat:3:19: error[E107]" in out and "100,001 digits" in out
    assert "7" * 200 not in out  # the line quoted is cut, not the whole number


def test_exact_results_with_10000_digit_denominators(tmp_path: Path) -> None:
    # flip() works with probability 1/2 + 10^-10000: the trace probabilities are p/q with q of 10,000 digits
    works = "0.5" + "0" * 9998 + "1"
    fails = "0.4" + "9" * 9998 + "9"
    bat = TOGGLE.read_text().replace("u = .9", f"u = {works}").replace("u = .1", f"u = {fails}")
    (tmp_path / "toggle.bat").write_text(bat)
    (tmp_path / "p.golog").write_text('theory "toggle.bat";\nflip(); look()\n')
    code, out = _run("run", str(tmp_path / "p.golog"), "--enumerate", "--exact", "--json")
    assert code == 0, out[-300:]
    probs = {tuple(t["trace"]): t["probability"] for t in json.loads(out)["traces"]}
    q = 10**10000
    expected = {
        ("flip(yes)", "look(on)"): Fraction(q // 2 + 1, q),
        ("flip(no)", "look(off)"): Fraction(q // 2 - 1, q),
    }
    assert {k: Fraction(*map(int_of, v.split("/"))) for k, v in probs.items()} == expected
    assert all(len(v.split("/")[1]) >= 10_000 for v in probs.values())
    code, out = _run("run", str(tmp_path / "p.golog"), "--enumerate", "--exact")
    assert code == 0 and "termination probability     1" in out and "0.5" in out


# ---------------------------------------------------------------- nothing from input acts on a terminal


def _invoke(args: list[str], colour: bool = False) -> tuple[int, str]:
    res = CliRunner().invoke(main, (["--color"] if colour else []) + args)
    out = res.output + (res.stderr if res.stderr_bytes is not None else "")
    assert res.exit_code != 70, out
    assert "Traceback" not in out
    return res.exit_code, out


def _hostile_domain(tmp: Path, evil: str) -> dict[str, Path]:
    """Files whose comments, strings, names and values carry ``evil``; the program's own file name too."""
    (tmp / "toggle.bat").write_text(TOGGLE.read_text() + f"// {evil}\ninitially On & Nope; // {evil}\n")
    (tmp / "ok.bat").write_text(TOGGLE.read_text() + f"// {evil}\n")
    name = "p" + "".join(c for c in evil if c not in "/\x00") + ".golog"
    prog = tmp / name
    prog.write_text(f'// {evil}\ntheory "ok.bat";\nlook(); flip() // {evil}\n')
    (tmp / "missing.golog").write_text(f'theory "{evil}.bat";\nlook()\n')
    (tmp / "bad.golog").write_text(f'theory "toggle.bat";\nlook(); // {evil}\n')
    (tmp / "j.trace").write_text(json.dumps([[f"look{evil}"], ["look", evil]]))
    (tmp / "c.trace").write_text(f"look(on) // {evil}\n, flip(yes)\n")
    return {"prog": prog}


def test_hostile_text_never_acts_on_the_terminal(tmp_path: Path) -> None:
    for k, evil in enumerate(HOSTILE):
        d = tmp_path / str(k)
        d.mkdir()
        files = _hostile_domain(d, evil)
        prog = str(files["prog"])
        cases = [
            ["check", str(d / "toggle.bat")],
            ["check", str(d / "missing.golog")],
            ["check", str(d / "bad.golog"), "--json"],
            ["check", str(d / f"{evil}.bat")],
            ["check", prog],
            ["show", prog],
            ["run", prog, "--seed", "1"],
            ["run", prog, "--samples", "3", "--seed", "1"],
            ["run", prog, "--enumerate"],
            ["run", prog, "--enumerate", "--json"],
            ["run", prog, "--world", f"On({evil})"],
            ["run", prog, "--world", evil],
            ["explain", "trace", str(d / "j.trace"), "--program", prog],
            ["explain", "trace", str(d / "c.trace"), "--program", prog],
            ["explain", "trace", str(d / "c.trace"), "--program", prog, "--json"],
            ["explain", "trace", f"look(on), {evil}", "--program", prog],
            ["explain", "trace", f"{evil}.trace", "--program", prog],
            ["explain", "trace", f"look({evil})", "--program", prog, "--json"],
            ["export", prog, "--format", "dot"],
            ["export", prog, "--format", "prism"],
            ["export", prog, "--format", "drn"],
            ["export", prog, "--format", "dot", "-o", str(d / f"x{evil}y.dot")],
            ["verify-mapping", str(d / f"{evil}.map")],
            ["optimize", prog, "--no-bound", "--max-candidates", "2"],
        ]
        for args in cases:
            for colour in (False, True):
                code, out = _invoke(args, colour)
                assert_inert(out, colour=colour)
                if evil.isprintable() and (code != 0 or "-o" in args) and evil in args[-1]:
                    assert evil in out  # shown as written, not read as markup
        if (
            evil.isprintable() and "/" not in evil
        ):  # the -o file with markup in its name was written under that very name
            assert (d / f"x{evil}y.dot").is_file()


def test_hostile_comment_is_quoted_as_escapes(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text("sort D = {a};\nfluent F;\ninitially G; // \x1b[2J\u202e\n")
    code, out = _invoke(["check", str(tmp_path / "t.bat")])
    assert code == 1 and "initially G; // \\x1b[2J\\u202e" in out
    caret = out.splitlines()[2]
    assert caret.index("^") - caret.index("|") - 2 == len("initially ")


def test_emoji_codes_from_input_are_shown_as_written(tmp_path: Path) -> None:
    (tmp_path / "t.bat").write_text("sort D = {a};\nfluent F;\ninitially G; // :smile: :thumbs_up:\n")
    code, out = _invoke(["check", str(tmp_path / "t.bat")])
    assert code == 1 and "// :smile: :thumbs_up:" in out
    csv = tmp_path / ":smile:.csv"
    code, out = _invoke(
        ["explain", "trace", "sonar(3)", "--program", str(ROOT / "domains/robot/robot.golog"), "--csv", str(csv)]
    )
    assert code == 0 and csv.is_file()
    assert f"wrote beliefs to {csv}" in out and "\U0001f604" not in out


def test_exports_of_a_hostile_program_still_parse(tmp_path: Path) -> None:
    stormpy = pytest.importorskip("stormpy", exc_type=ImportError)
    # a file name that would end a comment line and start model text, with quotes and escapes
    prog = tmp_path / "p\nmdp\n\x1b[2J\"'[x].golog"
    (tmp_path / "ok.bat").write_text(TOGGLE.read_text())
    prog.write_text('theory "ok.bat";\nlook(); flip()\n')
    for fmt in ("prism", "drn", "dot"):
        out = tmp_path / f"m.{fmt}"
        code, text = _invoke(["export", str(prog), "--format", fmt, "-o", str(out)])
        assert code == 0, text
        body = out.read_text()
        assert_inert(body.replace("\t", " "))
        if fmt in ("prism", "drn"):  # Storm reads it, and finds the program terminates for sure
            prop = 'P=? [F "terminated"]'
            if fmt == "prism":
                program = stormpy.parse_prism_program(str(out))
                props = stormpy.parse_properties(prop, program)
                model = stormpy.build_model(program, props)
            else:
                props = stormpy.parse_properties(prop)
                model = stormpy.build_model_from_drn(str(out))
            res = stormpy.model_checking(model, props[0])
            assert math.isclose(float(res.get_value(model.initial_states[0])), 1.0)
        else:  # every quoted DOT string closes on its line
            for line in body.splitlines():
                if not line.lstrip().startswith("//"):
                    assert re.fullmatch(r'(?:[^"]|"(?:[^"\\]|\\.)*")*', line), line


# ---------------------------------------------------------------- export -o is safe


def test_export_never_overwrites_an_input_or_an_existing_file(tmp_path: Path) -> None:
    files = _hostile_domain(tmp_path, "x")
    prog = files["prog"]
    before = prog.read_text()
    for target in (prog, tmp_path / "ok.bat"):
        code, out = _invoke(["export", str(prog), "--format", "dot", "-o", str(target), "--force"])
        assert code == 2 and "it is an input file" in out
    assert prog.read_text() == before
    (tmp_path / "old.dot").write_text("keep")
    code, out = _invoke(["export", str(prog), "--format", "dot", "-o", str(tmp_path / "old.dot")])
    assert code == 2 and "the file exists" in out and "--force" in out
    assert (tmp_path / "old.dot").read_text() == "keep"
    code, _ = _invoke(["export", str(prog), "--format", "dot", "-o", str(tmp_path / "old.dot"), "--force"])
    assert code == 0 and (tmp_path / "old.dot").read_text().startswith("// dsctl export")
    code, out = _invoke(["export", str(prog), "--format", "dot", "-o", str(tmp_path / "no" / "such" / "m.dot")])
    assert code == 2 and "there is no folder" in out
    code, out = _invoke(["export", str(prog), "--format", "dot", "-o", str(tmp_path)])
    assert code == 2 and "is a directory" in out
    if Path("/dev/full").exists():
        code, out = _invoke(["export", str(prog), "--format", "prism", "-o", "/dev/full"])
        assert code == 2 and "cannot write /dev/full" in out


# ---------------------------------------------------------------- smaller things


def test_ctrl_c_in_a_command_says_interrupted(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import dsctl.analysis.chain as chain

    def interrupt(*a: object, **k: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(chain, "explore", interrupt)
    res = CliRunner().invoke(main, ["run", str(ROOT / "domains" / "textbook" / "toggle.golog"), "--enumerate"])
    assert res.exit_code == 130 and "interrupted" in res.output


def test_ctrl_c_during_start_up_says_interrupted(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import builtins
    import sys

    from dsctl import start

    real = builtins.__import__

    def imports(name: str, *a: object, **k: object) -> object:
        if name in ("click", "cli") or name.endswith(".cli"):
            raise KeyboardInterrupt
        return real(name, *a, **k)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", imports)
    monkeypatch.setattr(sys, "argv", ["dsctl", "--version"])
    with pytest.raises(SystemExit) as exc:
        start.main()
    assert exc.value.code == 130 and capsys.readouterr().err == "interrupted\n"


def test_ctrl_c_to_a_running_dsctl(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys

    # a long exact analysis (minutes: explored to 1e-300, where the default 1e-10 stops in about a
    # second with fast rationals), interrupted once it runs: the child says on stdout when it has
    # imported dsctl and is about to start, so a slow machine cannot interrupt it earlier
    sonar3 = str(ROOT / "domains" / "textbook" / "sonar3.golog")
    argv = ["dsctl", "run", sonar3, "--enumerate", "--exact", "--epsilon", "1e-300"]
    child = f"import sys, dsctl.start\nsys.argv = {argv!r}\nprint('ready', flush=True)\ndsctl.start.main()\n"
    p = subprocess.Popen(
        [sys.executable, "-c", child],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert p.stdout is not None and p.stdout.readline() == "ready\n"
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130
    # interrupted while loading or solving: said on stderr; while exploring (1 s in, once start-up is
    # quick): the partial result, the runs explored so far, on stdout, as run --enumerate documents
    assert err == "interrupted\n" or (err == "" and "partial result (interrupted)" in out), (out[:300], err)


def test_deep_nesting_is_followed_or_located(tmp_path: Path) -> None:
    (tmp_path / "toggle.bat").write_text(TOGGLE.read_text())
    (tmp_path / "d.golog").write_text(
        'theory "toggle.bat";\n' + "if Know(On) then " * 1000 + "nil" + " fi" * 1000 + "\n"
    )
    code, out = _invoke(["run", str(tmp_path / "d.golog"), "--enumerate"])
    assert code == 0 and "termination probability     1" in out
    (tmp_path / "e.golog").write_text(
        'theory "toggle.bat";\n' + "while Know(On) do " * 20_000 + "nil" + " done" * 20_000 + "\n"
    )
    code, out = _invoke(["check", str(tmp_path / "e.golog")])
    assert code == 1 and re.search(r"e\.golog:2:\d+: error\[E106\]: this nests too deeply", out), out[:300]


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "toggle.bat").write_bytes(b"\xef\xbb\xbf" + TOGGLE.read_bytes())
    (tmp_path / "p.golog").write_bytes(b'\xef\xbb\xbftheory "toggle.bat";\nlook()\n')
    (tmp_path / "t.trace").write_bytes(b"\xef\xbb\xbflook(off)\n")
    assert _invoke(["check", str(tmp_path / "p.golog"), str(tmp_path / "t.trace")])[0] == 0
    code, out = _invoke(["explain", "trace", str(tmp_path / "t.trace"), "--program", str(tmp_path / "p.golog")])
    assert code == 0 and "verdict: complete" in out


def test_trace_paths_that_do_not_exist_are_said_so(tmp_path: Path) -> None:
    prog = str(ROOT / "domains" / "textbook" / "toggle.golog")
    for missing in ("nothere.trace", str(tmp_path / "z.json"), "some/dir/z"):
        code, out = _invoke(["explain", "trace", missing, "--program", prog])
        assert code == 2 and f"no such trace file: {missing}" in out, out
    code, out = _invoke(["explain", "trace", str(tmp_path), "--program", prog])
    assert code == 2 and "is a folder" in out
    code, out = _invoke(["explain", "trace", "look(on), flip(no)", "--program", prog])
    assert code == 1 and "explaining the trace" in out  # inline traces still work (this one is impossible: exit 1)


def test_folders_and_symlink_loops_are_named_plainly(tmp_path: Path) -> None:
    (tmp_path / "a.bat").symlink_to(tmp_path / "b.bat")
    (tmp_path / "b.bat").symlink_to(tmp_path / "a.bat")
    (tmp_path / "dir.bat").mkdir()
    (tmp_path / "gone.bat").symlink_to(tmp_path / "nowhere.bat")
    for target, words in (
        ("a.bat", "is a symbolic link that leads back to itself"),
        ("dir.bat", "is a folder"),
        ("gone.bat", "is a symbolic link to a file that does not exist"),
    ):
        (tmp_path / "p.golog").write_text(f'theory "{target}";\nnil\n')
        code, out = _invoke(["check", str(tmp_path / "p.golog")])
        assert code == 1 and f"'{target}' {words}" in out, out
    code, out = _invoke(["check", str(tmp_path / "a.bat")])
    assert code == 2 and "symbolic link that leads back to itself (a loop)" in out
    code, out = _invoke(["run", str(tmp_path / "a.bat")])
    assert code == 2 and "symbolic link that leads back to itself (a loop)" in out


def test_explain_says_when_the_program_cannot_go_on(tmp_path: Path) -> None:
    (tmp_path / "s.golog").write_text(f'theory "{TOGGLE}";\nlook(); ?(Know(On)); flip()\n')
    (tmp_path / "l.golog").write_text(f'theory "{TOGGLE}";\nlook(); while Know(¬On) do nil done\n')
    code, out = _invoke(["explain", "trace", "look(off)", "--program", str(tmp_path / "s.golog")])
    assert "the program cannot go on: it is stuck" in " ".join(out.split()) and "would go on" not in out
    code, out = _invoke(["explain", "trace", "look(off)", "--program", str(tmp_path / "l.golog")])
    assert "cannot go on: it loops for ever without acting" in " ".join(out.split())
    js = json.loads(_invoke(["explain", "trace", "look(off)", "--program", str(tmp_path / "s.golog"), "--json"])[1])
    assert js["status"] == "incomplete" and js["stopped"] == "stuck"
    code, out = _invoke(
        ["explain", "trace", "look(off)", "--program", str(ROOT / "domains" / "textbook" / "toggle.golog")]
    )
    assert "but the program would go on" in " ".join(out.split())


def test_a_foreign_file_is_named_and_not_quoted(tmp_path: Path) -> None:
    secret = "r00t:x:0:0:s3cr3t-t0ken:/r00t:/bin/bash\nm0re s3cr3t stuff\n"
    (tmp_path / "sub").mkdir()
    (tmp_path / "passwd.bat").write_text(secret)
    (tmp_path / "sub" / "p.golog").write_text('theory "../passwd.bat";\nnil\n')
    (tmp_path / "sub" / "q.golog").write_text(f'theory "{tmp_path / "passwd.bat"}";\nnil\n')
    (tmp_path / "sub" / "m.map").write_text('high "../passwd.bat";\nlow "../passwd.bat";\n')
    (tmp_path / "sub" / "h.golog").write_text('mapping "../passwd.map";\nnil\n')
    (tmp_path / "passwd.map").write_text(secret)
    for f in ("p.golog", "q.golog", "m.map", "h.golog"):
        for args in (
            ["check", str(tmp_path / "sub" / f)],
            ["check", str(tmp_path / "sub" / f), "--json"],
            ["run" if f.endswith(".golog") else "verify-mapping", str(tmp_path / "sub" / f)],
        ):
            code, out = _invoke(args)
            assert code in (1, 2) and "s3cr3t" not in out and "r00t" not in out, out
            assert "passwd" in out and "is not a dsctl" in out, out
