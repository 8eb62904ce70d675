"""``dsctl run --online``: a run whose actions an executor (a robot or a simulator) performs."""

from __future__ import annotations

from pathlib import Path

import click

from .app import EXIT_NO, State, _load_program, _write, check_outputs


def _run_online(
    state: State,
    program: Path,
    mapping: Path | None,
    executor: str,
    timeout: float,
    trace_out: Path | None,
    choice: str,
    seed: int | None,
    max_actions: int | None,
    as_json: bool,
    no_refine: bool,
    exact: bool,
    force: bool = False,
) -> None:
    from ..online import Executor, OnlineStep, printable, run_online, trace_text
    from ..output import jsonout
    from ..output.render.worlds import belief_inline
    from ..semantics.engine import Engine

    prog, _ = _load_program(state, program, mapping)
    check_outputs(state, force, {"--trace-out": trace_out}, (program, mapping))  # before the executor starts
    engine = Engine(prog, refine=not no_refine, exact=exact, representation="beliefs")
    out = state.out()
    if not as_json:
        out.print(f"online run of {program}, actions performed by: {printable(executor)}", markup=False)

    def step(st: OnlineStep) -> None:
        if as_json:
            click.echo(
                jsonout.line(
                    {
                        "step": st.index,
                        "action": jsonout.ground(st.action),
                        "hl_action": st.tag.pretty() if st.tag is not None else None,
                        "events": list(st.events),
                        "belief": jsonout.belief_json(st.belief),
                    }
                )
            )
            return
        for ev in st.events:
            out.print(f"   z_h: {ev}", markup=False, style="bold")
        out.print(f"{st.index:4}  {st.action.pretty():16}  {belief_inline(st.belief, 4)}", markup=False)

    ex = Executor(executor, timeout)
    end: dict[str, object] | None = None
    try:
        r = run_online(engine, ex, strategy=choice,
                       max_actions=max_actions if max_actions is not None else 1000, seed=seed, on_step=step)  # fmt: skip
        end = {"end": r.status, "steps": len(r.steps)}
    finally:
        ex.close(end)
    if trace_out is not None:
        _write(state, trace_out, trace_text(r, str(program)), "the trace")
    if as_json:
        click.echo(
            jsonout.line(
                {
                    "status": r.status,
                    "reason": r.reason,
                    "steps": len(r.steps),
                    "trace": [jsonout.ground(a) for a in r.trace],
                    "hl_trace": [a.pretty() for a in r.hl_trace],
                }
            )
        )
    else:
        n = len(r.steps)
        style = "bold green" if r.status == "terminated" else "bold red"
        out.print(f"{r.status} after {n} action{'s' if n != 1 else ''}", style=style, markup=False)
        if r.reason:
            out.print(f"  {printable(r.reason)}", markup=False)
        if engine.mapping is not None:
            out.print("z_h = ⟨" + ", ".join(a.pretty() for a in r.hl_trace) + "⟩", markup=False)
    if r.status != "terminated":
        raise SystemExit(EXIT_NO)
