"""Progress on the terminal for work that takes a while: a spinner while exploring, a bar while sampling."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from rich.console import Console

ConsoleFn = Callable[[], Console]


class Exploring:
    """Progress of an exploration on a terminal, once it has taken a second: the states, the depth
    reached and the unexplored probability (what is known of it while exploring)."""

    def __init__(self, err: ConsoleFn, quiet: bool, doing: str = "exploring", things: str = "states"):
        self.live: Any = None
        self.err = err
        self.enabled = not quiet and sys.stderr.isatty()
        self.task: Any = None
        self.text = doing + ": {task.fields[n]} " + things + "{task.fields[depth]}{task.fields[u]}"

    def __enter__(self) -> Callable[..., None] | None:
        if not self.enabled:
            return None
        import time

        began = time.monotonic()

        def tick(n: int, depth: int | None = None, unexplored: float = float("nan")) -> None:
            if self.live is None:
                if time.monotonic() - began < 1.0:
                    return
                from rich.progress import Progress, SpinnerColumn, TextColumn

                self.live = Progress(
                    SpinnerColumn(),
                    TextColumn(self.text),
                    console=self.err(),
                    transient=True,
                )
                self.live.__enter__()
                self.task = self.live.add_task("explore", total=None, n=0, depth="", u="")
            d = "" if depth is None else f", depth {depth}"
            u = "" if unexplored != unexplored else f", unexplored probability ~{unexplored:.1e}"
            self.live.update(self.task, n=n, depth=d, u=u)

        return tick

    def __exit__(self, *a: object) -> None:
        if self.live is not None:
            self.live.__exit__(None, None, None)


def exploring(err: ConsoleFn, quiet: bool, doing: str = "exploring", things: str = "states") -> Exploring:
    """Progress of work that counts ``things`` (``doing: N things, depth D``), once it has taken a second."""
    return Exploring(err, quiet, doing, things)


def build_initial(err: ConsoleFn, quiet: bool, model: Any) -> None:
    """Build ``model``'s initial belief (a ``Model``), showing the worlds built once it has taken a
    second: up to 100,000 of them take a few seconds."""
    with Exploring(err, quiet, "building the initial belief", "worlds") as tick:
        model.progress = tick
        try:
            model.initial_belief()
        finally:
            model.progress = None


class Verifying:
    """A one-line status of verify-mapping on a terminal: pairs explored and queued, depth, low-level
    states, violations, and the smallest belief margin above θ."""

    def __init__(self, err: ConsoleFn, quiet: bool):
        self.live = None
        if not quiet and sys.stderr.isatty():
            from rich.progress import Progress, SpinnerColumn, TextColumn

            self.live = Progress(SpinnerColumn(), TextColumn("{task.description}"), console=err(), transient=True)

    def __enter__(self) -> Callable[[Any], None] | None:
        if self.live is None:
            return None
        self.live.__enter__()
        task = self.live.add_task("verifying", total=None)
        live = self.live

        def tick(p: Any) -> None:
            from ..numbers import short

            margin = f", margin {short(p.margin)}" if p.margin is not None else ""
            live.update(
                task,
                description=f"{p.explored} pairs ({p.queued} queued), depth {p.depth}, {p.ll_states} states, "
                f"{p.violations} violations{margin}",
            )

        return tick

    def __exit__(self, *a: object) -> None:
        if self.live is not None:
            self.live.__exit__(None, None, None)


def verifying(err: ConsoleFn, quiet: bool) -> Verifying:
    return Verifying(err, quiet)


class NoProgress:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *a: object) -> None:
        return None


def sampling_progress(err: ConsoleFn, total: int, quiet: bool) -> Any:
    if quiet or total < 2000 or not sys.stderr.isatty():
        return NoProgress()
    from rich.progress import Progress

    return Progress(console=err(), transient=True)
