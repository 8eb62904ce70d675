"""The explicit-state form PRISM and DRN are written from: every state with at least one choice,
each choice with its merged outcomes and its reward; the numbers as the tools read them back
exactly; the labels."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Union

from ...diagnostics import printable
from ...numbers import RATIONALS, Rational, fraction_text, one_of, rational

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain
    from ...analysis.markov import MDP
    from ...semantics.world import World


Num = Union[Rational, float, int]


LABELS = ("terminated", "stuck", "diverged", "unexplored")
REWARD = "actions"
RESERVED = {"init", "deadlock", *LABELS}  # labels an atom's label must not take

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def atom_label(atom: str) -> str | None:
    """An atom as a label Storm's property parser reads (an identifier): ``Loc(3)`` is ``Loc_3``,
    ``Loc(-1)`` is ``Loc_m1``, ``At(r1,k)`` is ``At_r1_k``, ``Dist(0.5)`` is ``Dist_0p5``; None when the
    atom has characters no identifier has."""
    name = atom.replace("(", "_").replace(",", "_").replace(")", "").replace("-", "m").replace(".", "p")
    return name if _IDENT.fullmatch(name) else None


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


def with_final_worlds(chain: Chain) -> tuple[Chain, dict[int, World]]:
    """The chain with the final world kept (issue 17, item 7): a run that terminates goes to a
    terminated state of its final world (one per world with true atoms; a world without true atoms
    ends in ``chain.term`` as before), so that a model checker can ask about it
    (``P=? [F "terminated" & "Holding"]``). Each such state is numbered where breadth-first
    exploration meets it, right after the successors found before it, as ``export --stream``
    numbers it. Returns the chain (a copy when it changed) and the true world of each terminated
    state it added."""
    from ...analysis.chain import Transition

    n = len(chain.states)

    def ends_in(s: int) -> World | None:
        st = chain.states[s]
        if s < 3 or st is None or not st[1].atom_list():
            return None
        if any(
            tr.option.final and tr.outcomes and all(t == chain.term for t, _, _ in tr.outcomes) for tr in chain.trans[s]
        ):
            return st[1]
        return None

    if not any(ends_in(s) is not None for s in range(3, n)):
        return chain, {}
    # the order breadth-first exploration finds states in: the chain's, each world's terminated state
    # slotted in when the first state that terminates in it is expanded
    order: list[int | World] = [0, 1, 2]
    found = 3
    seen_worlds: set[World] = set()
    first: dict[World, int] = {}  # the first state that terminates in each world
    for s in range(n):
        for tr in chain.trans[s]:
            for t, _, _ in tr.outcomes:
                while found < n and t >= found:
                    order.append(found)
                    found += 1
        w = ends_in(s)
        if w is not None and w not in seen_worlds:
            seen_worlds.add(w)
            first[w] = s
            order.append(w)
    order += range(found, n)
    new_of: dict[int, int] = {}
    end_of: dict[World, int] = {}
    for i, x in enumerate(order):
        if isinstance(x, int):
            new_of[x] = i
        else:
            end_of[x] = i
    states: list[Any] = []
    trans: list[list[Transition]] = []
    depth: list[int] = []
    parents: list[tuple[int, Any]] = []
    for x in order:
        if not isinstance(x, int):
            # the state it is reached from stands for it (absorbing: no choices; its world is the final one)
            states.append(chain.states[first[x]])
            trans.append([])
            depth.append(0)
            parents.append((0, None))
            continue
        w = ends_in(x)
        out = []
        for tr in chain.trans[x]:
            to_end = w is not None and tr.option.final and all(t == chain.term for t, _, _ in tr.outcomes)
            out.append(
                Transition(tr.option, [(end_of[w] if to_end else new_of[t], p, a) for t, p, a in tr.outcomes])  # type: ignore[index]
            )
        states.append(chain.states[x])
        trans.append(out)
        depth.append(chain.depth[x])
        parent, a = chain.parents[x] if x < len(chain.parents) else (0, None)
        parents.append((new_of.get(parent, 0), a))
    changed = dataclasses.replace(
        chain,
        states=states,
        trans=trans,
        depth=depth,
        parents=parents,
        frontier={new_of[s] for s in chain.frontier},
        stuck_reasons={new_of[s]: r for s, r in chain.stuck_reasons.items()},
        interning=None,
    )
    return changed, {i: w for w, i in end_of.items()}


def final_world_labels(ends: dict[int, World], terminated: set[int]) -> tuple[dict[str, set[int]], list[str]]:
    """The labels of the terminated states: "terminated" on each, and a label per true atom of its
    world (``atom_label``); and the header lines that say so (atoms without a label listed)."""
    labels: dict[str, set[int]] = {"terminated": set(terminated) | set(ends)}
    owner: dict[str, str] = {}
    unlabelled: set[str] = set()
    for t, w in ends.items():
        for a in w.atom_list():
            lab = atom_label(a)
            if lab is None or lab in RESERVED or owner.get(lab, a) != a:
                unlabelled.add(a)
                continue
            owner[lab] = a
            labels.setdefault(lab, set()).add(t)
    for lab in [k for k, v in owner.items() if v in unlabelled]:  # a clash: neither atom has the label
        labels.pop(lab, None)
    if not ends:
        return labels, []
    shown = ", ".join(f"{t} {{{', '.join(w.atom_list())}}}" for t, w in sorted(ends.items())[:4])
    more = f", and {len(ends) - 4} more" if len(ends) > 4 else ""
    example = next((k for k in sorted(labels) if k != "terminated"), None)
    lines = [
        "a run that terminates ends in a terminated state of its final world, labelled with its true atoms "
        f"(Loc(3) as Loc_3; state {min(terminated)}: no atom true): {shown}{more}"
    ]
    if example is not None:
        lines.append(f'e.g. P=? [F "terminated" & "{example}"]: the probability that a run ends with {owner[example]}')
    if unlabelled:
        lines.append("atoms without a label (their names clash or are no identifier): " + ", ".join(sorted(unlabelled)))
    return labels, lines


def _from_chain(chain: Chain) -> ExplicitModel:
    title = chain_title(chain)
    chain, ends = with_final_worlds(chain)
    one = one_of(chain.exact)
    choices: list[list[ExplicitChoice]] = []
    for s, ts in enumerate(chain.trans):
        if not ts:
            what = (
                "terminated"
                if s == chain.term or s in ends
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
    finals, lines = final_world_labels(ends, {chain.term})
    labels = {"stuck": {chain.stuck}, "diverged": idle, "unexplored": set(chain.frontier), **finals}
    return ExplicitModel(choices, labels, 0, title + lines)


def _from_quotient(chain: Chain) -> ExplicitModel:
    """A program with choices as the decision process the agent faces: one state per (program
    position, belief), the true world averaged out by its weight in the belief, so that Storm's
    strategies, like the agent's, choose by what the agent believes and not by the true world."""
    from ...analysis.chain import quotient

    title = chain_title(chain)
    chain, ends = with_final_worlds(chain)
    q, group, frontier = quotient(chain)
    finals, lines = final_world_labels({group[t]: w for t, w in ends.items()}, {chain.term})
    m = from_mdp(q, {"stuck": {chain.stuck}, "unexplored": frontier, **finals}, 0)
    m.title = (
        title[:2]
        + [
            f"{q.n - 3} decision states (program position and belief; the true world weighed by its belief), "
            f"state 0: start; state {chain.term}: terminated; state {chain.stuck}: stuck",
        ]
        + title[4:]
        + lines
    )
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
