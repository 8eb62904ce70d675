"""Writing an explored chain for other tools: the PRISM language and Storm's explicit DRN format (to
cross-check the analysis with a probabilistic model checker), and Graphviz DOT (to look at it).

Every format numbers the states as the chain does: state 0 is the start (its one choice picks the
true initial world), ``chain.term`` and ``chain.stuck`` are absorbing, and so are the states of
``chain.frontier`` (not expanded because a bound was hit). PRISM and Storm want every state to have
a choice, so absorbing states get a self-loop without reward. Labels: "terminated", "stuck",
"unexplored"; the reward structure "actions" gives 1 to each choice that performs an action (the
rewards of ``Chain.mdp``). Probabilities are written exactly: fractions as ``p/q``, floats with
``repr`` (which reads back as the same double); outcomes of a choice that share a successor (nature's
instances often do) are merged, a float sum rounded once. Storm keeps DRN's state numbers; from PRISM
it numbers the reachable states itself (the variable ``s`` is the chain's number).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Union

from ..diagnostics import printable
from ..numbers import one_of

if TYPE_CHECKING:  # pragma: no cover
    from ..analysis.chain import Chain
    from ..analysis.markov import MDP
    from ..semantics.machine import Config

Num = Union[Fraction, float, int]

FORMATS = ("prism", "drn", "dot")
LABELS = ("terminated", "stuck", "diverged", "unexplored")
REWARD = "actions"


# ---------------------------------------------------------------- numbers


def number(x: Num) -> str:
    """A probability or reward as PRISM and Storm read it back exactly."""
    if isinstance(x, bool):  # pragma: no cover - a bool is an int, but never a probability
        raise TypeError("not a number")
    if isinstance(x, Fraction):
        return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"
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
        return float(Fraction(a) + Fraction(b))
    return a + b


def _merge(succ: list[tuple[int, Num]], where: str) -> list[tuple[int, Num]]:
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
class _Choice:
    succ: list[tuple[int, Num]]  # merged, sorted
    reward: Num
    note: str  # a comment: what the choice does


@dataclass
class _Model:
    """What PRISM and DRN are written from: every state has at least one choice."""

    choices: list[list[_Choice]]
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


def _from_chain(chain: Chain) -> _Model:
    one = one_of(chain.exact)
    choices: list[list[_Choice]] = []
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
            choices.append([_Choice([(s, one)], 0, what)])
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
                _Choice(_merge([(t, p) for t, p, _ in tr.outcomes], f"state {s}: {note}"), 1 if acts else 0, note)
            )
        choices.append(out)
    # where the program loops for ever without acting: its one transition, to itself, takes no action
    idle = {
        s
        for s, ts in enumerate(chain.trans)
        if len(ts) == 1 and all(t == s and a is None for t, _, a in ts[0].outcomes)
    }
    labels = {"terminated": {chain.term}, "stuck": {chain.stuck}, "diverged": idle, "unexplored": set(chain.frontier)}
    return _Model(choices, labels, 0, _chain_title(chain))


def _from_quotient(chain: Chain) -> _Model:
    """A program with choices as the decision process the agent faces: one state per (program
    position, belief), the true world averaged out by its weight in the belief, so that Storm's
    strategies, like the agent's, choose by what the agent believes and not by the true world."""
    from ..analysis.chain import quotient

    q, _, frontier = quotient(chain)
    m = _from_mdp(q, {"terminated": {chain.term}, "stuck": {chain.stuck}, "unexplored": frontier}, 0)
    m.title = _chain_title(chain)[:2] + [
        f"{q.n - 3} decision states (program position and belief; the true world weighed by its belief), "
        f"state 0: start; state {chain.term}: terminated; state {chain.stuck}: stuck",
    ]
    return m


def _model_of(chain: Chain) -> _Model:
    return _from_chain(chain) if chain.deterministic else _from_quotient(chain)


def _chain_title(chain: Chain) -> list[str]:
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
    return lines


def _from_mdp(mdp: MDP, labels: dict[str, set[int]] | None, init: int) -> _Model:
    choices: list[list[_Choice]] = []
    for s, chs in enumerate(mdp.choices):
        if not chs:
            choices.append([_Choice([(s, 1)], 0, "absorbing")])
            continue
        choices.append(
            [_Choice(_merge(list(succ), f"state {s}, choice {k}"), r, f"choice {k}") for k, (succ, r) in enumerate(chs)]
        )
    return _Model(
        choices,
        {k: set(v) for k, v in (labels or {}).items()},
        init,
        [f"a {'Markov chain' if mdp.deterministic else 'Markov decision process'} of {mdp.n} states"],
    )


# ---------------------------------------------------------------- PRISM


def _label_order(labels: dict[str, set[int]]) -> list[str]:
    """Ours first (terminated, stuck, unexplored), then the others by name."""
    return sorted(labels, key=lambda k: (k not in LABELS, LABELS.index(k) if k in LABELS else 0, k))


def _label_name(name: str) -> str:
    if not name or '"' in name or "\n" in name:
        raise ValueError(f"cannot use {name!r} as a label")
    return name


def _prism(m: _Model) -> str:
    det = m.deterministic
    rewards = sorted({ch.reward for c in m.choices for ch in c if ch.reward}, key=float)
    # a choice with a reward carries an action label (one per reward value), the rewards are per label
    act = {r: ("act" if len(rewards) == 1 else f"act{i}") for i, r in enumerate(rewards)}
    out = [f"// {line}" for line in m.title]
    out.append(f"// {m.n} states, {m.n_choices} choices, {m.n_transitions} transitions")
    out += ["", "dtmc" if det else "mdp", "", "module program", f"  s : [0..{max(m.n - 1, 0)}] init {m.init};"]
    for s, chs in enumerate(m.choices):
        for ch in chs:
            upd = " + ".join(f"{number(p)}:(s'={t})" for t, p in ch.succ)
            lab = act.get(ch.reward, "") if ch.reward else ""
            out.append(f"  [{lab}] s={s} -> {upd}; // {ch.note}")
    out += ["endmodule", ""]
    for name in _label_order(m.labels):
        if name == "init":
            continue  # PRISM's own: the initial state
        expr = _state_set(sorted(m.labels[name]))
        out.append(f'label "{_label_name(name)}" = {expr};')
    out += ["", f'rewards "{REWARD}"']
    if rewards:
        out += [f"  [{act[r]}] true : {number(r)};" for r in rewards]
    else:
        out.append("  true : 0;")
    out += ["endrewards", ""]
    return "\n".join(out)


def _state_set(states: list[int]) -> str:
    """A set of states as a PRISM expression, runs of consecutive numbers as ranges (a label of
    thousands of states would otherwise be an expression too deep for Storm's parser)."""
    if not states:
        return "false"
    runs: list[tuple[int, int]] = []
    for s in states:
        if runs and s == runs[-1][1] + 1:
            runs[-1] = (runs[-1][0], s)
        else:
            runs.append((s, s))
    parts = [f"s={a}" if a == b else f"(s>={a} & s<={b})" for a, b in runs]
    return " | ".join(parts)


def to_prism(chain: Chain) -> str:
    """The chain in the PRISM language: a ``dtmc`` (an ``mdp`` when the program has choices) with one
    state variable ``s``, initial state 0, the labels and the reward structure "actions"."""
    return _prism(_model_of(chain))


def mdp_to_prism(mdp: MDP, labels: dict[str, set[int]] | None = None, init: int = 0) -> str:
    """A ``markov.MDP`` in the PRISM language (absorbing states get a self-loop), with the given labels
    and its rewards as the reward structure "actions"."""
    return _prism(_from_mdp(mdp, labels, init))


# ---------------------------------------------------------------- DRN


def _drn_label(name: str) -> str:
    name = _label_name(name)
    return f'"{name}"' if any(c.isspace() for c in name) else name


def _drn(m: _Model) -> str:
    det = m.deterministic
    by_state: dict[int, list[str]] = {}
    by_state.setdefault(m.init, []).append("init")
    for name in _label_order(m.labels):
        if name == "init":
            continue
        for s in sorted(m.labels[name]):
            by_state.setdefault(s, []).append(_drn_label(name))
    out = [f"// {line}" for line in m.title]
    out.append(f"// {m.n} states, {m.n_choices} choices, {m.n_transitions} transitions")
    if not any(ch.reward for c in m.choices for ch in c):
        out.append(f'// no choice has a reward: Storm reads the reward model "{REWARD}" as empty and refuses it')
    unused = [k for k, v in m.labels.items() if not v]
    if unused:
        out.append(f"// labels without states, so not in the model: {', '.join(sorted(unused))}")
    out += [
        f"@type: {'DTMC' if det else 'MDP'}",
        "@parameters",
        "",
        "@reward_models",
        REWARD,
        "@nr_states",
        str(m.n),
        "@nr_choices",
        str(m.n_choices),
        "@model",
    ]
    for s, chs in enumerate(m.choices):
        labs = by_state.get(s)
        # a state reward of 0 declares the reward model even where no choice has a reward
        out.append(f"state {s} [0]" + (" " + " ".join(labs) if labs else ""))
        for k, ch in enumerate(chs):
            out.append(f"\taction {k} [{number(ch.reward)}]")
            out += [f"\t\t{t} : {number(p)}" for t, p in ch.succ]
    out.append("")
    return "\n".join(out)


def to_drn(chain: Chain) -> str:
    """The chain in Storm's explicit format (DRN): states with their labels, each choice ``action k``
    with its reward in the model "actions", and its transitions ``target : probability``."""
    return _drn(_model_of(chain))


def mdp_to_drn(mdp: MDP, labels: dict[str, set[int]] | None = None, init: int = 0) -> str:
    """A ``markov.MDP`` in Storm's DRN format (absorbing states get a self-loop)."""
    return _drn(_from_mdp(mdp, labels, init))


# ---------------------------------------------------------------- DOT


def _q(s: str) -> str:
    """A DOT double-quoted string."""
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\r", "").replace("\n", "\\n") + '"'


def _world(w: object) -> str:
    atoms = w.atom_list() if hasattr(w, "atom_list") else [str(w)]
    if not atoms:
        return "∅"
    return atoms[0] if len(atoms) == 1 else "(" + ", ".join(atoms) + ")"


def _support(b: object, limit: int = 8) -> str:
    ws = b.worlds()  # type: ignore[attr-defined]
    shown = [_world(w) for w in ws[:limit]]
    if len(ws) > limit:
        shown.append(f"… {len(ws) - limit} more")
    return "{" + ", ".join(shown) + "}"


def _position(chain: Chain, cfg: Config) -> str:
    mach = chain.engine.machine
    parts = []
    try:
        span = mach.where(cfg)
        if span is None and cfg:
            # a jump has no position of its own: the instruction it goes to has
            ui, pc, _ = cfg[-1]
            code = mach.units[ui].code
            for _ in range(len(code)):
                ins = code[pc]
                span = getattr(ins, "span", None)
                if span is not None or not hasattr(ins, "next") or type(ins).__name__ != "Jump":
                    break
                pc = ins.next
    except (IndexError, KeyError, AttributeError, TypeError):  # pragma: no cover - defensive
        span = None
    if span is not None:
        parts.append(f"{Path(span.path).name}:{span.line}:{span.column}")
    else:
        parts.append("at the end" if not cfg else f"pc {cfg[-1][1]}")
    try:
        tag = mach.tag(cfg)
    except (IndexError, KeyError, AttributeError):  # pragma: no cover - defensive
        tag = None
    if tag is not None:
        parts.append(f"in {tag.pretty()}")
    return " ".join(parts)


def _p3(p: Num) -> str:
    f = float(p)
    if f == 1:
        return "1"
    return f"{f:.3g}"


def to_dot(chain: Chain) -> str:
    """The chain as a Graphviz digraph: a program state shows its true world, the support of the
    agent's belief and the program position; edges show the ground action and its probability (to 3
    significant digits). A state where the program has several options gets a point per option."""
    title = _chain_title(chain)
    eng = chain.engine
    name = Path(eng.program.path).name if getattr(eng.program, "path", None) else "program"
    out = [f"// {line}" for line in title]
    out += [
        f"digraph {_q(name)} {{",
        '  node [shape=box, style=rounded, fontname="Helvetica", fontsize=10];',
        '  edge [fontname="Helvetica", fontsize=9];',
        '  s0 [label="start", shape=circle, style=filled, fillcolor=lightgrey];',
        f'  s{chain.term} [label="terminated", shape=doublecircle, style=filled, fillcolor=palegreen];',
        f'  s{chain.stuck} [label="stuck", shape=octagon, style=filled, fillcolor=lightpink];',
    ]
    for s in range(3, len(chain.states)):
        st = chain.states[s]
        if st is None:  # pragma: no cover - only 0, 1 and 2 have no state
            continue
        cfg, w, b = st
        label = f"{s}: {_world(w)} | {_support(b)}\n{_position(chain, cfg)}"
        attrs = [f"label={_q(label)}"]
        if s in chain.frontier:
            attrs.append('style="rounded,dashed"')
            attrs.append(f"tooltip={_q('unexplored: ' + (chain.bound_hit or 'a bound was hit'))}")
        elif s in chain.stuck_reasons:
            attrs.append("color=red")
            attrs.append(f"tooltip={_q(chain.stuck_reasons[s])}")
        out.append(f"  s{s} [{', '.join(attrs)}];")
    for s, ts in enumerate(chain.trans):
        several = len(ts) > 1
        for k, tr in enumerate(ts):
            src = f"s{s}"
            if several:
                src = f"c{s}_{k}"
                out.append(f'  {src} [shape=point, width=0.08, label=""];')
                out.append(f"  s{s} -> {src} [label={_q(tr.option.describe())}, arrowhead=none, style=dashed];")
            for t, p, a in tr.outcomes:
                if a is not None:
                    lab = f"{a.pretty()} {_p3(p)}"
                elif s == 0:
                    lab = _p3(p)
                elif t == chain.term:
                    lab = "terminate"
                elif tr.option.action is not None:
                    lab = f"{tr.option.describe()} not possible"
                else:
                    lab = "stuck"
                style = ", color=red" if t == chain.stuck else ""
                out.append(f"  {src} -> s{t} [label={_q(lab)}{style}];")
    out.append("}")
    out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------- dispatch


def export(chain: Chain, fmt: str) -> str:
    """The chain in ``fmt``: "prism", "drn" or "dot"."""
    # the only text from input is in comments and quoted DOT strings: shown, never acted on
    if fmt == "prism":
        return printable(to_prism(chain), lines=True)
    if fmt == "drn":
        return printable(to_drn(chain), lines=True)
    if fmt == "dot":
        return printable(to_dot(chain), lines=True)
    raise ValueError(f"unknown export format {fmt!r} (expected one of {', '.join(FORMATS)})")


__all__ = ["FORMATS", "export", "to_prism", "to_drn", "to_dot", "mdp_to_prism", "mdp_to_drn", "number"]
