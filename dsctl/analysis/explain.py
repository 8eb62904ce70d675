"""Explaining a low-level trace z_l: its verdict against a program (complete, incomplete, impossible
and exactly why), the belief after every step, the noise in it, and its reading as high-level actions
z_h through a mapping (DESIGN.md 1.4)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Literal, Union, assert_never

from .. import core as C
from ..diagnostics import ModelError
from ..numbers import one_of, prob, short, zero_of
from ..semantics.belief import Belief, View
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Config, Decision, Event, Option
from ..semantics.model import Model
from ..semantics.world import World
from ..sources import SourceMap

Num = Union[Fraction, float]
MAX_SEGMENTATIONS = 10


@dataclass
class ExplainStep:
    index: int
    action: C.GroundAction
    belief: Belief  # after the action
    worlds: Belief | None  # where the trace so far can have happened (objectively), after the action
    noise: str | None = None
    tag: C.GroundAction | None = None


@dataclass
class Segment:
    """Steps ``start`` (inclusive) to ``end`` (exclusive) refine ``hl_action``."""

    hl_action: C.GroundAction
    start: int
    end: int
    complete: bool
    intent: list[str] = field(default_factory=list)
    # at the segment's end: what z_h reads, what the agent believes and what the actual world says of
    # each mapped high-level atom
    readings: list[Reading] = field(default_factory=list)

    @property
    def actual_agrees(self) -> bool | None:
        """Whether the actual world agrees with z_h on every mapped atom (None: not determined)."""
        if not self.readings or any(r.actual is None for r in self.readings):
            return None
        return all(r.actual == r.z_h for r in self.readings)


@dataclass
class Reading:
    """One ground high-level atom at the end of a high-level step."""

    atom: str
    z_h: bool  # true in the high-level state z_h leads to
    belief: Num  # the agent's degree of belief in its mapped formula
    actual: bool | None  # its mapped formula in the actual world (None: the trace does not determine it)


@dataclass
class Misread:
    """z_h reads an atom one way at the end of a high-level step, and the actual world says otherwise."""

    segment: int  # index of the high-level step in z_h
    hl_action: C.GroundAction
    step: int  # the last low-level step of the segment (-1: before any)
    atom: str
    z_h: bool
    belief: Num
    cause: str  # which step's noise explains it ('' when none does)
    cause_step: int | None = None


FailureKind = Literal["program", "belief", "likelihood", "refinement"]
ExplanationStatus = Literal["complete", "incomplete", "impossible"]


@dataclass
class Failure:
    index: int
    reason: str
    kind: FailureKind
    details: list[str] = field(default_factory=list)


@dataclass
class Explanation:
    status: ExplanationStatus
    trace: list[C.GroundAction]
    initial_belief: Belief
    steps: list[ExplainStep]
    program: str | None
    mapping: str | None
    probability: Num
    failure: Failure | None = None
    next_steps: list[str] = field(default_factory=list)
    why: list[str] = field(default_factory=list)
    # for an incomplete trace where the program cannot go on at all: "stuck" (a test fails) or
    # "diverged" (it loops for ever without acting); None when it would act next
    stopped: str | None = None
    hl_trace: list[C.GroundAction] = field(default_factory=list)
    segments: list[Segment] = field(default_factory=list)
    segmentations: int = 0
    alternatives: list[list[Segment]] = field(default_factory=list)
    unexplained: Failure | None = None
    hl_states: list[World] = field(default_factory=list)
    hl_initial: World | None = None
    notes: list[str] = field(default_factory=list)
    # whether the trace determines the actual world (one world where it can have happened, at every
    # step): then noise is judged against it, otherwise against the agent's most likely world
    actual_known: bool = True
    misread: list[Misread] = field(default_factory=list)


# ---------------------------------------------------------------- building blocks


def any_refinement(mapping: C.MappingDef) -> C.ProgramDef:
    """The high-level program  (pi x. A1(x) | ... | pi y. An(y))*: any sequence of high-level actions."""
    alts: list[C.Prog] = []
    for act in mapping.high.actions.values():
        vs = tuple(C.VarInfo(p.name or f"x{i + 1}", p.sort) for i, p in enumerate(act.params))
        call: C.Prog = C.PAction(act, tuple(C.Var(v) for v in vs))
        alts.append(C.PPi(vs, call) if vs else call)
    body: C.Prog = alts[0] if len(alts) == 1 else C.PChoice(tuple(alts))
    return C.ProgramDef(
        "(any sequence of refinements)", mapping.high, {}, C.PStar(body), mapping, sources=mapping.sources
    )


def refinement_intents(engine: Engine) -> dict[str, list[str]]:
    """For each ground high-level action, what its refinement runs until, read off the mapping's
    program with the action's arguments put in: 'until Know(∃x (Loc(x) ∧ x ≤ 2))'."""
    mapping = engine.mapping
    if mapping is None:
        return {}
    out: dict[str, list[str]] = {}
    import itertools

    for entry in mapping.actions.values():
        doms = [p.sort.values if p.sort is not None and p.sort.finite else () for p in entry.params]
        for combo in itertools.product(*doms):
            env = dict(zip(entry.params, combo))
            hl = C.GroundAction(entry.action.name, tuple(combo))
            texts: list[str] = []
            _intents(entry.program, env, engine.model, texts, mapping.sources)
            out[hl.pretty()] = texts
    return out


def _intents(p: C.Prog, env: dict[C.VarInfo, C.Value], model: Model, out: list[str], sources: SourceMap | None) -> None:
    match p:
        case C.PSeq(parts):
            for q in parts:
                _intents(q, env, model, out, sources)
        case C.PIf(branches, otherwise):
            for cond, q in branches:
                if C.is_subjective(cond) or C.mentions_fluents(cond):
                    _intents(q, env, model, out, sources)
                    continue
                try:
                    if model.ev.holds(cond, env, model.empty_world):
                        _intents(q, env, model, out, sources)
                        return
                except ModelError:
                    return
            if otherwise is not None:
                _intents(otherwise, env, model, out, sources)
        case C.PWhile(cond, body):
            out.append(_until(cond, sources))
        case C.PStar(body) | C.PPi(_, body):
            _intents(body, env, model, out, sources)
        case C.PNil() | C.PTest() | C.PAction() | C.PCall() | C.PChoice():
            pass  # no intent of their own
        case _:
            assert_never(p)


def _until(cond: C.Expr, sources: SourceMap | None) -> str:
    if isinstance(cond, C.NotF):
        return "until " + (cond_text(cond.arg, sources))
    return "while " + cond_text(cond, sources)


def cond_text(e: C.Expr, sources: SourceMap | None = None) -> str:
    """A condition as its author wrote it (from ``sources``), or a short description."""
    t = sources.text(e.span) if sources is not None else None
    if t:
        return t
    if isinstance(e, C.Know):
        return f"Know({cond_text(e.arg, sources)})"
    if isinstance(e, C.NotF):
        return f"¬{cond_text(e.arg, sources)}"
    if isinstance(e, C.Mapped):
        return f"m({e.entry.fluent.name}(…))"
    return "a condition"


def describe_decision(d: Decision, view: View, sources: SourceMap | None = None) -> str:
    """A condition with its value, and for Know(phi) the degree of belief and the worlds where phi fails."""
    out = f"{cond_text(d.cond, sources)} is {'true' if d.value else 'false'}"
    knows = list(_knows(d.cond))
    parts = []
    for k in knows[:2]:
        ws = view.belief.worlds()
        failing = [w for w in ws if not view.model.ev.holds(k.arg, d.env, w)]
        kv = not failing
        if view.belief.weights is not None:
            b = sum((view.belief.weights[w] for w in ws if w not in failing), zero_of(view.belief.exact))
            deg = f"B = {short(b)}"
        else:
            deg = "possible worlds only"
        if kv:
            parts.append(f"Know({cond_text(k.arg, sources)}) holds ({deg})")
        else:
            shown = ", ".join(_world_weight(view.belief, w) for w in failing[:4]) + (" …" if len(failing) > 4 else "")
            parts.append(f"Know({cond_text(k.arg, sources)}) fails ({deg}): it is false in {shown}")
    for node in _degrees(d.cond)[:3]:  # the degrees of belief the condition compares: B(phi) = .31
        try:
            v = view.value(node, d.env)
        except (ModelError, KeyError, TypeError):
            continue  # mentions a variable bound inside the condition
        name = "B" if isinstance(node, C.Bel) else "E"
        parts.append(f"{name}({cond_text(node.arg, sources)}) = {short(v)}")  # type: ignore[arg-type]
    if parts:
        out += ": " + "; ".join(parts)
    return out


def _degrees(e: C.Expr) -> list[C.Bel | C.Expect]:
    if isinstance(e, (C.Bel, C.Expect)):
        return [e]
    return [k for c in C.children(e) for k in _degrees(c)]


def _world_weight(b: Belief, w: World) -> str:
    label = ", ".join(w.atom_list()) or "{}"
    if b.weights is None:
        return label
    return f"{label} ({prob(b.weights[w])})"


def _knows(e: C.Expr) -> list[C.Know]:
    if isinstance(e, C.Know):
        return [e]
    return [k for c in C.children(e) for k in _knows(c)]


# ---------------------------------------------------------------- the explanation


@dataclass
class _Parse:
    """The trace parsed against a program: ``layers[i]`` maps each configuration reachable after i
    actions to the ways (previous configuration, option) it was reached."""

    layers: list[dict[Config, list[tuple[Config | None, Option | None]]]]
    stop: int | None  # index of the first action the program does not allow
    expected: list[str]
    decisions: list[str]


def _parse(engine: Engine, trace: list[C.GroundAction], beliefs: list[Belief]) -> _Parse:
    model = engine.model
    layers: list[dict[Config, list[tuple[Config | None, Option | None]]]] = [{engine.machine.initial(): [(None, None)]}]
    for i, a in enumerate(trace):
        if i >= len(beliefs):
            break
        agent = model.agent_args(a)
        nxt: dict[Config, list[tuple[Config | None, Option | None]]] = {}
        expected: list[str] = []
        blocked: list[str] = []
        for cfg in layers[-1]:
            opts, blk = engine.options(cfg, beliefs[i])
            for o in opts:
                if not o.final and o.action is not None and o.action.name == a.name and o.args == agent:
                    nxt.setdefault(o.next, []).append((cfg, o))
                else:
                    expected.append(o.describe())
            blocked.extend(b.reason for b in blk)
        if not nxt:
            decisions = _decisions(engine, layers[-1], beliefs[i])
            exp = list(dict.fromkeys(expected)) or [
                f"nothing ({'; '.join(dict.fromkeys(blocked))})" if blocked else "nothing"
            ]
            return _Parse(layers, i, exp, decisions)
        layers.append(nxt)
    return _Parse(layers, None, [], [])


def _decisions(engine: Engine, layer: Iterable[Config], b: Belief) -> list[str]:
    view = View(engine.model, b)
    out: list[str] = []
    for cfg in list(layer)[:3]:
        log: list[Decision] = []
        engine.machine.options(cfg, view, log)
        for d in log:
            text = describe_decision(d, view, engine.sources)
            if text not in out:
                out.append(text)
    return out


def explain_trace(
    trace: list[C.GroundAction], *, engine: Engine | None, segmenter: Engine | None = None, model: Model
) -> Explanation:
    """Explain ``trace``. ``engine`` runs the program the verdict is about (a refined high-level program
    gives the segmentation too); ``segmenter`` (any sequence of refinements) reads a low-level
    program's trace as high-level actions."""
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
                belief_fail = Failure(
                    i,
                    f"the belief would become empty: {a.pretty()} has probability 0 in every "
                    "world the agent considers possible",
                    "belief",
                    [f"the agent considered possible: {', '.join(_world_weight(b, w) for w in b.worlds()[:6])}"],
                )
                break
            raise with_step(exc, i, a.pretty(), of="trace") from None
        if not nw and lik_fail is None:
            support_zero = all(not model.poss(a, s) or model.likelihood(a, s) == 0 for s in b.support)
            if support_zero:
                reason = (
                    f"{a.pretty()} has likelihood 0 in every world the agent considers possible "
                    f"({', '.join(', '.join(w.atom_list()) for w in b.worlds()[:4])})"
                )
            else:
                where = ", ".join(", ".join(w.atom_list()) for w in sorted(w_cur, key=lambda w: w.sort_key())[:4])
                reason = (
                    f"{a.pretty()} has likelihood 0 in every world where the trace so far can have happened "
                    f"({where}), though the agent, not seeing nature's choices, still thinks it possible"
                )
            lik_fail = Failure(i, reason, "likelihood", _likelihood_details(model, a, list(w_cur)[:4]))
        beliefs.append(b2)
        trace_prob = sum(nw.values(), zero_of(exact))
        w_cur = nw
        total = sum(nw.values(), zero_of(exact))
        worlds.append(Belief(frozenset(nw), {w: p / total for w, p in nw.items()}) if total else None)
    main = engine or segmenter
    assert main is not None
    parse = _parse(main, trace, beliefs)
    prog_fail = None
    if parse.stop is not None:
        a = trace[parse.stop]
        prog_fail = Failure(
            parse.stop,
            f"the program does not allow {a.pretty()} here: it would {_or(parse.expected)}",
            "program" if engine is not None else "refinement",
            parse.decisions,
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
                _noise(model, trace[i], beliefs[i], actual),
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
            seg_parse = _Parse(
                parse.layers[: n_ok + 1],
                parse.stop if parse.stop is not None and parse.stop < n_ok else None,
                parse.expected,
                parse.decisions,
            )
        else:
            seg_parse = _parse(seg_engine, trace[:n_ok], beliefs)
        _segment(ex, seg_engine, seg_parse, trace[:n_ok], beliefs, n_ok)
    return ex


def _likelihood_details(model: Model, a: C.GroundAction, ws: list[World]) -> list[str]:
    out = []
    for w in ws:
        if not model.poss(a, w):
            out.append(f"in {', '.join(w.atom_list())}: {a.pretty()} is not possible")
        else:
            out.append(f"in {', '.join(w.atom_list())}: l({a.pretty()}) = {short(model.likelihood(a, w))}")
    return out


def _or(items: list[str], stop: str = "terminate") -> str:
    """What a program would do instead: 'do move(1)', 'do one of sonar(), move(1)', 'terminate'."""
    items = list(dict.fromkeys(items))
    acts = [i for i in items if i != "terminate"]
    shown = acts[:6]
    more = f" (or {len(acts) - 6} more)" if len(acts) > 6 else ""
    parts = []
    if shown:
        parts.append(("do " if len(shown) == 1 else "do one of ") + ", ".join(shown) + more)
    if len(acts) < len(items):
        parts.append(stop)
    return " or ".join(parts) if parts else "nothing"


def _verdict(ex: Explanation, engine: Engine, parse: _Parse, b: Belief, where: Belief | None) -> None:
    last = parse.layers[-1]
    nxt: list[str] = []
    final = False
    acts: list[Option] = []
    for cfg in last:
        opts, blocked = engine.options(cfg, b)
        for o in opts:
            if o.final:
                final = True
            else:
                acts.append(o)
            nxt.append(o.describe())
        if not opts:
            nxt.extend(f"nothing ({bl.reason})" for bl in blocked)
    if final:
        ex.status = "complete"
        return
    ex.status = "incomplete"
    ex.next_steps = list(dict.fromkeys(nxt))
    if not acts:
        loops = all(bl.loops for cfg in last for bl in engine.options(cfg, b)[1])
        ex.stopped = "diverged" if loops and nxt else "stuck"
    ex.why = _decisions(engine, last, b)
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


def _noise(model: Model, a: C.GroundAction, before: Belief, actual: World | None = None) -> str | None:
    """A step is noisy when nature's choice is not the most likely one in the actual world the trace
    implies (a move that went off, a reading the actual world makes unlikely), whatever the agent
    believed. Without an actual world (the trace does not determine it) the agent's most likely
    world stands in for it."""
    act = model.theory.actions[a.name]
    if not act.nature_params:
        return None
    if actual is not None:
        try:
            nat = model.nature(act, model.agent_args(a), actual)
        except ModelError:
            return None
        if not nat:
            return None
        best = max(p for _, p in nat)
        tops = [g for g, p in nat if p == best]
        if a in tops:
            return None
        mine = next((p for g, p in nat if g == a), Fraction(0))
        where = ", ".join(actual.atom_list()) or "{} (no atom true)"
        if tops[0] not in model.oi_class(a):  # the agent sees which it was: a reading
            return f"unlikely in the actual world {where} (there {tops[0].pretty()}: {short(best)}, this one: {short(mine)})"
        return f"went off (in the actual world {where}: {tops[0].pretty()}: {short(best)}, this one: {short(mine)})"
    ws = before.worlds()
    if before.weights is not None:  # every world tied for most likely
        top = before.weights[ws[0]]
        ws = [w for w in ws if before.weights[w] == top]
    else:
        ws = ws[:1]
    found = None
    for w in ws:
        try:
            nat = model.nature(act, model.agent_args(a), w)
        except ModelError:
            return None
        if not nat:
            continue
        best = max(p for _, p in nat)
        tops = [g for g, p in nat if p == best]
        if a in tops:
            return None  # as expected in one of the most likely worlds
        if found is None:
            found = (w, nat, best, tops)
    if found is None:
        return None
    w, nat, best, tops = found
    mine = next((p for g, p in nat if g == a), Fraction(0))
    where = ", ".join(w.atom_list())
    if not act.agent_params:
        return (
            f"disagrees with the most likely world {where} (there {tops[0].pretty()}: {short(best)}, "
            f"this one: {short(mine)})"
        )
    return f"went off (in the most likely world {where}: {tops[0].pretty()}: {short(best)}, this one: {short(mine)})"


noise_of = _noise  # for other stages that judge noise as explanations do


def _segment(
    ex: Explanation, engine: Engine, parse: _Parse, trace: list[C.GroundAction], beliefs: list[Belief], n_ok: int
) -> None:
    """Read the high-level actions off the parse: the segmentations, whether they are unique, and
    the first index that no refinement explains."""
    intents = refinement_intents(engine)
    layers = parse.layers
    k = len(layers) - 1  # actions explained
    if parse.stop is not None and parse.stop < n_ok:
        a = trace[parse.stop]
        ex.unexplained = Failure(
            parse.stop,
            f"no refinement explains {a.pretty()} here: the refinements would "
            f"{_or(parse.expected, 'end the high-level trace here')}",
            "refinement",
            parse.decisions,
        )
    # what happens after the last explained action, before the next one or the end: refinements that
    # end, and high-level actions whose refinement does no action at all
    tail: dict[Config, tuple[Event, ...]] = {}
    finishes: dict[Config, bool] = {}
    if k < len(beliefs):
        for cfg in layers[k]:
            opts, _ = engine.options(cfg, beliefs[k])
            final = [o for o in opts if o.final]
            finishes[cfg] = bool(final)
            chosen = final[0] if final else (opts[0] if opts else None)
            tail[cfg] = chosen.events if chosen is not None else ()
    # enumerate paths backwards, iteratively (traces are long), up to a bound
    paths: list[list[Option]] = []
    limit = MAX_SEGMENTATIONS * 4

    def back(start: Config) -> None:
        # (layer, configuration, length of the path kept, the option from it to the next layer)
        stack: list[tuple[int, Config, int, Option | None]] = [(k, start, 0, None)]
        acc: list[Option] = []
        while stack and len(paths) < limit:
            i, cfg, kept, opt = stack.pop()
            del acc[kept:]
            if opt is not None:
                acc.append(opt)
            if i == 0:
                paths.append(list(reversed(acc)))
                continue
            for prev, o in reversed(layers[i][cfg]):
                assert prev is not None and o is not None
                stack.append((i - 1, prev, len(acc), o))

    counts = _count_paths(layers)
    ex.segmentations = 0
    segsets: list[tuple[tuple[Segment, ...], Config]] = []
    seen: set[object] = set()
    # the readings of a run that can end here come first: they agree with a 'complete' verdict
    for cfg in sorted(layers[k], key=lambda c: not finishes.get(c, False)):
        back_start = len(paths)
        back(cfg)
        for path in paths[back_start:]:
            segs = _segments(path, tail.get(cfg, ()), intents)
            key = tuple((s.hl_action, s.start, s.end, s.complete) for s in segs)
            if key not in seen:
                seen.add(key)
                segsets.append((tuple(segs), cfg))
    ex.segmentations = len(segsets) if sum(counts[-1].values()) <= MAX_SEGMENTATIONS * 4 else sum(counts[-1].values())
    if not segsets:
        return
    best = segsets[0][0]
    ex.segments = list(best)
    ex.alternatives = [list(s) for s, _ in segsets[1:MAX_SEGMENTATIONS]]
    ex.hl_trace = [s.hl_action for s in best if s.complete]
    for s in best:
        for i in range(s.start, min(s.end, len(ex.steps))):
            ex.steps[i].tag = s.hl_action
    if engine.hl_model is not None:
        s_h = engine.hl_initial()
        ex.hl_initial = s_h
        for seg in best:
            if not seg.complete or s_h is None:
                break
            if not engine.hl_poss(seg.hl_action, s_h):
                ex.notes.append(
                    f"{seg.hl_action.pretty()} is not possible at the high level in "
                    f"{', '.join(s_h.atom_list()) or 'the initial state'}"
                )
            s_h = engine.hl_do(seg.hl_action, s_h)
            ex.hl_states.append(s_h)
        _readings(ex, engine, beliefs)


def _readings(ex: Explanation, engine: Engine, beliefs: list[Belief]) -> None:
    """At the end of each complete high-level step: each mapped atom as z_h reads it, as the agent
    believes it and as the actual world has it; a disagreement with the actual world is a misreading,
    explained by the last noisy step before it."""
    mapping = engine.mapping
    if mapping is None or engine.hl_model is None:
        return
    from .verify import _ground_hl_atoms

    model = engine.model
    atoms = _ground_hl_atoms(mapping.high)[:16]
    initial = Belief(frozenset(w for w, _ in model.initial_belief()), None)
    for k, seg in enumerate(ex.segments):
        if not seg.complete or k >= len(ex.hl_states):
            break
        s_h = ex.hl_states[k]
        b = beliefs[seg.end] if seg.end < len(beliefs) else beliefs[-1]
        where = initial if seg.end == 0 else ex.steps[seg.end - 1].worlds if seg.end - 1 < len(ex.steps) else None
        actual = next(iter(where.support)) if where is not None and len(where.support) == 1 else None
        view = View(model, b)
        for f, args in atoms:
            name = f"{f.name}({', '.join(C.format_value(a) for a in args)})" if args else f.name
            entry = mapping.fluents[f.name]
            env = dict(zip(entry.params, args))
            z = args in s_h.ext(f.name)
            deg = view.degree(entry.formula, env)
            degree: Num = (
                deg if isinstance(deg, (Fraction, float)) else (one_of(b.exact) if deg == 1 else zero_of(b.exact))
            )
            truth = model.ev.holds(entry.formula, env, actual) if actual is not None else None
            seg.readings.append(Reading(name, z, degree, truth))
            if truth is not None and truth != z:
                cause, at = _misread_cause(ex, seg.end, z)
                ex.misread.append(Misread(k, seg.hl_action, seg.end - 1, name, z, degree, cause, at))


def _misread_cause(ex: Explanation, end: int, z: bool) -> tuple[str, int | None]:
    """The last noisy step up to ``end``: a reading is a false positive (z_h reads the atom true) or a
    false negative; other noise is named as such."""
    for st in reversed(ex.steps[:end]):
        if st.noise is None:
            continue
        if st.noise.startswith("unlikely"):
            kind = "a false positive" if z else "a false negative"
            return f"the reading at step {st.index} ({st.action.pretty()}) was {kind}", st.index
        return f"step {st.index} ({st.action.pretty()}) went off", st.index
    return "", None


def _count_paths(layers: list[dict[Config, list[tuple[Config | None, Option | None]]]]) -> list[dict[Config, int]]:
    counts: list[dict[Config, int]] = [{c: 1 for c in layers[0]}]
    for layer in layers[1:]:
        prev = counts[-1]
        counts.append({c: sum(prev.get(p, 0) for p, _ in backs if p is not None) for c, backs in layer.items()})
    return counts


def _segments(path: list[Option], tail: tuple[Event, ...], intents: dict[str, list[str]]) -> list[Segment]:
    """The high-level actions along a path of options: each begins and ends by its events; ``tail``
    are the events after the last action (before the next one, or the end of the run)."""
    segs: list[Segment] = []

    def events(evs: tuple[Event, ...], i: int) -> None:
        for e in evs:
            if e.kind == "end" and segs and segs[-1].hl_action == e.hl and not segs[-1].complete:
                segs[-1].complete = True
                segs[-1].end = i
            elif e.kind == "begin":
                segs.append(Segment(e.hl, i, i, False, intents.get(e.hl.pretty(), [])))

    for i, o in enumerate(path):
        events(o.events, i)
        if segs and not segs[-1].complete:
            segs[-1].end = i + 1
    before = len(segs)
    events(tail, len(path))
    # of what begins after the last action, keep only what also ends there (a refinement that does
    # no action); the rest belongs to actions not in the trace
    return segs[:before] + [sg for sg in segs[before:] if sg.complete]
