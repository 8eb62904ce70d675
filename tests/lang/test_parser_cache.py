"""Built parsers are loaded only from a private cache of the user's, never from the shared temporary folder."""

from __future__ import annotations

import os
import pickle
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT


class _Plant:
    """A pickle that, when loaded, writes a marker file: proof that foreign code ran."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self) -> tuple[object, ...]:
        return (os.system, (f"touch {self.marker}",))


def _env(tmp: Path, cache: Path | str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("XDG_CACHE_HOME",)}
    env.update(TMPDIR=str(tmp), TEMP=str(tmp), TMP=str(tmp), DSCTL_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    return env


def _dsctl(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dsctl", "--no-color", *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def _lark_temp_caches(tmp: Path, env: dict[str, str]) -> list[Path]:
    """Make lark write its own temp-folder caches for dsctl's grammars, as lark's cache=True does."""
    script = (
        "from lark import Lark\n"
        "import dsctl.lang.parse.grammar as P\n"
        "for kind in P.START:\n"
        "    texts = P.grammar_texts(kind)\n"
        "    Lark(texts[kind], source_path=f'{kind}.lark', import_paths=[P.GrammarFiles(texts)],\n"
        "         cache=True, **P.parser_options(kind))\n"
    )
    subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env, check=True, timeout=120)
    return sorted(p for p in tmp.iterdir() if p.name.startswith(".lark_cache"))


def test_a_parser_planted_in_the_temp_folder_is_never_loaded(tmp_path: Path) -> None:
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    marker = tmp_path / "foreign-code-ran"
    env = _env(tmp, tmp_path / "cache")
    planted = _lark_temp_caches(tmp, env)
    assert len(planted) == 4  # one per language: the names another user could predict
    for p in planted:  # lark checks the first line (a hash of the grammar), then unpickles the rest
        first_line = p.read_bytes().split(b"\n", 1)[0]
        p.write_bytes(first_line + b"\n" + pickle.dumps(_Plant(marker)))
    res = _dsctl(env, "check", "domains/robot/goto.map", "domains/robot/z_l.trace")
    assert res.returncode == 0, res.stdout + res.stderr
    assert not marker.exists()


def test_the_private_cache_is_made_0700_and_used(tmp_path: Path) -> None:
    cache = tmp_path / "cache" / "dsctl"
    env = _env(tmp_path, cache)
    assert _dsctl(env, "check", "domains/robot/robot.golog").returncode == 0
    assert stat.S_IMODE(cache.stat().st_mode) == 0o700
    files = sorted(p.name for p in cache.iterdir())
    assert [f.split("-")[0] for f in files] == ["bat", "golog"]
    before = {p: p.stat().st_mtime_ns for p in cache.iterdir()}
    assert _dsctl(env, "check", "domains/robot/robot.golog").returncode == 0
    assert {p: p.stat().st_mtime_ns for p in cache.iterdir()} == before  # loaded, not rewritten


@pytest.mark.parametrize("how", ["group-writable folder", "group-writable file", "file is a link"])
def test_a_cache_others_could_write_is_ignored(tmp_path: Path, how: str) -> None:
    cache = tmp_path / "dsctl"
    env = _env(tmp_path, cache)
    assert _dsctl(env, "check", "domains/robot/robot.bat").returncode == 0
    (built,) = cache.iterdir()
    marker = tmp_path / "foreign-code-ran"
    evil = pickle.dumps(_Plant(marker))
    if how == "group-writable folder":
        built.write_bytes(evil)
        cache.chmod(0o770)
    elif how == "group-writable file":
        built.write_bytes(evil)
        built.chmod(0o660)
    else:
        elsewhere = tmp_path / "elsewhere.parser"
        elsewhere.write_bytes(evil)
        built.unlink()
        built.symlink_to(elsewhere)
    res = _dsctl(env, "check", "domains/robot/robot.bat")
    assert res.returncode == 0, res.stdout + res.stderr
    assert not marker.exists()


def test_caching_can_be_switched_off(tmp_path: Path) -> None:
    env = _env(tmp_path, "off")
    env["HOME"] = str(tmp_path / "home")
    assert _dsctl(env, "check", "domains/robot/robot.bat").returncode == 0
    assert not (tmp_path / "home").exists()


def test_the_key_sees_every_grammar_that_goes_in() -> None:
    """A parser is keyed on the language's grammar and on each one it imports: a change to any of
    them (or to which file a text is) is a different parser, never a stale one loaded."""
    from dsctl.lang.parse.grammar import grammar_texts, parser_options
    from dsctl.lang.parsercache import cache_key

    texts = grammar_texts("golog")
    assert sorted(texts) == ["common", "golog", "program"]
    options = parser_options("golog")
    key = cache_key(texts, options)
    assert cache_key(dict(texts), options) == key
    for name in texts:
        changed = {**texts, name: texts[name] + "\n// changed\n"}
        assert cache_key(changed, options) != key, name
    swapped = {**texts, "common": texts["program"], "program": texts["common"]}
    assert cache_key(swapped, options) != key
    assert cache_key({**texts, "extra": ""}, options) != key
