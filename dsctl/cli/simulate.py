"""``dsctl simulate``: the simulator executor for ``run --online``."""

from __future__ import annotations

import click

from .app import CONTEXT, main


@main.command(context_settings={**CONTEXT, "ignore_unknown_options": True})
@click.argument("args", nargs=-1, type=click.UNPROCESSED)
def simulate(args: tuple[str, ...]) -> None:
    """A simulator executor for --online: THEORY [--world ATOMS] [--seed N] [--log].

    Keeps a true world (drawn from the initial belief unless given), answers each action it reads
    with nature's choice sampled from the theory in that world, and moves the world on:
    dsctl run domains/robot/goto.golog --online --executor 'dsctl simulate domains/robot/robot.bat'
    """
    from ..sim import main as sim_main

    raise SystemExit(sim_main(list(args)))
