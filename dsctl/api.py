"""dsctl as a library: load files, progress beliefs, sample, analyse exactly, explain and verify.

>>> from dsctl import api            # run from the repository's top folder
>>> prog = api.load_program("domains/robot/robot.golog")
>>> engine = api.Engine(prog)                      # floats; Engine(prog, exact=True) for rationals
>>> chain = api.explore(engine)
>>> an = api.analyse(chain)
>>> round(an.expected_actions, 4)
17.9007

Beliefs by hand:

>>> model = api.Model(prog.theory)
>>> b = api.Belief.initial(model, exact=True)
>>> b = b.progress(model, model.ground_named("move", (-1, -1)))
>>> {str(w): str(p) for w, p in b.rows()}
{'{Loc(2)}': '3/5', '{Loc(1)}': '1/5', '{Loc(3)}': '1/5'}

A chain that never closes (a belief-threshold loop), explored most probable state first until the
unexplored probability is below epsilon, with an outcome query:

>>> retry = api.load_program("domains/gripper/retry.golog")
>>> chain = api.explore(api.Engine(retry, exact=True), order=api.BestFirst(1e-10))
>>> an = api.analyse(chain, queries=(api.parse_query("Holding", retry.theory),))
>>> an.unexplored < 1e-10, float(an.expected_at_least) <= 980 / 369
(True, True)
>>> round(float(an.queries[0].probability), 4)   # 40/41: the runs that end really holding
0.9756

Everything raises :class:`dsctl.errors.DsctlError` (with ``.diagnostics``) for bad input or a model
that breaks a rule of the semantics.
"""

from __future__ import annotations

import random
from pathlib import Path

from . import core
from .analysis.chain import Chain, explore
from .analysis.explain import Explanation, any_refinement, explain_trace
from .analysis.frontier import BestFirst, BreadthFirst
from .analysis.queries import parse_query
from .analysis.sampling import Run, SampleSummary, sample_many, sample_run
from .analysis.statistics import Analysis, analyse
from .analysis.verify import Verification, verify_mapping
from .core import GroundAction, MappingDef, ProgramDef, TheoryDef
from .diagnostics import Diagnostic, DsctlError, InputError, ModelError, format_diagnostic
from .lang.loader import Loader, check_paths, load_trace
from .semantics.belief import Belief, View
from .semantics.engine import Engine
from .semantics.model import Model
from .semantics.world import World

__all__ = [
    "Analysis",
    "Belief",
    "BestFirst",
    "BreadthFirst",
    "Chain",
    "Diagnostic",
    "DsctlError",
    "Engine",
    "Explanation",
    "GroundAction",
    "InputError",
    "MappingDef",
    "Model",
    "ModelError",
    "ProgramDef",
    "Run",
    "SampleSummary",
    "TheoryDef",
    "Verification",
    "View",
    "World",
    "analyse",
    "parse_query",
    "any_refinement",
    "check",
    "core",
    "explain",
    "explore",
    "format_diagnostic",
    "load_mapping",
    "load_program",
    "load_theory",
    "run",
    "sample_many",
    "sample_run",
    "verify_mapping",
]


_SHARED: dict[str, Loader] = {}  # one per reading of free variables, replaced when a file it read changes


def _loader(loader: Loader | None, free_vars: str) -> Loader:
    if loader is not None:
        return loader
    shared = _SHARED.get(free_vars)
    if shared is None or not shared.current():
        shared = _SHARED[free_vars] = Loader(free_vars)
    return shared


def load_program(path: str | Path, free_vars: str = "forall", loader: Loader | None = None) -> ProgramDef:
    """A checked .golog file, with the theory (and mapping) it names.

    Files are read once per loader (by default one shared loader, replaced as soon as a file it read
    has changed), so that a program and a mapping loaded one after the other share their theories;
    pass ``loader=Loader()`` to read files afresh."""
    return _loader(loader, free_vars).program(path)


def load_mapping(path: str | Path, free_vars: str = "forall", loader: Loader | None = None) -> MappingDef:
    return _loader(loader, free_vars).mapping(path)


def load_theory(path: str | Path, free_vars: str = "forall", loader: Loader | None = None) -> TheoryDef:
    return _loader(loader, free_vars).theory(path)


def check(*paths: str | Path) -> list[Diagnostic]:
    """Every diagnostic ``dsctl check`` reports for the files."""
    return check_paths([str(p) for p in paths])[1]


def run(program: ProgramDef, seed: int | None = None, **kw: object) -> Run:
    """One sampled run (see :func:`dsctl.semantics.sampling.sample_run` for the options)."""
    return sample_run(Engine(program), random.Random(seed), **kw)  # type: ignore[arg-type]


def explain(
    trace: str, program: ProgramDef | None = None, mapping: MappingDef | None = None, exact: bool = False
) -> Explanation:
    """Explain a trace (text in the paper's notation, or a file path) against a program and/or mapping."""
    from .diagnostics import error

    if program is None and mapping is None:
        raise InputError(error("E011", "explain needs a program, a mapping, or both"))
    low = (
        program.mapping.low
        if program is not None and program.mapping is not None
        else program.theory
        if program is not None
        else mapping.low  # type: ignore[union-attr]
    )
    if mapping is not None and mapping.low is not low:
        raise InputError(
            error(
                "E312",
                f"the mapping {mapping.path} is not over the program's theory {low.path}",
                hint="load the program and the mapping with the same Loader",
            )
        )
    model = Model(low)
    engine = Engine(program, exact=exact, representation="beliefs", model=model) if program is not None else None
    segmenter = None
    if mapping is not None and (engine is None or engine.mapping is None):
        segmenter = Engine(any_refinement(mapping), exact=exact, representation="beliefs", model=model)
    steps = load_trace(trace, low)
    return explain_trace([model.ground(a, args) for a, args in steps], engine=engine, segmenter=segmenter, model=model)
