"""The command line (exit codes and the shared machinery in app.py, one module per command).

Importing this package registers every command on the group ``main``.
"""

from __future__ import annotations

from . import abstract, check, explain, export, monitor, optimize, property, run, simulate, verify  # noqa: F401  (register the commands)
from .app import (
    CONTEXT,
    DEFAULT_EPSILON,
    EXIT_INTERNAL,
    EXIT_NO,
    EXIT_OK,
    EXIT_USAGE,
    State,
    _load_program,
    guarded,
    json_error,
    main,
)

__all__ = [
    "CONTEXT",
    "DEFAULT_EPSILON",
    "EXIT_INTERNAL",
    "EXIT_NO",
    "EXIT_OK",
    "EXIT_USAGE",
    "State",
    "_load_program",
    "entry",
    "guarded",
    "json_error",
    "main",
]


def entry() -> None:  # pragma: no cover
    from ..start import main as start

    start()
