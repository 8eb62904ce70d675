"""The chain, or a ``markov.MDP``, in the PRISM language."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .explicit import REWARD, ExplicitModel, from_mdp, label_name, label_order, model_of, number

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain
    from ...analysis.markov import MDP


def _prism(m: ExplicitModel) -> str:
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
    for name in label_order(m.labels):
        if name == "init":
            continue  # PRISM's own: the initial state
        expr = _state_set(sorted(m.labels[name]))
        out.append(f'label "{label_name(name)}" = {expr};')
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
    return _prism(model_of(chain))


def mdp_to_prism(mdp: MDP, labels: dict[str, set[int]] | None = None, init: int = 0) -> str:
    """A ``markov.MDP`` in the PRISM language (absorbing states get a self-loop), with the given labels
    and its rewards as the reward structure "actions"."""
    return _prism(from_mdp(mdp, labels, init))
