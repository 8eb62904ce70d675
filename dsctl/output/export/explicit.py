"""The explicit-state form PRISM and DRN are written from: every state with at least one choice,
each choice with its merged outcomes and its reward; the numbers as the tools read them back
exactly; the labels."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Union

from ...diagnostics import printable
from ...numbers import RATIONALS, Rational, fraction_text, one_of, rational

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain
    from ...analysis.markov import MDP


Num = Union[Rational, float, int]


LABELS = ("terminated", "stuck", "diverged", "unexplored")
REWARD = "actions"


# ---------------------------------------------------------------- numbers


def number(x: Num) -> str:
    """A probability or reward as PRISM and Storm read it back exactly."""
    if isinstance(x, bool):  # pragma: no cover - a bool is an int, but never a probability
        raise TypeError("not a number")
    if isinstance(x, RATIONALS):
        return fraction_text(x)
    if isinstance(x, int):
        return str(x)
    f = float(x)
    if not math.isfinite(f):
        raise ValueError(f"cannot write {f} as a probability")
    if f == int(f) and abs(f) < 2**53:
        return str(int(f))
    return repr(f)


def _add(a: Num, b: Num) -> Num:
    if isinstance(a, float) or isinstance(b, float):
        # the correctly rounded sum of the two doubles
        return float(rational(a) + rational(b))
    return a + b


def merge(succ: list[tuple[int, Num]], where: str) -> list[tuple[int, Num]]:
    """Outcomes with the same successor summed (nature's instances often share one), sorted by
    successor, zero probabilities dropped."""
    acc: dict[int, Num] = {}
    for t, p in succ:
        if not p:
            continue
        acc[t] = _add(acc[t], p) if t in acc else p
    if not acc:
        raise ValueError(f"{where} has no outcome of positive probability")
    return sorted(acc.items())


# ---------------------------------------------------------------- the common form


@dataclass
class ExplicitChoice:
    succ: list[tuple[int, Num]]  # merged, sorted
    reward: Num
    note: str  # a comment: what the choice does


@dataclass
class ExplicitModel:
    """What PRISM and DRN are written from: every state has at least one choice."""

    choices: list[list[ExplicitChoice]]
    labels: dict[str, set[int]]
    init: int
    title: list[str]

    @property
    def n(self) -> int:
        return len(self.choices)

    @property
    def deterministic(self) -> bool:
        return all(len(c) == 1 for c in self.choices)

    @property
    def n_choices(self) -> int:
        return sum(len(c) for c in self.choices)

    @property
    def n_transitions(self) -> int:
        return sum(len(ch.succ) for c in self.choices for ch in c)


def _from_chain(chain: Chain) -> ExplicitModel:
    one = one_of(chain.exact)
    choices: list[list[ExplicitChoice]] = []
    for s, ts in enumerate(chain.trans):
        if not ts:
            what = (
                "terminated"
                if s == chain.term
                else "stuck"
                if s == chain.stuck
                else "unexplored"
                if s in chain.frontier
                else "absorbing"
            )
            choices.append([ExplicitChoice([(s, one)], 0, what)])
            continue
        out = []
        for tr in ts:
            acts = any(a is not None for _, _, a in tr.outcomes)
            if s == 0:
                note = "pick the true initial world"
            elif all(t == chain.term for t, _, _ in tr.outcomes):
                note = "terminate"
            elif not acts and all(t == s for t, _, _ in tr.outcomes):
                note = "loops for ever without acting"
            elif not acts:
                note = "stuck" if tr.option.action is None else f"{tr.option.describe()} (not possible)"
            else:
                note = tr.option.describe()
            out.append(
                ExplicitChoice(merge([(t, p) for t, p, _ in tr.outcomes], f"state {s}: {note}"), 1 if acts else 0, note)
            )
        choices.append(out)
    # where the program loops for ever without acting: its one transition, to itself, takes no action
    idle = {
        s
        for s, ts in enumerate(chain.trans)
        if len(ts) == 1 and all(t == s and a is None for t, _, a in ts[0].outcomes)
    }
    labels = {"terminated": {chain.term}, "stuck": {chain.stuck}, "diverged": idle, "unexplored": set(chain.frontier)}
    return ExplicitModel(choices, labels, 0, chain_title(chain))


def _from_quotient(chain: Chain) -> ExplicitModel:
    """A program with choices as the decision process the agent faces: one state per (program
    position, belief), the true world averaged out by its weight in the belief, so that Storm's
    strategies, like the agent's, choose by what the agent believes and not by the true world."""
    from ...analysis.chain import quotient

    q, _, frontier = quotient(chain)
    m = from_mdp(q, {"terminated": {chain.term}, "stuck": {chain.stuck}, "unexplored": frontier}, 0)
    m.title = chain_title(chain)[:2] + [
        f"{q.n - 3} decision states (program position and belief; the true world weighed by its belief), "
        f"state 0: start; state {chain.term}: terminated; state {chain.stuck}: stuck",
    ]
    return m


def model_of(chain: Chain) -> ExplicitModel:
    return _from_chain(chain) if chain.deterministic else _from_quotient(chain)


def chain_title(chain: Chain) -> list[str]:
    eng = chain.engine
    # comment lines: a file name from input must not end the comment or act on a terminal
    name = printable(Path(eng.program.path).name) if getattr(eng.program, "path", None) else "program"
    kind = "a Markov chain" if chain.deterministic else "a Markov decision process (the program has choices)"
    rep = f"{eng.rep.name} representation, {'exact rationals' if chain.exact else 'floats'}"
    lines = [
        f"dsctl export of {name}" + (" (refined through its mapping)" if eng.mapping is not None else ""),
        f"{kind}; {rep}",
        f"{chain.n_states} program states ({len(chain.states)} with the start, terminated and stuck), "
        f"{sum(len(t) for t in chain.trans)} choices, {chain.n_transitions} transitions",
        f"state 0: start; state {chain.term}: terminated; state {chain.stuck}: stuck",
    ]
    if chain.frontier:
        lines.append(f"{len(chain.frontier)} unexplored states (the exploration stopped at {chain.bound_hit})")
    if chain.epsilon is not None:
        lines.append(
            f"the runs reaching the unexplored states have probability below --epsilon {chain.epsilon:g}: "
            "this is not the whole chain"
        )
    if chain.rounded:
        lines.append(
            f"closed by rounding beliefs to 12 digits ({chain.rounded} merges not proved exact): not the exact chain"
        )
    if chain.split:
        lines.append(f"{chain.split} beliefs agree with another to 12 digits but not in exact arithmetic: kept apart")
    return lines


def from_mdp(mdp: MDP, labels: dict[str, set[int]] | None, init: int) -> ExplicitModel:
    choices: list[list[ExplicitChoice]] = []
    for s, chs in enumerate(mdp.choices):
        if not chs:
            choices.append([ExplicitChoice([(s, 1)], 0, "absorbing")])
            continue
        choices.append(
            [
                ExplicitChoice(merge(list(succ), f"state {s}, choice {k}"), r, f"choice {k}")
                for k, (succ, r) in enumerate(chs)
            ]
        )
    return ExplicitModel(
        choices,
        {k: set(v) for k, v in (labels or {}).items()},
        init,
        [f"a {'Markov chain' if mdp.deterministic else 'Markov decision process'} of {mdp.n} states"],
    )


def label_order(labels: dict[str, set[int]]) -> list[str]:
    """Ours first (terminated, stuck, unexplored), then the others by name."""
    return sorted(labels, key=lambda k: (k not in LABELS, LABELS.index(k) if k in LABELS else 0, k))


def label_name(name: str) -> str:
    if not name or '"' in name or "\n" in name:
        raise ValueError(f"cannot use {name!r} as a label")
    return name
