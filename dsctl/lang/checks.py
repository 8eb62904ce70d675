"""``dsctl check``: every diagnostic of the files given and of the files they name, then what only
the whole set shows (traces against their theory) and what evaluating a theory in the worlds it can reach shows (its model)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from .. import core as C
from ..diagnostics import NOTE, WARNING, Diagnostic
from ..numbers import long_numbers
from ..sources import SourceMap
from . import syntax as S
from .check import check_trace
from .loader import Loader

if TYPE_CHECKING:  # evaluating a theory is the semantics' business: imported only when a check runs
    from ..semantics.model import Model


def trace_checks(loader: Loader) -> list[Diagnostic]:
    """The traces among the loaded files, checked against the theory they are about when the other
    files name exactly one (the low-level theory of a mapping, a program's theory, or a theory);
    otherwise a note that only their syntax was checked."""
    traces = [loader.files[k] for k in loader.order if loader.files[k].kind == "trace" and loader.files[k].syntax]
    if not traces:
        return []
    theories: list[C.TheoryDef] = []
    for k in loader.order:
        d = loader.files[k].definition
        th = (
            d.low
            if isinstance(d, C.MappingDef)
            else (d.mapping.low if d.mapping is not None else d.theory)
            if isinstance(d, C.ProgramDef)
            else d
            if isinstance(d, C.TheoryDef)
            else None
        )
        if th is not None and all(th is not t for t in theories):
            theories.append(th)
    # a theory that another one refines to (a mapping's high-level theory) is not the traces' theory
    maps = [d for d in (loader.files[k].definition for k in loader.order) if isinstance(d, C.MappingDef)]
    highs = {id(m.high) for m in maps}
    lows = [t for t in theories if id(t) not in highs]
    out: list[Diagnostic] = []
    for t in traces:
        assert isinstance(t.syntax, S.TraceFile)
        if len(lows) == 1:
            _, diags = check_trace(t.syntax, lows[0])
            out.extend(diags)
        else:
            why = "no theory was given" if not lows else f"{len(lows)} theories were given"
            out.append(
                Diagnostic(
                    NOTE,
                    "N001",
                    f"{t.path}: only its syntax was checked ({why}): a trace does not name its theory",
                    None,
                    (),
                    f"give its theory or program too: dsctl check THEORY.bat {t.path}",
                    (),
                )
            )
    return out


MAX_WORLDS = 10_000  # the worlds ``dsctl check`` evaluates the axioms in (--max-worlds)
MAX_INSTANCES = 5_000  # the agent's instances of the actions it tries in each world
MAX_TRIES = 100_000  # worlds times the instances tried in each: fewer worlds when each has many


def model_checks(
    theory: C.TheoryDef,
    max_instances: int = MAX_INSTANCES,
    *,
    max_worlds: int = MAX_WORLDS,
    progress: Callable[[int, int], None] | None = None,
) -> list[Diagnostic]:
    """What evaluating a theory in every world reachable from its initial ones shows: initial
    alternatives that are not true in their closed-world reading, likelihood and oi axioms that
    define no unique value, likelihoods that do not sum to 1, effects that leave a sort. Each
    problem once (by code and place).

    Reachable: by any of the agent's instances of an action (at most ``max_instances`` over all
    actions) with every possible instance of nature's arguments of positive likelihood, whatever
    the program. Breadth-first from the initial worlds, visiting at most ``max_worlds`` (initial
    ones included; fewer when the instances to try in each times the worlds pass MAX_TRIES), so
    the bound cuts the farthest; when it does, a warning (W901) says how far the check went. An
    error in a world away from the initial ones names the actions that reach it; an effect that
    leaves its sort there is a warning (W713), since the program may never go there.
    ``progress`` is told the worlds visited and the depth now and then."""
    import itertools
    from collections import deque

    from ..diagnostics import ModelError, warning
    from ..semantics.initial import initial_count, iter_initial
    from ..semantics.model import Model, model_error_with
    from ..semantics.world import World

    out: list[Diagnostic] = []
    seen: set[tuple[str, object]] = set()

    def note(exc: ModelError) -> None:
        for d in exc.diagnostics:
            key = (d.code, d.span)
            if key not in seen:
                seen.add(key)
                out.append(d)

    tries: list[tuple[C.ActionSig, tuple[C.Value, ...]]] = []
    for act in theory.actions.values():
        doms = [p.sort.values if p.sort.finite else () for p in act.agent_params]
        tries.extend(
            (act, tuple(args)) for args in itertools.islice(itertools.product(*doms), max_instances - len(tries))
        )
    # the worlds visited: --max-worlds, and fewer when each has many actions to try (MAX_TRIES in all)
    limit = min(max_worlds, max(1, MAX_TRIES // max(1, len(tries))))
    bound = (
        f"--max-worlds {max_worlds}"
        if limit == max_worlds
        else f"{len(tries)} instance{'' if len(tries) == 1 else 's'} of the actions to try in each"
    )
    model = Model(theory)
    if progress is not None:  # (the initial worlds built, as worlds at depth 0)
        model.progress = lambda n: progress(n, 0)
    described = initial_count(theory)
    try:
        if described <= limit:
            model.bound_initial(limit, "--max-worlds")
            worlds = [w for w, _ in model.initial_belief()]
        else:  # the first --max-worlds of them, as described (their weights are not needed)
            firsts: dict[World, None] = {}
            for _, w, weight in iter_initial(model):
                if weight > 0:
                    firsts[w] = None
                if len(firsts) >= limit:
                    break
            worlds = list(firsts)
    except ModelError as exc:
        note(exc)
        return out
    if described <= limit:
        out.extend(_initial_weights_check(theory, model))
    # breadth-first over the worlds; each remembers how it was reached (for the errors' context)
    how: dict[World, tuple[World, C.GroundAction] | None] = dict.fromkeys(worlds)
    queue = deque((w, 0) for w in worlds)
    cut = described > limit  # worlds left out: initial ones, or successors beyond the bound
    complete: int | None = None  # with a cut: the depth up to which every world was visited

    def located(exc: ModelError, w: World) -> ModelError:
        """The error with the actions that reach ``w``; an effect that leaves its sort away from the
        initial worlds is a warning (W713): whether a run gets there depends on the program."""
        if how.get(w) is None:
            return exc
        exc = model_error_with(exc, reached(w))
        return ModelError(
            [
                Diagnostic(
                    WARNING,
                    "W713",
                    d.message,
                    d.span,
                    d.notes + ("a run that gets there stops with error E713",),
                    d.hint,
                    d.context,
                )
                if d.code == "E713"
                else d
                for d in exc.diagnostics
            ]
        )

    def reached(w: World) -> str:
        path: list[str] = []
        at = how.get(w)
        while at is not None:
            path.append(at[1].pretty())
            at = how.get(at[0])
        counted = ((a, sum(1 for _ in g)) for a, g in itertools.groupby(reversed(path)))
        shown = ", ".join(a if n == 1 else f"{a} ({n} times)" for a, n in counted)  # move(1) (3 times)
        return f"reached from an initial world by {shown}"

    visited = 0
    while queue:
        w, depth = queue.popleft()
        visited += 1
        if progress is not None and visited % 64 == 0:
            progress(visited, depth)
        for act, args in tries:
            try:
                nat = model.nature(act, args, w)
            except ModelError as exc:
                note(located(exc, w))
                continue
            for g, _ in nat:
                try:
                    w2 = model.do(g, w)
                except ModelError as exc:
                    note(located(exc, w))
                    continue
                if w2 in how:
                    continue
                if len(how) >= limit:
                    if not cut:
                        cut, complete = True, depth
                    continue
                how[w2] = (w, g)
                queue.append((w2, depth + 1))
    if cut:
        out.append(
            warning(
                "W901",
                f"the axioms were evaluated in {visited} world{'' if visited == 1 else 's'} only "
                f"({bound}): "
                + (
                    f"the first {len(worlds)} of the {described} initial worlds"
                    if described > limit
                    else "the initial worlds, not all of those one action away"
                    if complete == 0
                    else f"every world up to {complete} action{'' if complete == 1 else 's'} from the initial ones, "
                    "not all of those farther away"
                ),
                theory.initial[0].span if theory.initial else None,
                hint="raise --max-worlds to check more of them"
                if limit == max_worlds
                else f"check tries at most {MAX_TRIES} instances of the actions in all the worlds together",
            )
        )
    if theory.oi is not None:
        try:
            ground = model.all_ground_actions()
            if len(ground) <= 400:
                for g in ground:
                    model.oi_class(g)
        except ModelError as exc:
            note(exc)
    return out


def _initial_weights_check(theory: C.TheoryDef, model: Model) -> list[Diagnostic]:
    """A warning when initial weights are written but do not sum to 1: say how they are read."""
    from ..diagnostics import warning
    from ..numbers import ZERO, Rational, rational

    if not any(alt.weight is not None for alt in theory.initial):
        return []  # no weights written: the alternatives are equally likely, as documented
    raw = model.initial_weights()
    total = sum(raw.values(), ZERO)
    if total == 1:
        return []
    written = []
    for alt in theory.initial:
        if alt.weight is not None and not alt.generators:
            v = model.ev.ev(alt.weight, {}, model.empty_world)
            if isinstance(v, (int, Rational)) and not isinstance(v, bool):
                written.append(f"{C.format_value(v)} as {C.format_value(rational(v) / total)}")
    read = ", ".join(written[:6]) + (", ..." if len(written) > 6 else "") if written else "normalised"
    return [
        warning(
            "W310",
            f"the initial weights sum to {C.format_value(total)}, not 1",
            theory.initial[0].span,
            notes=(f"they are read as relative weights, each divided by their sum: {read}",),
            hint="write weights that sum to 1 to say so, or 'uniform {...}' for equally likely worlds",
        )
    ]


def check_paths(
    paths: list[str],
    *,
    deep: bool = True,
    free_vars: str = "forall",
    sources: SourceMap | None = None,
    max_worlds: int = MAX_WORLDS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[Loader, list[Diagnostic]]:
    """``dsctl check``: every diagnostic of the files and of the files they name (``max_worlds``,
    ``progress``: see :func:`model_checks`)."""
    with long_numbers():
        return _check_paths(paths, deep, free_vars, sources, max_worlds, progress)


def _check_paths(
    paths: list[str],
    deep: bool,
    free_vars: str,
    sources: SourceMap | None,
    max_worlds: int,
    progress: Callable[[int, int], None] | None,
) -> tuple[Loader, list[Diagnostic]]:
    loader = Loader(free_vars, sources)
    for p in paths:
        loader.load(p)
    diags = loader.diagnostics()
    if not any(d.is_error for d in diags):
        diags.extend(trace_checks(loader))
    if deep:
        for key in loader.order:
            ld = loader.files[key]
            if ld.theory is not None:
                diags.extend(model_checks(ld.theory, max_worlds=max_worlds, progress=progress))
    return loader, diags
