"""The one way dsctl writes a file: checked before any work starts, never over an input, never over an
existing file without ``--force``, and always whole (a temporary file beside the target, then a rename),
so that a reader, a crash or a Ctrl-C never sees half a file.

A target that exists and is not a regular file (a terminal, a pipe, ``/dev/null``), or any name in /dev
or /proc (``/dev/stdout``), is written to in place: it cannot be replaced, and replacing it would not be
what the user asked for. A symbolic link is followed, so the link stays and its file is replaced.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from ..diagnostics import InputError, error


def _same_file(a: Path, b: str | os.PathLike[str]) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def check_target(path: Path, inputs: Iterable[str | os.PathLike[str]], force: bool) -> None:
    """Refuse, before any work is done (E007, exit 2): an output that is one of the command's inputs
    (even with ``--force``), a folder, one in a folder that does not exist or cannot be written, and an
    existing regular file without ``--force``."""
    if str(path) == "-":
        raise InputError(
            error(
                "E007",
                "cannot write -: name a file",
                hint="a file named - by its full path, the terminal as /dev/stdout",
            )
        )
    for p in inputs:
        if _same_file(path, p):
            raise InputError(error("E007", f"will not write over {path}: it is an input file"))
    if path.is_dir():
        raise InputError(error("E007", f"cannot write {path}: it is a folder"))
    if in_place(path):
        if os.path.exists(path) and not os.access(path, os.W_OK):
            raise InputError(error("E007", f"cannot write {path}: permission denied"))
        if not os.path.exists(path):
            raise InputError(error("E007", f"cannot write {path}: there is no such device"))
        return
    folder = Path(os.path.realpath(path)).parent  # where the file a link leads to is replaced
    if not folder.is_dir():
        raise InputError(error("E007", f"cannot write {path}: there is no folder {path.parent}"))
    if path.is_file() and not force:
        raise InputError(
            error("E007", f"will not write over {path}: the file exists", hint="add --force to overwrite it")
        )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(error("E007", f"cannot write {path}: the folder {folder} is not writable"))


def check_targets(targets: Iterable[tuple[str, Path | None]], inputs: Iterable[str | os.PathLike[str]],
                  force: bool) -> None:  # fmt: skip
    """``check_target`` for each (option, path) a command writes (None: not asked for), and refuse two
    options that name the same file (one would silently replace the other)."""
    inputs = list(inputs)
    seen: list[tuple[str, Path]] = []
    for option, path in targets:
        if path is None:
            continue
        check_target(path, inputs, force)
        if not (path.exists() and not path.is_file()):  # /dev/null twice is harmless
            for other, p in seen:
                if _same_file(path, p):
                    raise InputError(error("E007", f"{other} and {option} both name {path}: give each its own file"))
        seen.append((option, path))


def in_place(path: Path) -> bool:
    """Whether ``path`` must be written where it is rather than replaced: a device, a pipe, a terminal,
    and any name in /dev or /proc (``/dev/stdout`` is a link to whatever standard output is, perhaps a
    file the shell opened, and must stay one)."""
    real = os.path.realpath(path)
    for name in (os.path.abspath(path), real):
        if any(name == d or name.startswith(d + "/") for d in ("/dev", "/proc")):
            return True
    return os.path.exists(real) and not os.path.isfile(real)


@contextmanager
def open_atomic(path: Path) -> Iterator[TextIO]:
    """A text file to write ``path`` through, incrementally: a temporary file in the same folder,
    flushed to disk and renamed over the target when the block ends without an exception, removed
    (leaving the target untouched) when it raises. A symbolic link is followed: the file it leads to is
    replaced and the link stays. A target that must be written in place (:func:`in_place`) is appended
    to: it cannot be replaced, and a file the shell opened for it is already empty."""
    if in_place(path):
        with open(path, "a", encoding="utf-8") as f:
            yield f
        return
    path = Path(os.path.realpath(path))  # the file a link leads to, never the link itself
    folder = path.parent if str(path.parent) else Path(".")
    tmp = ""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        if path.is_file():  # keep the mode of the file it replaces
            os.chmod(tmp, path.stat().st_mode & 0o7777)
        else:
            os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole (``open_atomic``). Raises OSError; the target is untouched
    when it does."""
    with open_atomic(path) as f:
        f.write(text)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
