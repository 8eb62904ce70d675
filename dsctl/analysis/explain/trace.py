"""Explaining a low-level trace z_l against a program: its verdict (complete, incomplete,
impossible, and exactly why), the belief after every step, where the trace can have happened, and the
noise in it; with a mapping, its reading as high-level actions z_h (DESIGN.md 1.4, see .segments)."""

from __future__ import annotations

from collections.abc import Callable

from ... import core as C
from ...diagnostics import ModelError
from ...numbers import one_of, zero_of
from ...semantics.belief import Belief
from ...semantics.engine import Engine, with_step
from ...semantics.machine import Option
from ...semantics.model import Model
from ...semantics.world import World
from .noise import noise_of
from .parse import TraceParse, parse_trace
from .reasons import Alternative, Num, alternative, decisions, likelihoods, weighed
from .result import ExplainStep, Explanation, Failure
from .segments import read_segments


def explain_trace(
    trace: list[C.GroundAction],
    *,
    engine: Engine | None,
    segmenter: Engine | None = None,
    model: Model,
    progress: Callable[[int], None] | None = None,
) -> Explanation:
    """Explain ``trace``. ``engine`` runs the program the verdict is about (a refined high-level program
    gives the segmentation too); ``segmenter`` (any sequence of refinements) reads a low-level
    program's trace as high-level actions. ``progress`` is told the actions followed so far (a
    belief over many worlds takes a while)."""
    exact = (engine or segmenter).exact  # type: ignore[union-attr]
    b0 = Belief.initial(model, exact=exact)
    beliefs = [b0]
    belief_fail: Failure | None = None
    worlds: list[Belief | None] = []
    w_cur: dict[World, Num] = {w: (p if exact else float(p)) for w, p in model.initial_belief()}
    trace_prob: Num = one_of(exact)
    lik_fail: Failure | None = None
    for i, a in enumerate(trace):
        # where the trace can have happened: the exact actions (nature's choices included) in each world
        nw: dict[World, Num] = {}
        try:
            for w, p in w_cur.items():
                if model.poss(a, w):
                    q = model.likelihood(a, w)
                    if q:
                        w2 = model.do(a, w)
                        nw[w2] = nw.get(w2, 0) + p * (q if exact else float(q))
        except ModelError as exc:
            raise with_step(exc, i, a.pretty(), of="trace") from None
        b = beliefs[-1]
        try:
            b2 = b.progress(model, a)
        except ModelError as exc:
            if exc.diagnostics and exc.diagnostics[0].code == "E720":
                belief_fail = Failure(i, "belief", a, considered=list(weighed(b, b.worlds()[:6])))
                break
            raise with_step(exc, i, a.pretty(), of="trace") from None
        if not nw and lik_fail is None:
            lik_fail = likelihood_failure(model, i, a, b, w_cur)
        beliefs.append(b2)
        trace_prob = sum(nw.values(), zero_of(exact))
        w_cur = nw
        total = sum(nw.values(), zero_of(exact))
        worlds.append(Belief(frozenset(nw), {w: p / total for w, p in nw.items()}) if total else None)
        if progress is not None:
            progress(i + 1)
    main = engine or segmenter
    assert main is not None
    parse = parse_trace(main, trace, beliefs)
    prog_fail = None
    if parse.stop is not None:
        prog_fail = Failure(
            parse.stop,
            "program" if engine is not None else "refinement",
            trace[parse.stop],
            instead=list(parse.expected),
            decisions=list(parse.decisions),
        )
    failures = [f for f in (prog_fail, belief_fail, lik_fail) if f is not None]
    failure = min(failures, key=lambda f: f.index) if failures else None
    n_ok = failure.index if failure else len(trace)
    steps: list[ExplainStep] = []
    initial_worlds = Belief(frozenset(w for w, _ in model.initial_belief()), None)
    actual_known = len(initial_worlds.support) == 1
    guessed = False  # a noisy step judged without an actual world
    for i in range(n_ok):
        before = initial_worlds if i == 0 else worlds[i - 1]
        single = before is not None and len(before.support) == 1
        actual = next(iter(before.support)) if single and before is not None else None
        steps.append(
            ExplainStep(
                i,
                trace[i],
                beliefs[i + 1],
                worlds[i] if i < len(worlds) else None,
                noise_of(model, trace[i], beliefs[i], actual),
            )
        )
        guessed = guessed or (actual is None and steps[-1].noise is not None)
    mapping = next((e.mapping for e in (engine, segmenter) if e is not None and e.mapping is not None), None)
    ex = Explanation(
        "impossible" if failure else "incomplete",
        trace,
        b0,
        steps,
        engine.program.path if engine is not None else None,
        mapping.path if mapping is not None else None,
        trace_prob if not failure else 0,
        failure,
    )
    ex.actual_known = actual_known
    if guessed:
        ex.notes.append(
            "the trace does not determine the actual world (the initial state is uncertain): noise is judged "
            "against the world the agent thought most likely, not against the actual one"
        )
    if failure is None:
        _verdict(ex, main, parse, beliefs[-1], worlds[-1] if worlds else None)
    # the high-level reading
    seg_engine = segmenter if segmenter is not None else (engine if engine is not None and engine.mapping else None)
    if seg_engine is not None:
        if seg_engine is main:
            # the high-level reading covers only the actions that can happen
            seg_parse = TraceParse(
                parse.layers[: n_ok + 1],
                parse.stop if parse.stop is not None and parse.stop < n_ok else None,
                parse.expected,
                parse.decisions,
            )
        else:
            seg_parse = parse_trace(seg_engine, trace[:n_ok], beliefs)
        read_segments(ex, seg_engine, seg_parse, trace[:n_ok], beliefs, n_ok)
    return ex


def likelihood_failure(
    model: Model, i: int, a: C.GroundAction, b: Belief, where: dict[World, Num] | list[World]
) -> Failure:
    """Step ``i``, ``a``, has likelihood 0 in every world ``where`` the trace so far can have happened
    (the agent's belief before it is ``b``)."""
    agent_too = all(not model.poss(a, s) or model.likelihood(a, s) == 0 for s in b.support)
    return Failure(
        i,
        "likelihood",
        a,
        considered=list(weighed(b, b.worlds()[:4])) if agent_too else [],
        where=sorted(where, key=lambda w: w.sort_key())[:4],
        likelihoods=likelihoods(model, a, list(where)[:4]),
        agent_too=agent_too,
    )


def _verdict(ex: Explanation, engine: Engine, parse: TraceParse, b: Belief, where: Belief | None) -> None:
    last = parse.layers[-1]
    nxt: list[Alternative] = []
    final = False
    acts: list[Option] = []
    for cfg in last:
        opts, blocked = engine.options(cfg, b)
        for o in opts:
            if o.final:
                final = True
            else:
                acts.append(o)
            nxt.append(alternative(o))
        if not opts:
            nxt.extend(Alternative("nothing", blocked=(bl.reason,)) for bl in blocked)
    if final:
        ex.status = "complete"
        return
    ex.status = "incomplete"
    ex.next_steps = list(dict.fromkeys(nxt))
    if not acts:
        loops = all(bl.loops for cfg in last for bl in engine.options(cfg, b)[1])
        ex.stopped = "diverged" if loops and nxt else "stuck"
    ex.why = decisions(engine, last, b)
    # the next action may be impossible wherever the trace can have got to: then the run is stuck here
    worlds = where.worlds() if where is not None else b.worlds()
    if (
        acts
        and worlds
        and all(o.action is not None and not engine.model.nature(o.action, o.args, w) for o in acts for w in worlds)
    ):
        shown = ", ".join(dict.fromkeys(o.describe() for o in acts))
        ex.notes.append(
            f"the program is stuck here: {shown} is not possible in any world where the trace can have "
            f"got to ({', '.join(', '.join(w.atom_list()) for w in worlds[:4])})"
        )
