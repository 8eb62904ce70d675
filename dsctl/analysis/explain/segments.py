"""The high-level reading of a low-level trace through a mapping: the refinements it is cut into
(every segmentation, up to a bound), what each refinement runs until, and at the end of each
high-level step the mapped atoms as z_h reads them, as the agent believes them and as the actual
world has them (a disagreement is a misreading, caused by the last noisy step)."""

from __future__ import annotations

import itertools
from typing import assert_never

from ... import core as C
from ...diagnostics import ModelError
from ...numbers import Rational, one_of, zero_of
from ...semantics.belief import Belief, View
from ...semantics.engine import Engine
from ...semantics.machine import Config, Event, Option
from ...semantics.model import Model
from ...sources import SourceMap
from .parse import Layer, TraceParse
from .reasons import Num, cond_text
from .result import Explanation, Failure, HLBlocked, Misread, MisreadCause, Reading, Segment

MAX_SEGMENTATIONS = 10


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


def read_segments(
    ex: Explanation, engine: Engine, parse: TraceParse, trace: list[C.GroundAction], beliefs: list[Belief], n_ok: int
) -> None:
    """Read the high-level actions off the parse: the segmentations, whether they are unique, and
    the first index that no refinement explains."""
    intents = refinement_intents(engine)
    layers = parse.layers
    k = len(layers) - 1  # actions explained
    if parse.stop is not None and parse.stop < n_ok:
        a = trace[parse.stop]
        ex.unexplained = Failure(
            parse.stop, "refinement", a, instead=list(parse.expected), decisions=list(parse.decisions)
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
        for k, seg in enumerate(best):
            if s_h is None:
                break
            if ex.hl_blocked is None and not engine.hl_poss(seg.hl_action, s_h):
                ex.hl_blocked = HLBlocked(k, seg.hl_action, s_h, seg.complete)
                ex.notes.append(ex.hl_blocked.describe())
            if not seg.complete:
                break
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
    from ..misread import mapped_atoms

    model = engine.model
    atoms = mapped_atoms(mapping, 16)
    initial = Belief(frozenset(w for w, _ in model.initial_belief()), None)
    for k, seg in enumerate(ex.segments):
        if not seg.complete or k >= len(ex.hl_states):
            break
        s_h = ex.hl_states[k]
        b = beliefs[seg.end] if seg.end < len(beliefs) else beliefs[-1]
        where = initial if seg.end == 0 else ex.steps[seg.end - 1].worlds if seg.end - 1 < len(ex.steps) else None
        actual = next(iter(where.support)) if where is not None and len(where.support) == 1 else None
        view = View(model, b)
        for atom in atoms:
            name = atom.name
            z = atom.reads(s_h)
            deg = view.degree(atom.formula, atom.env)
            degree: Num = (
                deg if isinstance(deg, (Rational, float)) else (one_of(b.exact) if deg == 1 else zero_of(b.exact))
            )
            truth = atom.actual(model, actual) if actual is not None else None
            seg.readings.append(Reading(name, z, degree, truth))
            if truth is not None and truth != z:
                cause, at = _misread_cause(ex, seg.end, z)
                ex.misread.append(
                    Misread(
                        k, seg.hl_action, seg.end - 1, name, z, degree, cause, at,
                        ex.steps[at].action if at is not None else None,
                    )
                )  # fmt: skip


def _misread_cause(ex: Explanation, end: int, z: bool) -> tuple[MisreadCause | None, int | None]:
    """The last noisy step up to ``end``: a reading is a false positive (z_h reads the atom true) or a
    false negative; other noise went off."""
    for st in reversed(ex.steps[:end]):
        if st.noise is None:
            continue
        if st.noise.kind == "unlikely":
            return ("false positive" if z else "false negative"), st.index
        return "went off", st.index
    return None, None


def _count_paths(layers: list[Layer]) -> list[dict[Config, int]]:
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
