"""A cache of built parsers that only the user can write.

Building the four LALR parsers from the grammars takes about 50 ms each; loading a built one takes a
few. Lark's own ``cache=True`` keeps the built parser in the shared temporary folder under a name
anyone can predict, and unpickles whatever it finds there: a local user who plants that file runs
code as the next user of dsctl. So dsctl keeps its own cache, in the user's cache folder
(``$XDG_CACHE_HOME/dsctl`` or ``~/.cache/dsctl``, or ``$DSCTL_CACHE_DIR``), and loads a file only
when the folder and the file belong to the user, are not links, and no one else can write them.
Files are written to a fresh temporary name in that folder and renamed into place, so a reader
never sees half a file. ``DSCTL_CACHE_DIR=off`` (or any failure to make a safe folder) builds the
parsers every time.
"""

from __future__ import annotations

import hashlib
import os
import stat
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path

import lark
from lark import Lark

# Bump when the way dsctl builds parsers changes in a way the key below does not see.
_FORMAT = "2"


def cache_dir() -> Path | None:
    """The folder for built parsers, or None when caching is off or this platform has no owners."""
    if not hasattr(os, "getuid"):
        return None
    explicit = os.environ.get("DSCTL_CACHE_DIR")
    if explicit is not None:
        if explicit.strip().lower() in ("", "off", "0", "none"):
            return None
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME")
    root = Path(base) if base and os.path.isabs(base) else Path.home() / ".cache"
    return root / "dsctl"


def _private(st: os.stat_result, *, folder: bool) -> bool:
    """Owned by this user, of the expected type, and writable by no one else."""
    kind_ok = stat.S_ISDIR(st.st_mode) if folder else stat.S_ISREG(st.st_mode)
    return kind_ok and st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def _safe_folder(d: Path) -> bool:
    """Make ``d`` (0700) if it is missing; True when it is a private folder of this user's."""
    try:
        d.parent.mkdir(parents=True, exist_ok=True)
        try:
            d.mkdir(mode=0o700)
        except FileExistsError:
            pass
        return _private(os.lstat(d), folder=True)
    except OSError:
        return False


def cache_key(grammars: Mapping[str, str], options: Mapping[str, object]) -> str:
    """A name that changes with the text of every grammar that goes into the parser (the language's
    own and each one it imports, with their names), the options, lark's version and dsctl's format."""
    h = hashlib.sha256()
    parts = [_FORMAT, lark.__version__, repr(sorted(options.items()))]
    for name in sorted(grammars):
        parts += [name, grammars[name]]
    for part in parts:
        data = part.encode("utf-8")
        h.update(len(data).to_bytes(8, "big"))  # length-prefixed: no two lists of texts hash alike
        h.update(data)
    return h.hexdigest()[:32]


def _load(path: Path) -> Lark | None:
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    with os.fdopen(fd, "rb") as f:
        if not _private(os.fstat(f.fileno()), folder=False):
            return None
        try:
            return Lark.load(f)
        except Exception:  # a stale or damaged file of our own: rebuild it
            return None


def _store(parser: Lark, d: Path, name: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=d, prefix=".tmp-", suffix=".parser")
    try:
        with os.fdopen(fd, "wb") as f:
            parser.save(f)
        os.replace(tmp, d / name)
    except Exception:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def cached_parser(
    name: str, grammars: Mapping[str, str], options: Mapping[str, object], build: Callable[[], Lark]
) -> Lark:
    """The parser built from ``grammars`` (every text that goes in, by name): loaded from the private
    cache when a safe copy is there, else built (and stored)."""
    d = cache_dir()
    if d is None or not _safe_folder(d):
        return build()
    file = f"{name}-{cache_key(grammars, options)}.parser"
    loaded = _load(d / file)
    if loaded is not None:
        return loaded
    parser = build()
    _store(parser, d, file)
    return parser
