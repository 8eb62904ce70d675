"""A simulator that speaks dsctl's executor protocol (``dsctl run PROGRAM --online --executor CMD``):
it keeps a true world, and answers each action with nature's choice sampled from the theory's
likelihoods in that world, then moves the world on.

    python -m dsctl.sim domains/robot/robot.bat [--world 'Loc(3)'] [--seed N]

Without --world the true initial world is drawn from the theory's initial belief. It reads one JSON
action per line on standard input and writes one JSON answer per line on standard output (see
docs/cli.md, "Online runs"); with --log it also says on standard error what it did. A message it
cannot serve (not JSON, an unknown action, an argument that is not finite or not in its sort, an
action impossible in the true world) is answered with ``{"error": "<stdin>:LINE: what is wrong"}``,
and the simulator then goes on; its exit status is 1 if it refused a message, else 0.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from typing import Any

from .analysis.sampling import draw
from .online import MAX_LINE


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m dsctl.sim", description=__doc__.split("\n\n")[0])
    ap.add_argument("theory", help="the theory (.bat) to simulate")
    ap.add_argument("--world", default=None, help="the true initial world, as its true atoms: 'Loc(3)'")
    ap.add_argument("--seed", type=int, default=None, help="seed for nature's choices")
    ap.add_argument("--log", action="store_true", help="say on standard error what happens")
    args = ap.parse_args(argv)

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
    refused = 0
    try:
        for n, line in enumerate(iter(lambda: sys.stdin.buffer.readline(MAX_LINE + 1), b""), 1):
            if len(line) > MAX_LINE:  # the rest of an over-long line is not another message
                while not line.endswith(b"\n") and line:
                    line = sys.stdin.buffer.readline(MAX_LINE)
                line = b"x" * (MAX_LINE + 1)
            if not line.strip():
                continue
            try:
                answer, w, end = _answer(theory, model, w, line, rng, args.log)
            except ValueError as exc:  # the message cannot be served: say so, located, and go on
                answer, end = {"error": f"<stdin>:{n}: {exc}"}, False
                refused += 1
            if end:
                break
            print(json.dumps(answer), flush=True)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # the reader went away
        return 141
    # exit status 1 when a message was refused (each one answered with a located error)
    return 1 if refused else 0


def _answer(
    theory: Any, model: Any, w: Any, line: bytes, rng: random.Random, log: bool
) -> tuple[dict[str, object], Any, bool]:
    """The answer to one message, the world after it and whether it ends the run; ValueError, with
    what is wrong, for a message that cannot be served."""
    from .diagnostics import DsctlError
    from .online import loads, shown, value_from_json, value_json

    if len(line) > MAX_LINE:
        raise ValueError(f"the message is longer than {MAX_LINE} bytes")
    try:
        msg = loads(line.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise ValueError(f"not JSON ({exc})") from None
    if not isinstance(msg, dict) or "end" in msg:
        return {}, w, True
    name = msg.get("action")
    act = theory.actions.get(name) if isinstance(name, str) else None
    if act is None:
        raise ValueError(f"unknown action {shown(name, 40)}")
    given = msg.get("args", [])
    if not isinstance(given, list) or len(given) != len(act.agent_params):
        raise ValueError(f"{act.name} takes {len(act.agent_params)} argument(s) from the agent: give them as a list")
    try:
        agent = tuple(value_from_json(v, p.sort) for v, p in zip(given, act.agent_params))
        nat = model.nature(act, agent, w)
        if not nat:
            text = msg.get("text")
            raise ValueError(f"{text if isinstance(text, str) else act.name} is not possible in the true world {w}")
        a: Any = draw(nat, rng)
        w = model.do(a, w)
    except DsctlError as exc:  # the theory breaks a rule of the semantics in this world
        raise ValueError(str(exc)) from None
    values = [value_json(v) for v, p in zip(a.args, act.params) if p.nature]
    if log:
        print(f"sim: {a.pretty()} -> {w}", file=sys.stderr)
    return {"nature": values}, w, False


if __name__ == "__main__":
    raise SystemExit(main())
