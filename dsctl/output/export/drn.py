"""The chain, or a ``markov.MDP``, in Storm's explicit format (DRN)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .explicit import REWARD, ExplicitModel, from_mdp, label_name, label_order, model_of, number

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain
    from ...analysis.markov import MDP


def _drn_label(name: str) -> str:
    name = label_name(name)
    return f'"{name}"' if any(c.isspace() for c in name) else name


def _drn(m: ExplicitModel) -> str:
    det = m.deterministic
    by_state: dict[int, list[str]] = {}
    by_state.setdefault(m.init, []).append("init")
    for name in label_order(m.labels):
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
    return _drn(model_of(chain))


def mdp_to_drn(mdp: MDP, labels: dict[str, set[int]] | None = None, init: int = 0) -> str:
    """A ``markov.MDP`` in Storm's DRN format (absorbing states get a self-loop)."""
    return _drn(from_mdp(mdp, labels, init))
