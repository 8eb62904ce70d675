"""A simulator that speaks dsctl's executor protocol (``dsctl run PROGRAM --online --executor CMD``):
it keeps a true world, and answers each action with nature's choice sampled from the theory's
likelihoods in that world, then moves the world on.

    python -m dsctl.sim domains/robot/robot.bat [--world 'Loc(3)'] [--seed N]

Without --world the true initial world is drawn from the theory's initial belief. It reads one JSON
action per line on standard input and writes one JSON answer per line on standard output (see
docs/cli.md, "Online runs"); with --log it also says on standard error what it did.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from collections.abc import Iterator
from typing import Any

MAX_LINE = 1 << 20  # characters in one request: a longer one is answered with an error, unread


def _requests(stream: Any) -> Iterator[str | None]:
    """The lines of ``stream``, each read at most MAX_LINE characters at a time: None for a longer
    one (the rest of it is skipped, never held whole)."""
    while True:
        line = stream.readline(MAX_LINE + 1)
        if not line:
            return
        if len(line) <= MAX_LINE:
            yield line
            continue
        while line and not line.endswith("\n"):
            line = stream.readline(MAX_LINE + 1)
        yield None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dsctl.sim", description=__doc__.split("\n\n")[0])
    ap.add_argument("theory", help="the theory (.bat) to simulate")
    ap.add_argument("--world", default=None, help="the true initial world, as its true atoms: 'Loc(3)'")
    ap.add_argument("--seed", type=int, default=None, help="seed for nature's choices")
    ap.add_argument("--log", action="store_true", help="say on standard error what happens")
    args = ap.parse_args(argv)

    from .analysis.sampling import draw
    from .diagnostics import DsctlError, format_diagnostic
    from .lang.loader import Loader
    from .semantics.model import Model

    try:
        theory = Loader().theory(args.theory)
        model = Model(theory)
        rng = random.Random(args.seed)
        if args.world is not None:
            from . import core as C
            from .semantics.engine import Engine

            dummy = C.ProgramDef("<sim>", theory, {}, C.PSeq(()), None)
            w = Engine(dummy, model=model).parse_world(args.world)
        else:
            w = draw(model.initial_belief(), rng)  # type: ignore[assignment]
    except DsctlError as exc:
        for d in exc.diagnostics:
            print(format_diagnostic(d), file=sys.stderr)
        return 1
    if args.log:
        print(f"sim: the true world is {w}", file=sys.stderr)
    for line in _requests(sys.stdin):
        if line is None:
            print(json.dumps({"error": f"a request longer than {MAX_LINE} characters"}), flush=True)
            continue
        if not line.strip():
            continue
        try:
            msg = json.loads(line)
        except ValueError:
            print(json.dumps({"error": "not JSON"}), flush=True)
            continue
        if not isinstance(msg, dict) or "end" in msg:
            break
        act = theory.actions.get(str(msg.get("action")))
        if act is None:
            print(json.dumps({"error": f"unknown action {str(msg.get('action'))[:40]}"}), flush=True)
            continue
        from .online import value_from_json

        try:
            agent = tuple(value_from_json(v, p.sort) for v, p in zip(msg.get("args", []), act.agent_params))
        except ValueError as exc:
            print(json.dumps({"error": str(exc)}), flush=True)
            continue
        nat = model.nature(act, agent, w)
        if not nat:
            print(json.dumps({"error": f"{msg.get('text')} is not possible in the true world {w}"}), flush=True)
            continue
        a = draw(nat, rng)
        w = model.do(a, w)  # type: ignore[arg-type]
        from .online import value_json

        values = [value_json(v) for v, p in zip(a.args, act.params) if p.nature]  # type: ignore[attr-defined]
        if args.log:
            print(f"sim: {a.pretty()} -> {w}", file=sys.stderr)  # type: ignore[attr-defined]
        print(json.dumps({"nature": values}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
