"""The command line: load files, run the stages, render, and turn outcomes into exit codes.

Exit status, one for each class of outcome (docs/cli.md):
  0  success: the answer is yes (checked without errors, a mapping that is an abstraction, a trace
     that is a run or the beginning of one, a run that terminated)
  1  the answer is no, or the input is wrong (errors in a file or a trace, an impossible trace, a
     mapping that is not an abstraction, an --online run that got stuck or whose executor failed)
  2  usage: the command line is wrong (options, a file that does not exist or cannot be read)
  70 an internal error: a bug in dsctl
With --json every error is a JSON object on standard output. ``--debug`` shows Python tracebacks;
otherwise there are none.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import click

from .. import __version__
from ..diagnostics import DsctlError, InputError, ModelError, error
from ..sources import SourceMap

if TYPE_CHECKING:
    from ..output.views import View

# --epsilon: small enough that every number shown (four significant digits) is the exact one
DEFAULT_EPSILON = 1e-10

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}


class State:
    def __init__(self, debug: bool, color: bool | None, width: int | None):
        self.debug = debug
        self.color = color
        self.width = width
        self.sources = SourceMap()  # every text this command reads, for the diagnostics that quote it

    def out(self) -> Any:
        from ..output.render.console import make_console

        return make_console(self.color, self.width)

    def err(self) -> Any:
        from ..output.render.console import make_console

        return make_console(self.color, self.width, stderr=True)


EXIT_OK, EXIT_NO, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 70


def _wants_json() -> bool:
    ctx = click.get_current_context(silent=True)
    return bool(ctx is not None and ctx.params.get("as_json"))


def json_error(exit_code: int, message: str, diagnostics: list[Any] | None = None) -> str:
    """An error as the JSON object --json prints on standard output."""
    from ..output import jsonout

    kind = {EXIT_NO: "input", EXIT_USAGE: "usage", EXIT_INTERNAL: "internal"}.get(exit_code, "error")
    obj = {
        "schema": jsonout.SCHEMA_VERSION,
        "error": {"kind": kind, "exit_code": exit_code, "message": message, "diagnostics": diagnostics or []},
    }
    return jsonout.dumps(obj)


def _fail(state: State, exc: DsctlError) -> NoReturn:
    from ..output.render.diagnostics import diagnostics

    if _wants_json():
        click.echo(json_error(exc.exit_code, str(exc), [d.to_json() for d in exc.diagnostics]))
    else:
        diagnostics(state.err(), exc.diagnostics, state.sources)
    raise SystemExit(exc.exit_code)


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Run a command: dsctl's errors become diagnostics and an exit code, never a traceback."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from ..numbers import long_numbers

        state: State = click.get_current_context().obj
        # values of any size in every message and output (input numbers are bounded by the parser);
        # deeply nested input followed by recursion, as the parser does (deeper still: E106)
        old_limit = sys.getrecursionlimit()
        sys.setrecursionlimit(max(old_limit, 20_000))
        try:
            with long_numbers():
                return fn(*args, **kwargs)
        except DsctlError as exc:
            if state.debug:
                raise
            _fail(state, exc)
        except RecursionError as exc:
            if state.debug:
                raise
            _fail(state, ModelError(error("E900", "the input nests too deeply for dsctl to follow")))
            raise exc
        except KeyboardInterrupt:
            from ..start import interrupted

            interrupted()
        except (SystemExit, click.exceptions.Exit, click.ClickException):
            raise
        except BrokenPipeError:  # the reader went away (dsctl ... | head): not an error of dsctl's
            from ..start import reader_gone

            reader_gone()
        except Exception as exc:  # a bug in dsctl: say so plainly, without a traceback
            if state.debug:
                raise
            if _wants_json():
                click.echo(json_error(EXIT_INTERNAL, f"internal error: {type(exc).__name__}: {exc}"))
                raise SystemExit(EXIT_INTERNAL) from None
            state.err().print(f"dsctl: internal error: {type(exc).__name__}: {exc}", markup=False)
            state.err().print(
                "This is a bug in dsctl. Run the command again with --debug for the traceback.", markup=False
            )
            raise SystemExit(EXIT_INTERNAL) from None
        finally:
            sys.setrecursionlimit(old_limit)

    wrapper.__name__ = fn.__name__
    wrapper.__doc__ = fn.__doc__
    return wrapper


class _Group(click.Group):
    """With --json anywhere on the command line, usage errors too are a JSON object on stdout."""

    def main(self, args: Any = None, prog_name: str | None = None, complete_var: str | None = None,
             standalone_mode: bool = True, **extra: Any) -> Any:  # fmt: skip
        argv = list(sys.argv[1:] if args is None else args)
        if "--json" not in argv:
            return super().main(argv, prog_name, complete_var, standalone_mode, **extra)
        try:
            return super().main(argv, prog_name, complete_var, standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(json_error(EXIT_USAGE, exc.format_message()))
            sys.exit(EXIT_USAGE)
        except click.exceptions.Abort:
            from ..start import interrupted

            interrupted()


@click.group(cls=_Group, context_settings=CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="dsctl")
@click.option("--debug", is_flag=True, help="Show Python tracebacks for errors.")
@click.option("--color/--no-color", default=None, help="Force or suppress colour (default: colour on terminals).")
@click.option("--width", type=click.IntRange(40, 400), default=None, help="Output width in columns.")
@click.pass_context
def main(ctx: click.Context, debug: bool, color: bool | None, width: int | None) -> None:
    """dsctl: check, run and explain belief-based Golog programs over noisy robot models (the logic DS),
    and check that a high-level model really abstracts a noisy low-level one.

    Files: theories (.bat), programs (.golog), refinement mappings (.map) and traces (.trace).
    A program names its theory (and a high-level program its mapping) by relative path, so each
    command needs only the top file.

    \b
    Examples:
      dsctl check domains/robot/robot.golog
      dsctl run domains/robot/robot.golog --seed 1
      dsctl run domains/robot/robot.golog --enumerate
      dsctl run domains/robot/goto.golog
      dsctl explain trace domains/robot/z_l.trace --program domains/robot/robot.golog --map domains/robot/goto.map
      dsctl verify-mapping domains/robot/goto.map
    """
    ctx.obj = State(debug, color, width)


# ---------------------------------------------------------------- helpers the commands share


def output_file_option(flag: str, dest: str, help: str) -> Callable[[Any], Any]:
    """An option naming a file dsctl writes (``--html FILE``, ``--csv FILE``, ``--trace-out FILE``)."""
    return click.option(
        flag, dest, type=click.Path(dir_okay=False, path_type=Path), default=None, metavar="FILE", help=help
    )


def force_option(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``--force``, on every command that writes a file."""
    return click.option(
        "--force",
        is_flag=True,
        help="Write over an output file that exists (never over an input file of the command).",
    )(fn)


def check_outputs(
    state: State, force: bool, targets: dict[str, Path | None], inputs: tuple[str | Path | None, ...] = ()
) -> None:
    """Before any work: refuse every output (option -> file) that is a file this command read (all
    that went into ``state.sources``, and ``inputs``), an existing file without --force, a file that
    cannot be written, or the same file as another output (docs/cli.md, "Files dsctl writes")."""
    from ..output.writing import check_targets

    read = state.sources.paths() + [str(p) for p in inputs if p is not None]
    check_targets(targets.items(), read, force)


def _load_program(state: State, program: Path, mapping: Path | None) -> Any:
    from ..lang.loader import load_program

    return load_program(program, mapping, state.sources)


def _write(state: State, path: Path, text: str, what: str) -> None:
    """Write an output whole (a temporary file renamed over it); ``check_outputs`` came before."""
    from ..output.writing import write_atomic

    try:
        write_atomic(path, text)
    except OSError as exc:
        raise InputError(error("E007", f"cannot write {path}: {exc.strerror or exc}")) from None
    state.err().print(f"wrote {what} to {path}", markup=False, highlight=False)


@dataclass(frozen=True)
class Outputs:
    """What a command was asked to show: JSON or text on standard output, and the files it writes
    (checked by ``check_outputs`` before any work)."""

    as_json: bool = False
    html: Path | None = None
    csv: Path | None = None
    # any other file the result carries: (path, its text, what it is), such as a repaired mapping
    files: tuple[tuple[Path, Callable[[], str], str], ...] = ()


def emit(state: State, result: View, outputs: Outputs, out: Any = None) -> None:
    """The one way a command shows its result: the HTML and CSV files first (each written whole,
    ``_write``), then the JSON or the text on standard output (on the console ``out``, which a
    command that shows its results as they come keeps; a new one otherwise)."""
    from ..output import jsonout

    for path, make, what in ((outputs.html, result.html, "HTML report"), (outputs.csv, result.csv, "beliefs")):
        if path is not None:
            if make is None:  # a command offers only the files its result has
                raise ValueError(f"this result has no {what}")
            _write(state, path, make(), what)
    for path, text, what in outputs.files:
        _write(state, path, text(), what)
    if outputs.as_json:
        if result.json is not None:
            obj = result.json()
            click.echo(jsonout.line(obj) if result.json_line else jsonout.dumps(obj))
    else:
        result.text(out if out is not None else state.out())
