"""What a path names, said plainly: a folder, a link that loops or leads nowhere, a file that is not
dsctl source at all, the wrong kind of file for a command (with what to do instead)."""

from __future__ import annotations

import errno
import hashlib
import os
from pathlib import Path

from ..diagnostics import Diagnostic, InputError, error
from .parse import kind_of

KIND_NAME = {"bat": "theory", "golog": "program", "map": "mapping", "trace": "trace"}
WHAT = {"bat": "a theory", "golog": "a program", "map": "a mapping", "trace": "a trace"}


def not_a_file(target: Path) -> str | None:
    """Why ``target`` cannot be read as a file, said plainly: a folder, a symbolic link that loops
    or leads nowhere; None otherwise (also when it does not exist: that has its own message)."""
    if "\0" in str(target):
        return "cannot be a file name: it holds a NUL character (\\0)"
    try:
        os.stat(target)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a symbolic link that leads back to itself (a loop)"
        if os.path.islink(target):
            return "is a symbolic link to a file that does not exist"
        return None
    if target.is_dir():
        return "is a folder, not a file"
    return None


def foreign(diagnostics: list[Diagnostic], text: str) -> bool:
    """A file whose diagnostics show it fails to parse already in its first statement: not dsctl source."""
    first = next((e for e in diagnostics if e.is_error and e.span is not None), None)
    if first is None or first.span is None or first.code == "E107":
        return False
    return first.span.start < first_statement_end(text)


def first_statement_end(text: str) -> int:
    """Where the first ';' outside comments and strings is (the end of the text if none)."""
    i, n = 0, len(text)
    while i < n:
        if text.startswith("//", i) or text[i] == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif text[i] == '"':
            j = text.find('"', i + 1)
            i = n if j < 0 else j + 1
        elif text[i] == ";":
            return i
        else:
            i += 1
    return n


def names_a_file(source: str) -> bool:
    """Text that is meant as a file name rather than an inline trace: it names a folder or a
    symbolic link, ends in .trace or .json, or has a '/' and no parenthesis (an inline trace of
    actions with arguments always has one)."""
    s = source.strip()
    if not s or "\n" in s:
        return False
    try:
        if Path(s).is_dir() or Path(s).is_symlink():
            return True
    except OSError:
        return False
    if s.endswith((".trace", ".json")):
        return True
    return "/" in s and "(" not in s and not s.startswith(("[", "<", "⟨"))


def stamp(path: str) -> bytes | None:
    """A digest of the file's bytes as they are now; None when it cannot be read."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).digest()
    except OSError:
        return None


def expect_kind(path: str | Path, kind: str) -> None:
    """A usage error, saying what to do instead, when a command is given the wrong kind of file."""
    got = kind_of(path)
    if got is None or got == kind:
        return
    plain = not_a_file(Path(path))
    if plain is not None:  # a folder or a broken link: that is what is wrong, whatever its name says
        raise InputError(error("E002", f"{path} {plain}"))
    hint = None
    if kind == "golog" and got == "bat":
        progs = _programs_naming(Path(path))
        hint = "for example: dsctl run " + progs[0] if progs else 'a program names its theory:  theory "…";'
        raise InputError(error("E006", f"{path} is a theory, not a program: run a program that names it", hint=hint))
    elif kind == "golog" and got == "map":
        hint = "run the high-level program with --map " + str(path)
    elif kind == "golog" and got == "trace":
        hint = f"explain it: dsctl explain trace {path} --program PROGRAM"
    raise InputError(
        error("E006", f"{path} is {WHAT.get(got, got)}, not {WHAT.get(kind, kind)}: {_verb(kind)}", hint=hint)
    )


def _verb(kind: str) -> str:
    return {"golog": "this command runs a program", "map": "this command needs a mapping"}.get(
        kind, f"this command needs {WHAT.get(kind, kind)}"
    )


def _programs_naming(theory: Path, limit: int = 3) -> list[str]:
    """The programs next to a theory that name it (by the text of their theory line)."""
    out = []
    try:
        for p in sorted(theory.parent.glob("*.golog")):
            try:
                head = p.read_text(encoding="utf-8", errors="replace")[:4000]
            except OSError:
                continue
            if f'"{theory.name}"' in head:
                out.append(str(p))
            if len(out) >= limit:
                break
    except OSError:
        return []
    return out
