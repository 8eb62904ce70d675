"""CHANGELOG.md records every change to the command-line interface: an option added or removed, or a
default changed, since the interface recorded in tests/golden/interface-0.1.0.txt (dsctl 0.1.0) is named,
with its command, on a line of CHANGELOG.md. So a renamed option or a new default cannot slip out
unannounced."""

from __future__ import annotations

import click

from dsctl.cli import main
from tests.conftest import GOLDEN, ROOT

BASELINE = GOLDEN / "interface-0.1.0.txt"


def interface() -> dict[tuple[str, str], str]:
    """(command, option names) -> the option's default, for every option and argument of every command."""
    out: dict[tuple[str, str], str] = {}

    def walk(cmd: click.Command, path: list[str]) -> None:
        where = " ".join(path) or "dsctl"
        for p in cmd.params:
            if isinstance(p, click.Option):
                default = p.default
                if callable(default) or type(default).__name__ == "Sentinel":
                    default = None  # computed when needed, or a flag left unset
                out[(where, "/".join(p.opts + p.secondary_opts))] = repr(default)
            else:
                out[(where, f"<{p.name}>")] = "argument"
        for name, sub in sorted(getattr(cmd, "commands", {}).items()):
            walk(sub, [*path, name])

    walk(main, [])
    return out


def read_baseline() -> dict[tuple[str, str], str]:
    rows = [line.split("\t") for line in BASELINE.read_text(encoding="utf-8").splitlines() if line.strip()]
    return {(command, option): default for command, option, default in rows}


def test_every_interface_change_is_in_the_changelog() -> None:
    before, now = read_baseline(), interface()
    assert len(before) > 50
    changed = {k for k in before.keys() | now.keys() if before.get(k) != now.get(k)}
    lines = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8").splitlines()
    missing = []
    for command, option in sorted(changed):
        names = [n for n in option.split("/") if n.startswith("-") or n.startswith("<")]
        cmd = command.split(" ")[-1]
        if not any(
            cmd in line and any(f"`{n}`" in line or f"{n} " in line or f"{n}`" in line for n in names) for line in lines
        ):
            was, is_ = before.get((command, option), "(none)"), now.get((command, option), "(removed)")
            missing.append(f"{command} {option}: {was} -> {is_}")
    assert not missing, (
        "interface changes CHANGELOG.md does not record (name the command and the option on one line):\n"
        + "\n".join(missing)
    )


def test_the_baseline_is_the_format_the_test_reads() -> None:
    for line in BASELINE.read_text(encoding="utf-8").splitlines():
        assert len(line.split("\t")) == 3, line
