"""Online runs: the program against an executor speaking JSON lines; the shipped simulator end to
end; and every way an executor can fail, each naming the step, with the trace so far kept."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from dsctl import api
from dsctl.cli import main
from dsctl.online import Executor, _replaceable, loads, run_online, value_from_json
from dsctl.semantics.engine import Engine

ROOT = Path(__file__).resolve().parents[2]
SIM = f"{sys.executable} -m dsctl.sim domains/robot/robot.bat"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


@pytest.fixture(autouse=True)
def at_root(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)


def online(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, ["--no-color", "run", *args], catch_exceptions=False)
    return res.exit_code, res.output


def script(tmp_path: Path, body: str) -> str:
    p = tmp_path / "executor.py"
    p.write_text("import json, sys\n" + body)
    return f"{sys.executable} {p}"


@pytest.mark.parametrize("seed", [1, 3])
def test_the_paper_program_against_the_simulator_explains_as_complete(tmp_path: Path, seed: int) -> None:
    out = tmp_path / "run.trace"
    code, text = online("domains/robot/goto.golog", "--online", "--executor", f"{SIM} --seed {seed}",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 0, text
    assert "terminated after" in text and "z_h = ⟨goto(near), goto(far)⟩" in text
    prog = api.load_program("domains/robot/goto.golog")
    ex = api.explain(str(out), prog)
    assert ex.status == "complete"
    assert [a.pretty() for a in ex.hl_trace] == ["goto(near)", "goto(far)"]


def test_the_belief_is_progressed_exactly_by_the_answers(tmp_path: Path) -> None:
    # an executor that answers a fixed script: the paper's trace (1), finished
    answers = [3, 0, 3, -1, 2, -1, 1, 1, 1, 3, 1, 2, 1, 4, 0, 4, 1, 6, 2, 7]
    exe = script(tmp_path, f"ans = {answers}\nfor line in sys.stdin:\n    m = json.loads(line)\n"
                 "    if 'end' in m: break\n    print(json.dumps({'nature': [ans.pop(0)]}), flush=True)\n")  # fmt: skip
    prog = api.load_program("domains/robot/goto.golog")
    engine = Engine(prog, exact=True, representation="beliefs")
    ex = Executor(exe, 10)
    try:
        r = run_online(engine, ex)
    finally:
        ex.close({"end": "done"})
    assert r.status == "terminated" and len(r.steps) == 20
    # the same trace explained offline gives the same beliefs, exactly
    expl = api.explain(", ".join(str(a) for a in r.trace), prog, exact=True)
    assert expl.status == "complete"

    def rows(steps: list[Any]) -> list[dict[str, object]]:
        return [{str(w): p for w, p in s.belief.rows()} for s in steps]

    assert rows(expl.steps) == rows(r.steps)
    assert rows(r.steps)[1] == {"{Loc(2)}": Fraction(3, 5), "{Loc(1)}": Fraction(1, 5), "{Loc(3)}": Fraction(1, 5)}


@pytest.mark.parametrize(
    "body, message",
    [
        ("for line in sys.stdin:\n    print('this is not json', flush=True)\n", "is not JSON"),
        ("import time\nfor line in sys.stdin:\n    time.sleep(30)\n", "no answer within 0.5 s"),
        ("sys.stdin.readline()\nsys.exit(3)\n", "exited with status 3"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [50]}), flush=True)\n", "not a value of Step"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [2]}), flush=True)\n", "the theory makes impossible"),
        ("for line in sys.stdin:\n    print(json.dumps({'error': 'motor off'}), flush=True)\n", "motor off"),
        ("for line in sys.stdin:\n    print(json.dumps({'nature': [1, 2]}), flush=True)\n", "the answer gives 2"),
        # numbers that are not numbers of any sort: refused by name, never an OverflowError (exit 70)
        ("for line in sys.stdin:\n    print('{\"nature\": [Infinity]}', flush=True)\n", "Infinity is not a finite"),
        ("for line in sys.stdin:\n    print('{\"nature\": [-Infinity]}', flush=True)\n", "-Infinity is not a finite"),
        ("for line in sys.stdin:\n    print('{\"nature\": [NaN]}', flush=True)\n", "NaN is not a finite number"),
        ("for line in sys.stdin:\n    print('{\"nature\": [1e400]}', flush=True)\n", "1e400 is not a finite number"),
        (
            "for line in sys.stdin:\n    print('{\"nature\": [' + '7' * 5000 + ']}', flush=True)\n",
            "more than 1000 digits",
        ),
        ("for line in sys.stdin:\n    print('{\"error\": NaN}', flush=True)\n", "could not do move(-1): NaN"),
        (
            "for line in sys.stdin:\n    print('{\"nature\": ' + '[' * 99999 + ']' * 99999 + '}', flush=True)\n",
            "nested more than",
        ),  # fmt: skip
        # the line cap stays: an answer longer than 1 MiB is refused
        (
            "for line in sys.stdin:\n    print('{\"nature\": [\"' + 'x' * (2 << 20) + '\"]}', flush=True)\n",
            "longer than 1048576 bytes",
        ),  # fmt: skip
        ("sys.stdin.readline()\nimport os, signal\nos.kill(os.getpid(), signal.SIGKILL)\n", "exited with status -9"),
    ],
)
def test_executor_failures_name_the_step_and_keep_the_trace(tmp_path: Path, body: str, message: str) -> None:
    # the first answer is right (sonar reads 3 at Loc(3)), then the executor misbehaves
    exe = script(tmp_path, "line = sys.stdin.readline()\nprint(json.dumps({'nature': [3]}), flush=True)\n" + body)
    out = tmp_path / "so-far.trace"
    code, text = online("domains/robot/robot.golog", "--online", "--executor", exe, "--timeout", "0.5",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 1, text
    assert "failed after 1 action" in text
    assert "step 1 (move(-1))" in text and message in text
    assert "⟨sonar(3)⟩" in out.read_text()
    ex = api.explain(str(out), api.load_program("domains/robot/robot.golog"))
    assert ex.status == "incomplete"


def test_json_lines(tmp_path: Path) -> None:
    code, text = online("domains/robot/robot.golog", "--online", "--executor", f"{SIM} --seed 2", "--json")
    assert code == 0
    lines = [json.loads(x) for x in text.splitlines()]
    assert lines[-1]["status"] == "terminated" and lines[-1]["steps"] == len(lines) - 1
    assert lines[0]["step"] == 0 and lines[0]["action"].startswith("sonar(")
    assert abs(sum(float(b["probability"]) for b in lines[0]["belief"]) - 1) < 1e-9


def test_usage_errors() -> None:
    assert online("domains/robot/robot.golog", "--online")[0] == 2
    assert online("domains/robot/robot.golog", "--executor", "x")[0] == 2
    assert online("domains/robot/robot.golog", "--trace-out", "x.trace")[0] == 2
    code, text = online("domains/robot/robot.golog", "--online", "--executor", "/no/such/executor")
    assert code == 2 and "cannot start the executor" in text


def test_values_from_json() -> None:
    srt = api.load_theory("domains/robot/robot.bat").sorts["Reading"]
    assert value_from_json(3, srt) == 3 and value_from_json("3", srt) == 3
    odd = loads("[1e400, -Infinity, NaN]")
    assert isinstance(odd, list) and [str(x) for x in odd] == ["1e400", "-Infinity", "NaN"]
    for bad in (True, 99, "1" * 5000, [1], None, "x", float("inf"), float("nan"), "1/0", *odd):
        with pytest.raises(ValueError):
            value_from_json(bad, srt)
    assert loads("[3, 2.5]") == [3, 2.5]


def test_a_bad_quote_in_the_executor_is_a_located_usage_error() -> None:
    code, text = online("domains/robot/robot.golog", "--online", "--executor", "python3 'robot.py --port 1")
    assert code == 2, text
    assert "<--executor>:1:9: error[E010]" in text and "a quote ' that is never closed" in text
    assert "   1 | python3 'robot.py --port 1" in text and "Traceback" not in text and "internal" not in text
    code, text = online("domains/robot/robot.golog", "--online", "--executor", "python3 robot.py\\")
    assert code == 2 and "a backslash with nothing after it" in text


def loop_program(tmp_path: Path) -> Path:
    """A program that senses for ever: its run is as long as the executor answers."""
    p = tmp_path / "loop.golog"
    p.write_text(f'theory "{ROOT / "domains/robot/robot.bat"}";\nwhile true do sonar() done\n')
    return p


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="shrinks the pipe with F_SETPIPE_SZ")
def test_an_executor_that_stops_reading_is_an_error_not_a_hang(tmp_path: Path) -> None:
    # it answers without ever reading its input, whose pipe it shrinks to one page: dsctl's writes
    # fill it after some 50 actions, and a blocking write would wait for ever (issue 18, item 2)
    exe = script(tmp_path, "import fcntl, time\nfcntl.fcntl(0, getattr(fcntl, 'F_SETPIPE_SZ', 1031), 4096)\n"
                 "for i in range(100000):\n    print(json.dumps({'nature': [3]}), flush=True)\ntime.sleep(60)\n")  # fmt: skip
    out = tmp_path / "run.trace"
    cmd = [sys.executable, "-m", "dsctl", "--no-color", "run", str(loop_program(tmp_path)), "--online",
           "--executor", exe, "--timeout", "0.3", "--max-actions", "100000", "--trace-out", str(out)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=ENV)
    assert res.returncode == 1, res.stderr
    n = int(res.stdout.split("failed after ")[1].split()[0])
    assert 20 < n < 5000
    assert f"step {n} (sonar()): the executor did not read its input within 0.3 s" in res.stdout
    text = out.read_text()
    assert text.startswith(f"// an online run of {tmp_path / 'loop.golog'}: failed after {n} actions\n")
    ex = api.explain(str(out), api.load_program(str(tmp_path / "loop.golog")))
    assert ex.status == "incomplete" and len(ex.steps) == n


def test_the_trace_file_holds_the_actions_so_far_at_every_step(tmp_path: Path) -> None:
    # the executor reads the --trace-out file before it answers each action: it is always a whole
    # .trace of exactly the actions answered before (issue 18, item 4)
    out = tmp_path / "run.trace"
    seen = tmp_path / "seen.jsonl"
    exe = script(tmp_path, f"out, seen = {str(out)!r}, open({str(seen)!r}, 'w')\nfor line in sys.stdin:\n"
                 "    m = json.loads(line)\n    seen.write(json.dumps(open(out, encoding='utf-8').read()) + '\\n')\n"
                 "    seen.flush()\n    if 'end' in m: break\n"
                 "    print(json.dumps({'nature': [3 if m['action'] == 'sonar' else 0]}), flush=True)\n")  # fmt: skip
    code, text = online("domains/robot/robot.golog", "--online", "--executor", exe, "--max-actions", "7",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 1 and "limit after 7 actions" in text, text
    texts = [json.loads(x) for x in seen.read_text().splitlines()]
    assert len(texts) == 8  # 7 actions and the end
    prog = api.load_program("domains/robot/robot.golog")
    for i, t in enumerate(texts[:7]):
        assert t.startswith(f"// an online run of domains/robot/robot.golog: running, {i} action")
        snapshot = tmp_path / f"at-{i}.trace"
        snapshot.write_text(t)
        ex = api.explain(str(snapshot), prog)
        assert len(ex.steps) == i and ex.status in ("incomplete", "complete")
    final = out.read_text()
    assert final.startswith("// an online run of domains/robot/robot.golog: limit after 7 actions\n")
    assert len(api.explain(str(out), prog).steps) == 7
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []  # no temporary file left


def test_an_internal_error_keeps_the_trace(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # a bug in dsctl in the middle of a run (here: progression breaks at the third action) is exit
    # 70, and the trace of the two actions before it is final (issue 18, item 3)
    real = Engine.progress
    calls = []

    def progress(self: Engine, b: Any, a: Any) -> Any:
        calls.append(a)
        if len(calls) == 3:
            raise OverflowError("a bug")
        return real(self, b, a)

    monkeypatch.setattr(Engine, "progress", progress)
    out = tmp_path / "run.trace"
    code, text = online("domains/robot/robot.golog", "--online", "--executor", f"{SIM} --world Loc(3) --seed 1",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 70, text
    assert "internal error: OverflowError: a bug" in text
    kept = out.read_text()
    assert kept.startswith("// an online run of domains/robot/robot.golog: failed after 2 actions\n")
    assert "internal error of dsctl: OverflowError: a bug" in kept
    assert len(api.explain(str(out), api.load_program("domains/robot/robot.golog")).steps) == 2


@pytest.mark.parametrize(
    "sig, code, as_json",
    [
        (signal.SIGTERM, 143, False),
        (signal.SIGINT, 130, False),
        (signal.SIGHUP, 129, False),
        (signal.SIGTERM, 143, True),
    ],
)
def test_a_signal_mid_run_leaves_a_final_trace_of_the_actions_so_far(
    tmp_path: Path, sig: signal.Signals, code: int, as_json: bool
) -> None:
    # the executor answers at once, for ever; after 5 actions it says so by a file, and the test
    # stops dsctl wherever it happens to be (issue 18, item 4)
    ready = tmp_path / "ready"
    exe = script(tmp_path, f"for i, line in enumerate(sys.stdin):\n    if 'end' in json.loads(line): break\n"
                 f"    if i == 5: open({str(ready)!r}, 'w').close()\n"
                 "    print(json.dumps({'nature': [3]}), flush=True)\n")  # fmt: skip
    out = tmp_path / "run.trace"
    cmd = [sys.executable, "-m", "dsctl", "--no-color", "run", str(loop_program(tmp_path)), "--online",
           "--executor", exe, "--max-actions", "1000000", "--trace-out", str(out), *(["--json"] if as_json else [])]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        for _ in range(6000):  # waits for the executor (no timing is asserted)
            if ready.exists() or proc.poll() is not None:
                break
            time.sleep(0.01)
        assert ready.exists()
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    text = out.read_text()
    head = f"// an online run of {tmp_path / 'loop.golog'}: interrupted after "
    assert text.startswith(head), text[:300]
    n = int(text[len(head) :].split()[0])
    assert n >= 5
    assert f"interrupted by {'Ctrl-C (SIGINT)' if sig == signal.SIGINT else sig.name}" in text.splitlines()[1]
    ex = api.explain(str(out), api.load_program(str(tmp_path / "loop.golog")))
    assert ex.status == "incomplete" and len(ex.steps) == n
    if as_json:
        last = json.loads(stdout.splitlines()[-1])
        assert last["status"] == "interrupted" and last["steps"] == n and len(last["trace"]) == n
    else:
        assert f"interrupted after {n} actions" in stdout
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left


def test_the_simulator_answers_bad_messages_with_located_errors() -> None:
    lines = ['{"step": 0, "action": "move", "args": [1e400], "nature": ["y"]}', "junk",
             '{"action": "move", "args": [NaN]}', '{"action": "sonar", "args": []}', '{"end": "terminated"}']  # fmt: skip
    for cmd in (["-m", "dsctl", "simulate"], ["-m", "dsctl.sim"]):
        res = subprocess.run([sys.executable, *cmd, "domains/robot/robot.bat", "--world", "Loc(3)", "--seed", "1"],
                             input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60, env=ENV)  # fmt: skip
        assert "Traceback" not in res.stderr, res.stderr
        assert res.returncode == 1  # it refused a message
        answers = [json.loads(x) for x in res.stdout.splitlines()]
        assert answers[0] == {"error": "<stdin>:1: 1e400 is not a finite number"}
        assert answers[1]["error"].startswith("<stdin>:2: not JSON")
        assert answers[2] == {"error": "<stdin>:3: NaN is not a finite number"}
        assert answers[3] == {"nature": [3]} and len(answers) == 4


def test_the_trace_follows_a_link_and_never_replaces_dev_stdout(tmp_path: Path) -> None:
    # a link is followed: the file it names is replaced after every action and the link stays
    (tmp_path / "runs").mkdir()
    link = tmp_path / "latest.trace"
    link.symlink_to(tmp_path / "runs" / "run.trace")
    code, text = online(
        "domains/robot/robot.golog", "--online", "--executor", f"{SIM} --seed 1", "--trace-out", str(link)
    )
    assert code == 0, text
    assert link.is_symlink() and (tmp_path / "runs" / "run.trace").read_text().startswith("// an online run")
    # /dev/stdout is a link to whatever standard output is: written once, in place, never renamed over
    assert _replaceable(Path("/dev/stdout")) is None and _replaceable(Path("/proc/self/fd/1")) is None
    assert _replaceable(link) == (tmp_path / "runs" / "run.trace").resolve()
    res = subprocess.run([sys.executable, "-m", "dsctl", "run", "domains/robot/robot.golog", "--online", "--executor",
                          f"{SIM} --seed 1", "--trace-out", "/dev/stdout"], capture_output=True, text=True,
                         timeout=60, env=ENV)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert res.stdout.count("// an online run of domains/robot/robot.golog: terminated after 17 actions\n⟨") == 1


def test_what_holds_no_shell_and_no_raw_escape_codes(tmp_path: Path) -> None:
    # the command is split, not given to a shell: "; touch FILE" are two more arguments
    marker = tmp_path / "made-by-a-shell"
    exe = script(
        tmp_path,
        "line = sys.stdin.readline()\nprint(json.dumps({'error': '\\x1b[2J\\x1b]0;owned\\x07'}), flush=True)\n",
    )
    out = tmp_path / "run.trace"
    code, text = online("domains/robot/robot.golog", "--online", "--executor", f"{exe} ; touch {marker}",
                        "--trace-out", str(out))  # fmt: skip
    assert code == 1 and not marker.exists()
    # what the executor answers reaches neither the terminal nor the trace file as control codes
    assert "\x1b" not in text and "\x07" not in text and "\\x1b[2J" in text
    assert "\x1b" not in out.read_text() and "\\x1b[2J" in out.read_text()


def so_far(trace: Path) -> int:
    """How many actions a running online run's trace file holds (-1 before it is there)."""
    head = trace.read_text().split("\n", 1)[0] if trace.exists() else ""
    return int(head.split("running, ")[1].split()[0]) if "running, " in head else -1


def test_ctrl_c_on_a_terminal_reaches_dsctl_and_the_simulator_alike(tmp_path: Path) -> None:
    # Ctrl-C signals the whole foreground process group: dsctl and its executor (here the shipped
    # simulator) both get SIGINT; the trace is final all the same and neither prints a traceback
    out = tmp_path / "run.trace"
    cmd = [sys.executable, "-m", "dsctl", "--no-color", "run", str(loop_program(tmp_path)), "--online", "--executor",
           f"{sys.executable} -m dsctl simulate {ROOT / 'domains/robot/robot.bat'} --world Loc(3) --seed 1",
           "--max-actions", "1000000", "--trace-out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            start_new_session=True)  # fmt: skip
    try:
        for _ in range(6000):  # until the trace file shows three actions (no timing is asserted)
            if so_far(out) >= 3 or proc.poll() is not None:
                break
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    text = out.read_text()
    head = f"// an online run of {tmp_path / 'loop.golog'}: interrupted after "
    assert text.startswith(head), text[:300]
    n = int(text[len(head) :].split()[0])
    assert n >= 3 and f"interrupted after {n} actions" in stdout
    assert len(api.explain(str(out), api.load_program(str(tmp_path / "loop.golog"))).steps) == n
