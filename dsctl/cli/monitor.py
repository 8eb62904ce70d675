"""``dsctl monitor``: follow the actions a robot performs and check them against a program as they come."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from ..diagnostics import DsctlError, InputError, error
from ..output.views import monitor_end_view, monitor_step_view
from .app import CONTEXT, EXIT_NO, Outputs, State, emit, guarded, main
from .explain import _explain_engines


@main.command(context_settings=CONTEXT)
@click.argument("program", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("actions", default="-", metavar="[FILE]")
@click.option(
    "--map",
    "mapping",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Read the actions as high-level actions through this mapping (if the program does not name one).",
)
@click.option("--follow", "-f", is_flag=True, help="Keep reading FILE as it grows, like tail -f (until Ctrl-C).")
@click.option("--exact", is_flag=True, help="Exact rationals instead of floats.")
@click.option(
    "--free-vars",
    type=click.Choice(["forall", "exists"]),
    default="forall",
    show_default=True,
    help="How axioms read variables free on the right only (see explain trace --help).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object per line: each step, then the verdict.")
@click.pass_obj
@guarded
def monitor(
    state: State,
    program: Path,
    actions: str,
    mapping: Path | None,
    follow: bool,
    exact: bool,
    free_vars: str,
    as_json: bool,
) -> None:
    """Follow a robot's run as it happens: read its actions with their outcomes (nature's choices:
    'sonar(3)', 'move(-1, 0)'), one per line, from FILE or standard input as they arrive.

    After each action: the belief, what the program would do next and why, and the high-level
    actions z_h begun and ended beside z_l. The first action that no run of the program allows is
    flagged with the reason, and monitoring stops there. Blank lines and // comments are skipped.
    Exit status 0 when the actions are a run of the program or the beginning of one, 1 when one is
    impossible (or a line is not an action of the theory), 2 for usage errors.
    """
    from ..analysis.monitor import Monitor

    engine, segmenter, model, low = _explain_engines(state, program, mapping, exact, free_vars)
    mon = Monitor(engine, model, segmenter)
    out = state.out()
    outputs = Outputs(as_json=as_json)
    stream = _open_actions(actions)
    try:
        for lineno, line in _lines(stream, follow and actions != "-"):
            act = _action_of(line, lineno, low, model, state.sources)
            if act is None:
                continue
            st = mon.step(act)
            emit(state, monitor_step_view(st, exact), outputs, out)
            if st.failure is not None:
                break
    except KeyboardInterrupt:
        pass
    finally:
        if stream is not sys.stdin:
            stream.close()
    end = mon.end()
    emit(state, monitor_end_view(end), outputs, out)
    if end.status == "impossible":
        raise SystemExit(EXIT_NO)


def _open_actions(path: str) -> Any:
    if path == "-":
        return sys.stdin
    try:
        return open(path, encoding="utf-8", errors="replace")
    except OSError as exc:
        raise InputError(error("E002", f"cannot read {path}: {exc.strerror or exc}")) from None


MAX_LINE = 1 << 20  # characters in one line of actions: a longer one is not an action (E902)


def _lines(stream: Any, follow: bool) -> Any:
    """The lines of ``stream`` as they arrive; with ``follow``, wait for more at the end (tail -f).
    A line longer than MAX_LINE is an error (E902), found without reading the rest of it."""
    import time

    n = 0
    while True:
        line = stream.readline(MAX_LINE + 1)
        if not line:
            if not follow:
                return
            time.sleep(0.2)
            continue
        n += 1
        if len(line) > MAX_LINE:
            raise DsctlError(
                error(
                    "E902",
                    f"line {n} of the actions is longer than {MAX_LINE} characters: it is not an action",
                    hint="give one action per line",
                )
            )
        yield n, line


def _action_of(line: str, lineno: int, low: Any, model: Any, sources: Any) -> Any:
    from ..lang.loader import load_trace

    text = line.split("//", 1)[0].strip().rstrip(",")
    if not text:
        return None
    try:
        steps = load_trace(text, low, sources)
    except DsctlError as exc:
        raise DsctlError([d for d in exc.diagnostics] or [error("E600", f"line {lineno}: not an action")]) from None
    if len(steps) != 1:
        raise DsctlError(error("E603", f"line {lineno}: one action per line, got {len(steps)}: {text[:60]}"))
    act, args = steps[0]
    return model.ground(act, args)
