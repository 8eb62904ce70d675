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
from .analysis import chain as _chain
from .analysis import sampling as _sampling
from .analysis import statistics as _statistics
from .analysis.chain import Chain
from .analysis.explain import Explanation, any_refinement, explain_trace
from .analysis.frontier import BestFirst, BreadthFirst
from .analysis.properties import PropertyResult
from .analysis.queries import parse_query
from .analysis.sampling import Run, SampleSummary
from .analysis.statistics import Analysis
from .analysis.verify import Verification, verify_mapping
from .core import GroundAction, MappingDef, ProgramDef, TheoryDef
from .diagnostics import Diagnostic, DsctlError, InputError, ModelError, format_diagnostic
from .lang.checks import check_paths
from .lang.loader import Loader, load_trace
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
    "check_properties",
    "parse_query",
    "any_refinement",
    "check",
    "core",
    "explain",
    "engine",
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
    """A checked .map file, with its high- and low-level theories (see :func:`load_program` on loaders)."""
    return _loader(loader, free_vars).mapping(path)


def load_theory(path: str | Path, free_vars: str = "forall", loader: Loader | None = None) -> TheoryDef:
    """A checked .bat file (see :func:`load_program` on loaders)."""
    return _loader(loader, free_vars).theory(path)


def engine(program: ProgramDef | Engine, **options: object) -> Engine:
    """The engine that runs ``program`` (what :func:`load_program` returns); an engine is passed
    through unchanged. ``options`` go to :class:`Engine` (``exact``, ``representation``, ``refine``).
    Every function below that runs a program takes either."""
    if isinstance(program, Engine):
        if options:
            raise TypeError(f"engine options {sorted(options)} given with a ready engine: give them to Engine()")
        return program
    if not isinstance(program, ProgramDef):
        raise TypeError(
            f"expected a program (what api.load_program returns) or an Engine, got {type(program).__name__}"
        )
    return Engine(program, **options)  # type: ignore[arg-type]


def check(*paths: str | Path) -> list[Diagnostic]:
    """Every diagnostic ``dsctl check`` reports for the files."""
    return check_paths([str(p) for p in paths])[1]


def run(program: ProgramDef | Engine, seed: int | None = None, **kw: object) -> Run:
    """One sampled run of ``program``, seeded; ``kw``: ``world`` (the true initial world, default drawn
    from the initial belief), ``strategy`` ("random", "first", "last"), ``max_actions``."""
    return _sampling.sample_run(engine(program), random.Random(seed), **kw)  # type: ignore[arg-type]


def sample_run(program: ProgramDef | Engine, rng: random.Random | None = None, **kw: object) -> Run:
    """One sampled run with the random generator ``rng`` (see :func:`run`)."""
    return _sampling.sample_run(engine(program), rng or random.Random(), **kw)  # type: ignore[arg-type]


def sample_many(program: ProgramDef | Engine, n: int, seed: int | None = None, **kw: object) -> SampleSummary:
    """``n`` sampled runs of ``program`` aggregated: outcomes, lengths, the most frequent traces; ``kw``
    as for :func:`run`, and ``progress`` (called with the number of runs done)."""
    return _sampling.sample_many(engine(program), n, seed, **kw)  # type: ignore[arg-type]


EPSILON = 1e-10  # as ``dsctl run --enumerate --epsilon`` and ``dsctl export --epsilon``


def explore(program: ProgramDef | Engine, *, epsilon: float = EPSILON, **kw: object) -> Chain:
    """The Markov chain (a decision process if the program has choices) of every run of ``program``,
    breadth-first (as ``dsctl export``), stopping once the probability of reaching the states not yet
    expanded is proven below ``epsilon`` (a chain that closes is explored whole; one that never closes,
    a belief-threshold loop, is cut there: its ``frontier`` is the unexplored part); ``kw``:
    ``max_states``, ``max_actions``, ``progress``, ``order`` (a frontier policy with its own stopping
    rule, instead of ``epsilon``'s)."""
    if "order" not in kw:
        kw["order"] = BreadthFirst(epsilon)
    return _chain.explore(engine(program), **kw)  # type: ignore[arg-type]


def analyse(what: ProgramDef | Engine | Chain, *, epsilon: float = EPSILON, **kw: object) -> Analysis:
    """The exact analysis (``dsctl run --enumerate``) of a program, an engine or an explored chain:
    termination and stuck probabilities, expected length, length distribution, the most likely traces;
    a program or engine is explored most probable state first until the unexplored probability is
    proven below ``epsilon`` (as ``run --enumerate --epsilon``; the values are then intervals);
    ``kw``: ``top``, ``max_length``, ``queries``."""
    chain = what if isinstance(what, Chain) else explore(what, order=BestFirst(epsilon))
    return _statistics.analyse(chain, **kw)  # type: ignore[arg-type]


def check_properties(what: ProgramDef | Chain, *properties: str, **kw: object) -> list[PropertyResult]:
    """Temporal properties (``dsctl check-property``) of a program or of its explored chain: each
    text in PRISM's syntax around dsctl's formulas, e.g. ``"P=? [ F (~Holding & B(Holding) >= 0.9) ]"``;
    ``kw`` as for :func:`Engine` (``exact``) when ``what`` is a program, which is then explored
    most probable state first to the default ``--epsilon``, with beliefs with weights when a
    property needs them. A chain given must keep its weights where a property reads a degree of
    belief (``explore(..., keep_weights=True)``).

    >>> grasp = load_program("domains/gripper/grasp.golog")
    >>> [str(r.value) for r in check_properties(grasp, "P=? [ F Holding ]", "R=? [ C<=1 ]", exact=True)]
    ['4/5', '1']
    """
    from .analysis import properties as _properties

    chain = what if isinstance(what, Chain) else None
    prog = chain.engine.program if chain is not None else what
    assert isinstance(prog, ProgramDef)
    low = prog.mapping.low if prog.mapping is not None else prog.theory
    parsed = [_properties.parse(t, low, prog.mapping, f"<property {k}>") for k, t in enumerate(properties, 1)]
    if chain is None:
        weights = any(p.needs_weights for p in parsed)
        eng = Engine(prog, representation="beliefs" if weights else "auto", **kw)  # type: ignore[arg-type]
        chain = _chain.explore(eng, order=BestFirst(1e-10), keep_weights=weights)
    return _properties.check(chain, parsed)


def explain(
    trace: str, program: ProgramDef | None = None, mapping: MappingDef | None = None, exact: bool = False
) -> Explanation:
    """Explain a trace (text in the paper's notation, or a file path) against a program and/or mapping
    (what :func:`load_program` and :func:`load_mapping` return): its verdict, beliefs, noise and
    high-level reading, as ``dsctl explain trace`` prints it."""
    if program is not None and not isinstance(program, ProgramDef):
        raise TypeError(f"expected a program (what api.load_program returns), got {type(program).__name__}")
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
