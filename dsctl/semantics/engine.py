"""A program on its model: the step function that sampling, exact analysis and explanation share.

A state of a run is (program configuration, true world, belief). From a state the agent has options
(``Machine.options``, decided against the belief); nature then picks the instance of the chosen
action in the true world with its likelihood. Options and belief progressions are remembered, so
that revisiting a state costs a dictionary lookup.
"""

from __future__ import annotations

import bisect
import random
from dataclasses import dataclass

from .. import core as C
from ..diagnostics import ModelError, error
from ..numbers import Rational
from ..sources import SourceMap
from .belief import Belief, View
from .compile import CompiledView, Tables
from .ground import GroundModel
from .machine import Blocked, Config, Event, Machine, Option
from .model import Model, model_error_with
from .world import World


@dataclass(frozen=True)
class Representation:
    """How beliefs are kept: with exact or float weights, or as their support only."""

    name: str  # "support" | "beliefs"
    exact: bool

    @property
    def support_only(self) -> bool:
        return self.name == "support"


class Engine:
    """Compiles a program (refined through its mapping when it has one) and runs its steps."""

    def __init__(
        self,
        program: C.ProgramDef,
        *,
        refine: bool = True,
        exact: bool = False,
        representation: str = "auto",
        max_depth: int = 64,
        model: Model | None = None,
        reference: bool = False,
    ):
        self.program = program
        self.sources = program.sources  # the texts the program was read from, for quoting its conditions
        self.machine = Machine(program, refine=refine, max_depth=max_depth)
        if model is not None and model.theory is not self.machine.theory:
            raise ValueError("the model is of another theory")
        # the grounded model and compiled conditions, or (``reference``) the general evaluator they
        # are tested against
        self.reference = reference
        make = Model if reference else GroundModel
        self.model = model or make(self.machine.theory)
        self.mapping = self.machine.mapping
        self.hl_model = make(self.mapping.high) if self.mapping is not None else None
        self.tables = None if reference else Tables(self.model)
        self.exact = exact
        if representation == "auto":
            # the support abstraction is exact for a program without choices whose conditions are
            # Know-based; the agent's choices may depend on its whole belief, weights included
            exact_support = self.machine.support_decidable and not self.machine.has_choices
            representation = "support" if exact_support else "beliefs"
        if representation == "support" and not self.machine.support_decidable:
            raise ModelError(
                error(
                    "E740",
                    "the support abstraction is not exact for this program: a condition compares a degree of "
                    "belief with a threshold other than 0 or 1, or uses E(...)",
                    None,
                )
            )
        if representation == "support" and self.machine.has_choices:
            raise ModelError(
                error(
                    "E740",
                    "the support abstraction cannot give the minimum and maximum over the agent's choices: "
                    "the agent chooses by its belief, weights included",
                    None,
                    hint="use --representation beliefs",
                )
            )
        self.rep = Representation(representation, exact)
        # With choices, exact analysis keeps the weights (the agent chooses by them) only as long as a
        # choice may still come; after the last one, the support is all the conditions need.
        self.hybrid = representation == "beliefs" and self.machine.has_choices and self.machine.support_decidable
        if representation == "support":
            self.rep_reason = "exact here: every condition depends only on which worlds are possible"
        elif self.machine.has_choices:
            self.rep_reason = (
                "the program has choices, which the agent makes by its whole belief; after its last "
                "choice, the possible worlds are enough"
                if self.hybrid
                else "the program has choices, which the agent makes by its whole belief"
            )
        elif not self.machine.support_decidable:
            self.rep_reason = "a condition compares degrees of belief"
        else:
            self.rep_reason = "as asked"
        self._options: dict[tuple[Config, object], tuple[list[Option], list[Blocked]]] = {}
        self._progress: dict[tuple[object, C.GroundAction], Belief] = {}
        # (keyed by identity, with the object kept so that the identity is never reused)
        self._cumulative: dict[int, tuple[object, list[float]]] = {}
        self._described: dict[int, tuple[Option, str]] = {}
        self._initial: dict[bool, Belief] = {}

    # ------------------------------------------------------------ beliefs

    def initial_belief(self, support_only: bool | None = None) -> Belief:
        so = self.rep.support_only if support_only is None else support_only
        got = self._initial.get(so)
        if got is None:
            got = self._initial[so] = Belief.initial(self.model, exact=self.exact, support_only=so)
        return got

    def initial_worlds(self) -> list[tuple[World, Rational]]:
        return self.model.initial_belief()

    def progress(self, b: Belief, a: C.GroundAction) -> Belief:
        key = (b.key(), a)
        got = self._progress.get(key)
        if got is None:
            got = b.progress(self.model, a)
            if len(self._progress) < 2_000_000:
                self._progress[key] = got
        return got

    def successor_belief(self, b: Belief, a: C.GroundAction, step: int, keep_weights: bool) -> Belief:
        """The belief after ``a`` as an exploration keeps it: progressed (a model error names the
        step), and without its weights unless ``keep_weights`` (the support abstraction)."""
        try:
            b2 = self.progress(b, a)
        except ModelError as exc:
            raise with_step(exc, step, a.pretty()) from None
        if not keep_weights and b2.weights is not None:
            b2 = Belief(b2.support, None)
        return b2

    def view(self, b: Belief) -> View:
        if self.tables is None:
            return View(self.model, b)
        return CompiledView(self.model, b, self.tables)

    # ------------------------------------------------------------ steps

    def options(self, config: Config, b: Belief) -> tuple[list[Option], list[Blocked]]:
        # Options depend on the belief only through the conditions: with support-decidable
        # conditions the support is the whole key.
        bkey = b.support if self.machine.support_decidable else b.key()
        key = (config, bkey)
        got = self._options.get(key)
        if got is None:
            got = self.machine.options(config, self.view(b))
            if len(self._options) < 2_000_000:
                self._options[key] = got
        return got

    def nature(self, option: Option, w: World) -> tuple[tuple[C.GroundAction, Rational], ...]:
        assert option.action is not None
        return self.model.nature(option.action, option.args, w)

    def draw_nature(
        self, nat: tuple[tuple[C.GroundAction, Rational], ...], rng: random.Random
    ) -> tuple[C.GroundAction, Rational]:
        """Nature's pick among ``nat`` for a uniform draw of ``rng``: the first instance whose
        cumulative likelihood (added up in floats, in order) exceeds it, else the last."""
        cum = self._cumulative.get(id(nat))
        if cum is None or cum[0] is not nat:
            acc = 0.0
            sums = []
            for _, p in nat:
                acc += float(p)
                sums.append(acc)
            cum = self._cumulative[id(nat)] = (nat, sums)
        i = bisect.bisect_right(cum[1], rng.random())
        return nat[min(i, len(nat) - 1)]

    def describe(self, option: Option) -> str:
        got = self._described.get(id(option))
        if got is None or got[0] is not option:
            got = self._described[id(option)] = (option, option.describe())
        return got[1]

    def hl_initial(self) -> World | None:
        if self.hl_model is None:
            return None
        b0 = self.hl_model.initial_belief()
        if len(b0) != 1:
            raise ModelError(
                error(
                    "E741",
                    "the high-level theory must have exactly one initial world",
                    self.hl_model.theory.initial[0].span if self.hl_model.theory.initial else None,
                )
            )
        return b0[0][0]

    def hl_do(self, hl: C.GroundAction, s: World) -> World:
        assert self.hl_model is not None
        g = self.hl_model.ground_named(hl.name, hl.args)
        return self.hl_model.do(g, s)

    def hl_poss(self, hl: C.GroundAction, s: World) -> bool:
        assert self.hl_model is not None
        return self.hl_model.poss(self.hl_model.ground_named(hl.name, hl.args), s)

    def parse_world(self, text: str, sources: SourceMap | None = None) -> World:
        """A world given by the user as its true atoms: ``Loc(4)`` or ``Loc(4), Door(open)``; its text
        goes into ``sources``."""
        from ..lang import syntax as S
        from ..lang.parse import parse_text

        res = parse_text(text, "trace", "<world>", sources)
        if res.tree is None or not isinstance(res.tree, S.TraceFile):
            raise ModelError(res.diagnostics or [error("E742", f"cannot read the world {text!r}")])
        atoms = []
        th = self.model.theory
        for a in res.tree.actions:
            f = th.fluents.get(a.name)
            if f is None:
                raise ModelError(error("E742", f"unknown fluent '{a.name}' in the world {text!r}"))
            want = f.arity + (1 if f.functional else 0)
            if len(a.args) != want:
                raise ModelError(error("E742", f"{a.name} takes {want} argument(s) in a world, got {len(a.args)}"))
            sorts = list(f.params) + ([f.result] if f.result is not None else [])
            for v, srt in zip(a.args, sorts):
                if v not in srt:
                    raise ModelError(
                        error(
                            "E742",
                            f"{C.format_value(v)} is not a value of {srt.describe()} "
                            f"(in {a.name} of the world {text!r})",
                        )
                    )
            atoms.append((a.name, tuple(a.args)))
        return self.model.world(atoms)


def with_step(exc: ModelError, index: int, action: str | None = None, of: str = "run") -> ModelError:
    where = f"at step {index} of the {of}" + (f", doing {action}" if action else "")
    return model_error_with(exc, where)


__all__ = ["Engine", "Representation", "Event", "Option", "Blocked", "with_step"]
