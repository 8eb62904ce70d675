"""The chain as a Graphviz digraph, to look at."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from .explicit import Num, chain_title

if TYPE_CHECKING:  # pragma: no cover
    from ...analysis.chain import Chain
    from ...semantics.machine import Config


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
    title = chain_title(chain)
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
