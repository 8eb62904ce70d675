"""The ``dsctl`` command: the command line of dsctl/cli/, entered so that Ctrl-C at any moment, even while
Python is still importing dsctl and its libraries, ends with "interrupted" and exit status 130
(128 + SIGINT), never a traceback. Only the standard library is imported before the guard."""

from __future__ import annotations

import sys


def interrupted() -> None:
    try:
        sys.stderr.write("interrupted\n")
        sys.stderr.flush()
    except (OSError, ValueError):  # stderr closed: the exit status still says it
        pass
    raise SystemExit(130)


def reader_gone() -> None:
    """Standard output was a pipe whose reader has closed it (``dsctl ... | head``): stop quietly,
    with the status a process killed by SIGPIPE has (128 + 13), and no traceback at exit."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    raise SystemExit(141)


def main() -> None:
    import gc

    # Importing dsctl and its libraries and reading the input make many long-lived objects and
    # little cyclic garbage: collecting the young generation every 20,000 allocations instead of
    # every 700 saves 1.5-3% of a small command's instructions (explain, verify-mapping, run
    # --enumerate on the paper's robot), and keeps memory bounded all the same.
    gc.set_threshold(20_000, 10, 10)
    try:
        import click

        from .cli import main as command_line

        try:
            rv = command_line.main(standalone_mode=False)
        except click.exceptions.Abort:  # click's name for a KeyboardInterrupt outside a command
            interrupted()
        except click.ClickException as exc:
            exc.show()
            raise SystemExit(exc.exit_code) from None
        raise SystemExit(rv if isinstance(rv, int) else 0)
    except KeyboardInterrupt:
        interrupted()
    except BrokenPipeError:
        reader_gone()


if __name__ == "__main__":  # pragma: no cover
    main()
