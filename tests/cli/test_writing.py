"""Every file dsctl writes (-o, --html, --csv, --trace-out) goes one way: never over an input of the
command (not even with --force), never over an existing file without --force, never two options to
one file, checked before any work starts, and written whole (a temporary file, then a rename)."""

from __future__ import annotations

import errno
import os
import shutil
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from dsctl.cli import main
from dsctl.diagnostics import InputError
from dsctl.output import writing

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def robot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A copy of domains/robot to write beside, as the working folder."""
    d = tmp_path / "robot"
    shutil.copytree(ROOT / "domains" / "robot", d)
    monkeypatch.chdir(d)
    return d


def dsctl(*args: str) -> tuple[int, str]:
    res = CliRunner().invoke(main, ["--no-color", "--width", "200", *args], catch_exceptions=False)
    return res.exit_code, res.output


def marker_executor(folder: Path) -> tuple[str, Path]:
    """An executor that leaves a file behind when it is started (and then performs nothing)."""
    marker = folder / "executor-started"
    script = folder / "exe.py"
    script.write_text(f"open({str(marker)!r}, 'w').close()\n")
    return f"{sys.executable} {script}", marker


# ---------------------------------------------------------------- the findings of issue 18, item 1


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize(
    "args, target",
    [
        (["run", "robot.golog", "--seed", "1", "--html", "robot.bat"], "robot.bat"),
        (["run", "robot.golog", "--seed", "1", "--csv", "robot.golog"], "robot.golog"),
        (["explain", "trace", "z_l.trace", "--program", "robot.golog", "--csv", "z_l.trace"], "z_l.trace"),
        (["explain", "trace", "z_l.trace", "--program", "goto.golog", "--html", "robot.bat"], "robot.bat"),
        (["verify-mapping", "goto.map", "--html", "goto.map"], "goto.map"),
        (["verify-mapping", "goto.map", "--html", "goto.bat"], "goto.bat"),
        (["export", "goto.golog", "--format", "dot", "-o", "robot.bat"], "robot.bat"),
        (["optimize", "goto.golog", "-o", "goto.map"], "goto.map"),
        (["optimize", "robot.golog", "-o", "robot.golog"], "robot.golog"),
    ],
)
def test_an_input_is_never_written_over(robot: Path, args: list[str], target: str, force: bool) -> None:
    before = (robot / target).read_bytes()
    code, out = dsctl(*args, *(["--force"] if force else []))
    assert code == 2, out
    assert f"will not write over {target}: it is an input file" in out and "E007" in out
    assert (robot / target).read_bytes() == before
    assert sorted(p.name for p in robot.iterdir()) == sorted(p.name for p in (ROOT / "domains/robot").iterdir())


def test_an_existing_file_that_is_not_an_input_is_kept_without_force(robot: Path) -> None:
    # the issue's `--csv z_l.trace` on a run: not an input of run, but a file that exists
    before = (robot / "z_l.trace").read_bytes()
    code, out = dsctl("run", "robot.golog", "--seed", "1", "--csv", "z_l.trace")
    assert code == 2 and "will not write over z_l.trace: the file exists" in out and "--force" in out
    assert (robot / "z_l.trace").read_bytes() == before


def test_online_trace_out_over_an_input_is_refused_before_the_executor_starts(robot: Path) -> None:
    exe, marker = marker_executor(robot.parent)
    for force in ([], ["--force"]):  # robot.bat: the low-level theory goto.golog's mapping names
        before = (robot / "robot.bat").read_bytes()
        code, out = dsctl("run", "goto.golog", "--online", "--executor", exe, "--trace-out", "robot.bat", *force)
        assert code == 2 and "will not write over robot.bat: it is an input file" in out
        assert (robot / "robot.bat").read_bytes() == before
        assert not marker.exists()


def test_an_unwritable_target_is_refused_before_the_run_starts(robot: Path) -> None:
    exe, marker = marker_executor(robot.parent)
    code, out = dsctl("run", "goto.golog", "--online", "--executor", exe, "--trace-out", "no/such/run.trace")
    assert code == 2 and "cannot write no/such/run.trace: there is no folder no/such" in out
    assert not marker.exists()
    (robot / "old.trace").write_text("keep")
    code, out = dsctl("run", "goto.golog", "--online", "--executor", exe, "--trace-out", "old.trace")
    assert code == 2 and "the file exists" in out and not marker.exists()
    assert (robot / "old.trace").read_text() == "keep"


def test_the_check_comes_before_the_work(robot: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import dsctl.analysis.chain as chain
    import dsctl.analysis.explain as explain
    import dsctl.analysis.sampling as sampling
    import dsctl.analysis.verify as verify

    def work(*a: object, **k: object) -> None:
        raise AssertionError("the work started before the output was checked")

    monkeypatch.setattr(chain, "explore", work)
    monkeypatch.setattr(sampling, "sample_run", work)
    monkeypatch.setattr(sampling, "sample_many", work)
    monkeypatch.setattr(explain, "explain_trace", work)
    monkeypatch.setattr(verify, "verify_mapping", work)
    for args in (
        ["run", "robot.golog", "--enumerate", "--html", "no/a.html"],
        ["run", "robot.golog", "--seed", "1", "--csv", "no/a.csv"],
        ["run", "robot.golog", "--samples", "5", "--html", "no/a.html"],
        ["explain", "trace", "z_l.trace", "--program", "robot.golog", "--html", "no/a.html"],
        ["verify-mapping", "goto.map", "--html", "no/a.html"],
        ["export", "robot.golog", "--format", "prism", "-o", "no/a.prism"],
        ["export", "robot.golog", "--format", "drn", "--stream", "-o", "no/a.drn"],
        ["optimize", "robot.golog", "-o", "no/a.golog"],
    ):
        code, out = dsctl(*args)
        assert code == 2 and "there is no folder no" in out, (args, out)


def test_one_file_for_two_outputs_is_refused(robot: Path) -> None:
    code, out = dsctl("run", "robot.golog", "--seed", "1", "--html", "a", "--csv", "a")
    assert code == 2 and "--html and --csv both name a" in out
    assert not (robot / "a").exists()
    code, out = dsctl("explain", "trace", "z_l.trace", "--program", "robot.golog", "--html", "a", "--csv", "../robot/a")
    assert code == 2 and "--html and --csv both name ../robot/a" in out
    assert not (robot / "a").exists()


# ---------------------------------------------------------------- --force, /dev/null and -


@pytest.mark.parametrize(
    "args, expect",
    [
        (["run", "robot.golog", "--seed", "1", "--html"], "<!DOCTYPE html>"),
        (["run", "robot.golog", "--seed", "1", "--csv"], "actions,action,hl_action,world,belief,actual"),
        (["run", "robot.golog", "--enumerate", "--html"], "<!DOCTYPE html>"),
        (["explain", "trace", "z_l.trace", "--program", "robot.golog", "--csv"], "actions,action"),
        (["verify-mapping", "goto.map", "--html"], "<!DOCTYPE html>"),
        (["export", "robot.golog", "--format", "dot", "-o"], "// dsctl export"),
        (["export", "robot.golog", "--format", "drn", "--stream", "-o"], "// dsctl export"),
    ],
)
def test_an_existing_file_is_replaced_only_with_force(robot: Path, args: list[str], expect: str) -> None:
    out_file = robot / "out.txt"
    out_file.write_text("keep")
    out_file.chmod(0o640)
    code, out = dsctl(*args, "out.txt")
    assert code == 2 and "will not write over out.txt: the file exists" in out and "add --force" in out
    assert out_file.read_text() == "keep"
    code, out = dsctl(*args, "out.txt", "--force")
    assert code == 0, out
    assert out_file.read_text().lstrip().startswith(expect) and "to out.txt" in out
    assert out_file.stat().st_mode & 0o777 == 0o640  # the mode of the file it replaced
    assert not [p for p in robot.iterdir() if p.name.endswith(".tmp")]


def test_online_trace_out_replaced_with_force(robot: Path) -> None:
    (robot / "run.trace").write_text("keep")
    sim = f"{sys.executable} -m dsctl.sim robot.bat --seed 3"
    code, out = dsctl("run", "goto.golog", "--online", "--executor", sim, "--trace-out", "run.trace", "--force")
    assert code == 0, out
    assert (robot / "run.trace").read_text() != "keep"
    code, out = dsctl("explain", "trace", "run.trace", "--program", "goto.golog")
    assert code == 0 and "complete" in out


def test_devices_are_written_in_place(robot: Path) -> None:
    if not Path("/dev/null").exists():
        pytest.skip("no /dev/null")
    code, out = dsctl("run", "robot.golog", "--seed", "1", "--html", "/dev/null", "--csv", "/dev/null")
    assert code == 0 and "wrote HTML report to /dev/null" in out
    assert Path("/dev/null").exists() and not Path("/dev/null").is_file()
    code, out = dsctl("export", "robot.golog", "--format", "drn", "--stream", "-o", "/dev/null")
    assert code == 0, out


def test_dash(robot: Path) -> None:
    code, out = dsctl("run", "robot.golog", "--seed", "1", "--html", "-")
    assert code == 2 and "cannot write -" in out and "full path" in out
    assert not (robot / "-").exists()
    code, out = dsctl("export", "robot.golog", "--format", "dot", "-o", "-")  # -o -: standard output
    assert code == 0 and out.startswith("// dsctl export") and not (robot / "-").exists()
    code, out = dsctl("run", "robot.golog", "--seed", "1", "--html", str(robot / "-"))  # a file named -
    assert code == 0 and (robot / "-").read_text().startswith("<!DOCTYPE html>")


# ---------------------------------------------------------------- atomic: a failed write keeps the old file


def test_a_write_that_fails_midway_leaves_the_old_file(robot: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(writing.os, "fsync", full)  # after the text is written, before the rename
    for args in (
        ["run", "robot.golog", "--seed", "1", "--html", "old.txt"],
        ["run", "robot.golog", "--seed", "1", "--csv", "old.txt"],
        ["verify-mapping", "goto.map", "--html", "old.txt"],
        ["export", "robot.golog", "--format", "prism", "-o", "old.txt"],
    ):
        (robot / "old.txt").write_text("the old file")
        code, out = dsctl(*args, "--force")
        assert code == 2 and "cannot write old.txt: No space left on device" in out, (args, out)
        assert (robot / "old.txt").read_text() == "the old file"
        assert not [p for p in robot.iterdir() if p.name.endswith(".tmp")]


def test_a_streamed_export_that_fails_midway_leaves_the_old_file(robot: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import dsctl.output.stream as stream

    def half(engine: object, f: object, **k: object) -> None:
        f.write("drn, half of it\n")  # type: ignore[attr-defined]
        raise OSError(errno.EIO, os.strerror(errno.EIO))

    monkeypatch.setattr(stream, "stream_drn", half)
    (robot / "old.drn").write_text("the old model")
    code, out = dsctl("export", "robot.golog", "--format", "drn", "--stream", "-o", "old.drn", "--force")
    assert code == 2 and "cannot write old.drn" in out
    assert (robot / "old.drn").read_text() == "the old model"
    assert not [p for p in robot.iterdir() if p.name.endswith(".tmp")]


def test_open_atomic_is_all_or_nothing(tmp_path: Path) -> None:
    target = tmp_path / "t.txt"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with writing.open_atomic(target) as f:
            f.write("new, half")
            raise KeyboardInterrupt
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]
    with writing.open_atomic(target) as f:
        f.write("new")
        assert target.read_text() == "old"  # nobody sees it before it is whole
    assert target.read_text() == "new" and list(tmp_path.iterdir()) == [target]


def test_check_targets(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    writing.check_targets([("--html", a), ("--csv", b), ("--x", None)], [], False)
    with pytest.raises(InputError, match="--html and --csv both name"):
        writing.check_targets([("--html", a), ("--csv", tmp_path / "." / "a")], [], False)
    b.write_text("")
    os.link(b, tmp_path / "hard")  # the same file under another name: still an input
    with pytest.raises(InputError, match="it is an input file"):
        writing.check_targets([("-o", tmp_path / "hard")], [str(b)], True)
    (tmp_path / "link").symlink_to(b)
    with pytest.raises(InputError, match="it is an input file"):
        writing.check_targets([("-o", tmp_path / "link")], [str(b)], True)
    writing.check_targets([("-o", tmp_path / "hard")], [], True)


def test_a_link_is_followed_and_stays_a_link(tmp_path: Path) -> None:
    """Replacing an output reached through a symbolic link replaces the file it leads to: the link
    itself (say /dev/stdout, or a user's link into another folder) is never turned into a file."""
    from dsctl.output.writing import write_atomic

    real = tmp_path / "real.txt"
    real.write_text("old", encoding="utf-8")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_atomic(link, "new")
    assert link.is_symlink() and real.read_text(encoding="utf-8") == "new"


def test_dev_stdout_is_written_in_place_and_stays_a_link(tmp_path: Path) -> None:
    """``--html /dev/stdout > page.html``: the page reaches the file the shell opened (no --force
    needed, it is not replaced), and /dev/stdout stays the link it is."""
    import subprocess
    import sys

    out = tmp_path / "page.html"
    with open(out, "w", encoding="utf-8") as f:
        res = subprocess.run(
            [
                sys.executable,
                "-m",
                "dsctl",
                "run",
                str(ROOT / "domains/robot/robot.golog"),
                "--seed",
                "1",
                "--html",
                "/dev/stdout",
            ],
            stdout=f,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
        )
    assert res.returncode == 0, res.stderr
    assert "</html>" in out.read_text(encoding="utf-8")
    assert os.path.islink("/dev/stdout")
