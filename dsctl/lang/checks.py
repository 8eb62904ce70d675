"""``dsctl check``: every diagnostic of the files given and of the files they name, then what only
the whole set shows (traces against their theory) and what evaluating a theory shows (its model)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import core as C
from ..diagnostics import NOTE, Diagnostic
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


def model_checks(theory: C.TheoryDef, max_instances: int = 5000) -> list[Diagnostic]:
    """What evaluating a theory in its initial worlds shows: initial alternatives that are not true in
    their closed-world reading, likelihood and oi axioms that define no unique value, likelihoods
    that do not sum to 1, effects that leave a sort. Each problem once (by code and place)."""
    import itertools

    from ..diagnostics import ModelError
    from ..semantics.model import Model

    out: list[Diagnostic] = []
    seen: set[tuple[str, object]] = set()

    def note(exc: ModelError) -> None:
        for d in exc.diagnostics:
            key = (d.code, d.span)
            if key not in seen:
                seen.add(key)
                out.append(d)

    model = Model(theory)
    try:
        worlds = [w for w, _ in model.initial_belief()]
    except ModelError as exc:
        note(exc)
        return out
    out.extend(_initial_weights_check(theory, model))
    budget = max_instances
    for act in theory.actions.values():
        doms = [p.sort.values if p.sort.finite else () for p in act.agent_params]
        for args in itertools.islice(itertools.product(*doms), budget):
            budget -= 1
            for w in worlds:
                try:
                    nat = model.nature(act, tuple(args), w)
                    for g, _ in nat:
                        model.do(g, w)
                except ModelError as exc:
                    note(exc)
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
    paths: list[str], *, deep: bool = True, free_vars: str = "forall", sources: SourceMap | None = None
) -> tuple[Loader, list[Diagnostic]]:
    """``dsctl check``: every diagnostic of the files and of the files they name."""
    with long_numbers():
        return _check_paths(paths, deep, free_vars, sources)


def _check_paths(
    paths: list[str], deep: bool, free_vars: str, sources: SourceMap | None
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
                diags.extend(model_checks(ld.theory))
    return loader, diags
