"""``export --format drn --stream``: Storm's DRN format written while exploring, so that a chain too
big to keep (and to analyse in Python) still reaches Storm.

The exploration is ``analysis.chain.explore``'s, through the same public ``Engine`` steps and with the
same state numbers (state 0 the start, 1 terminated, 2 stuck, the others breadth-first as reached),
so the states and transitions are those ``export --format drn`` writes for the same bounds; but each
state is written as soon as it is expanded and then forgotten but for its key: the transitions are
never kept. DRN wants the number of states before the model, so the states go to a temporary file
first, and the header and that file are then written to the output.

Labels, besides "init", "terminated", "stuck" and "unexplored": ``cond1``, ``cond2``, ... for the
program's closed conditions (tests, if and while conditions without free variables; the header says
which is which), on the states where the agent's belief satisfies them; and every true atom of the
state's true world as an identifier (``Loc(3)`` as ``Loc_3``, ``Loc(-1)`` as ``Loc_m1``, ``Holding``),
so users can ask Storm their own properties: ``P=? [F "Loc_0"]``, ``P=? [G !"cond2"]``.
"""

from __future__ import annotations

import shutil
import tempfile
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from .. import core as C
from ..diagnostics import InputError, ModelError, error
from ..numbers import one_of
from ..semantics.belief import Belief
from ..semantics.engine import Engine, with_step
from ..semantics.machine import Config
from ..semantics.model import World
from .export.explicit import REWARD, atom_label, merge, number


@dataclass
class StreamResult:
    states: int  # all states written (start, terminated and stuck included)
    transitions: int
    frontier: int
    bound_hit: str | None
    epsilon: float | None = None  # the exploration stopped at --epsilon (the unexplored runs are below it)
    unexplored: float | None = None  # the proven bound on the probability of the unexplored runs
    split: int = 0  # beliefs that agree to 12 digits but not exactly, kept as states of their own
    ends: int = 0  # terminated states of a final world (among ``states``)

    @property
    def program_states(self) -> int:
        return self.states - 3 - self.ends


def _safe(text: str) -> str:
    """A comment from a source file: no control characters."""
    return "".join(c if c.isprintable() else "?" for c in text)


def closed_conditions(engine: Engine) -> list[tuple[str, C.Expr, str]]:
    """The program's conditions (of tests, if and while) without free variables, as (label, condition,
    where), in the order of the program's code."""
    from ..semantics.machine import Branch, Test

    out: list[tuple[str, C.Expr, str]] = []
    seen: set[int] = set()
    code = [ins for u in engine.machine.units for ins in u.code if isinstance(ins, (Test, Branch))]
    for e in (ins.cond for ins in code):
        if id(e) in seen or C.free_vars(e):
            continue
        seen.add(id(e))
        span = getattr(e, "span", None)
        where = f"{Path(span.path).name}:{span.line}:{span.column}" if span is not None else "the program"
        if span is not None and span.end > span.start:
            try:
                text = Path(span.path).read_text(encoding="utf-8")[span.start : span.end]
                where += "  " + " ".join(text.split())
            except (OSError, UnicodeDecodeError):
                pass
        out.append((f"cond{len(out) + 1}", e, _safe(where)))
    return out


def stream_drn(
    engine: Engine,
    out: IO[str],
    *,
    max_states: int = 200_000,
    max_actions: int | None = None,
    progress: Callable[[int], None] | None = None,
    epsilon: float | None = None,
) -> StreamResult:
    """Explore ``engine``'s program breadth-first and write its Markov chain to ``out`` in DRN; with
    ``epsilon``, stop once the probability of reaching the states not yet expanded is proven below it
    (the transitions' numbers are kept for that proof, the states are not)."""
    from ..analysis.chain import Interning, reach_bound

    if engine.machine.has_choices:
        raise InputError(
            error(
                "E016",
                "export --stream writes a Markov chain, but this program has choices: the agent's decision "
                "process needs the whole chain first",
                hint="export --format drn without --stream",
            )
        )
    exact = engine.exact
    one = one_of(exact)
    conds = closed_conditions(engine)
    body = tempfile.TemporaryFile("w+", encoding="utf-8")
    atom_labels: dict[str, str | None] = {}
    owners: dict[str, str] = {}
    reserved = {"init", "terminated", "stuck", "unexplored", "deadlock"} | {c[0] for c in conds}
    clashes: set[str] = set()
    states: list[tuple[Config, World, Belief] | None] = [None, None, None]
    depth = [0, 0, 0]
    index: dict[tuple[Config, World, object], int] = {}
    queue: deque[int] = deque()
    term, stuck = 1, 2
    frontier = 0
    n_trans = 0
    bound_hit: str | None = None
    written = 0
    sink = -1
    parents: list[tuple[int, C.GroundAction | None]] = [(0, None), (0, None), (0, None)]
    ids = Interning(engine, parents, certify=True)
    edges: list[list[tuple[int, float]]] = [[], [(1, 1.0)], [(2, 1.0)]]  # for the proof of --epsilon
    cut: str | None = None  # exploration stopped: every state left is written as unexplored
    proven: float | None = None
    next_check = 64
    expanded = 0

    def add_state(cfg: Config, w: World, b: Belief, d: int, parent: int, a: C.GroundAction | None) -> int:
        i = len(states)
        states.append((cfg, w, b))
        depth.append(d)
        parents.append((parent, a))
        edges.append([])
        queue.append(i)
        return i

    def intern(cfg: Config, w: World, b: Belief, d: int, parent: int = 0, a: C.GroundAction | None = None) -> int:
        # as chain.explore interns: float beliefs that agree to 12 digits are one state only when
        # they are equal in exact arithmetic
        key = (cfg, w, b.key())
        i = index.get(key)
        if i is None:
            i = index[key] = add_state(cfg, w, b, d, parent, a)
            return i
        if b.weights is None or exact:
            return i
        got = ids.same(key, i, parent, a, b)
        if got is None:
            got = add_state(cfg, w, b, d, parent, a)
            ids.kept_apart(key, got)
        return got

    def labels(s: int, w: World | None, b: Belief | None, extra: list[str]) -> list[str]:
        labs = list(extra)
        if b is not None and conds:
            view = engine.view(b)
            for name, e, _ in conds:
                try:
                    if view.holds(e, {}):
                        labs.append(name)
                except ModelError:
                    pass  # not decidable in this belief (an objective condition the agent is unsure of)
        if w is not None:
            for a in w.atom_list():
                lab = atom_labels.get(a, "")
                if lab == "":
                    lab = atom_labels[a] = atom_label(a)
                    if lab is not None and (lab in owners or lab in reserved):
                        clashes.add(f"{a} ({lab} names {owners.get(lab, 'a label of its own')})")
                        lab = atom_labels[a] = None
                    elif lab is not None:
                        owners[lab] = a
                if lab is not None:
                    labs.append(lab)
        return labs

    def write(s: int, labs: list[str], succ: Sequence[tuple[int, object]], reward: int) -> None:
        nonlocal written, n_trans
        assert s == written, "states are written in order"
        body.write(f"state {s} [0]" + (" " + " ".join(labs) if labs else "") + "\n")
        body.write(f"\taction 0 [{reward}]\n")
        for t, p in succ:
            body.write(f"\t\t{t} : {number(p)}\n")  # type: ignore[arg-type]
        n_trans += len(succ)
        written += 1

    ends: dict[World, int] = {}  # the terminated state of each final world with true atoms
    ended: dict[int, World] = {}

    def end_of(w: World) -> int:
        """Where a run that terminates in ``w`` goes: a terminated state of that world (labelled with its
        atoms, so that Storm can ask about the final world), or state 1 when no atom is true."""
        if not w.atom_list():
            return term
        t = ends.get(w)
        if t is None:
            t = ends[w] = len(states)
            ended[t] = w
            states.append(None)
            depth.append(0)
            parents.append((0, None))
            edges.append([])
        return t

    def absorbing_until(s: int) -> None:
        """States before ``s`` not expanded: terminated states of a final world, and the sink of
        --max-actions."""
        while written < s:
            if written in ended:
                write(written, labels(written, ended[written], None, ["terminated"]), [(written, one)], 0)
            else:
                write(written, ["unexplored"], [(written, one)], 0)

    engine.model.bound_initial(max_states, "--max-states")  # every initial world is a state (E901)
    starts = [(intern(engine.machine.initial(), w, engine.initial_belief(), 0), p) for w, p in engine.initial_worlds()]
    write(0, ["init"], merge([(t, p if exact else float(p)) for t, p in starts], "the start"), 0)
    write(1, ["terminated"], [(1, one)], 0)
    write(2, ["stuck"], [(2, one)], 0)
    edges[0] = [(t, float(p)) for t, p in starts]
    while queue:
        if epsilon is not None and cut is None and expanded >= next_check:
            proven = reach_bound(edges, set(queue) | ({sink} if sink >= 0 else set()))
            if proven < epsilon:
                cut = f"--epsilon {epsilon:g}"
            next_check = expanded + expanded // 2 + 8
        s = queue.popleft()
        absorbing_until(s)
        st = states[s]
        assert st is not None
        states[s] = None  # written below: only its key stays
        cfg, w, b = st
        if len(states) - len(ends) > max_states or cut is not None:
            frontier += 1
            bound_hit = bound_hit or cut or f"--max-states {max_states}"
            write(s, labels(s, w, b, ["unexplored"]), [(s, one)], 0)
            continue
        expanded += 1
        try:
            opts, blocked = engine.options(cfg, b)
        except ModelError as exc:
            if exc.diagnostics and exc.diagnostics[0].code == "E731":  # calls nested too deep: a bound
                frontier += 1
                bound_hit = bound_hit or f"calls nested deeper than {engine.machine.max_depth}"
                write(s, labels(s, w, b, ["unexplored"]), [(s, one)], 0)
                continue
            raise with_step(exc, depth[s]) from None
        labs = labels(s, w, b, [])
        if not opts:
            loops = any(bl.loops for bl in blocked)
            write(s, labs, [(s if loops else stuck, one)], 0)
            continue
        (opt,) = opts  # a program without choices has one option
        if opt.final:
            t = end_of(w)
            if epsilon is not None:
                edges[s] = [(t, 1.0)]
            write(s, labs, [(t, one)], 0)
            continue
        if max_actions is not None and depth[s] >= max_actions:
            if sink < 0:
                sink = len(states)
                states.append(None)
                depth.append(depth[s] + 1)
                parents.append((s, None))
                edges.append([])
                frontier += 1
            bound_hit = bound_hit or f"--max-actions {max_actions}"
            write(s, labs, [(sink, one)], 0)
            continue
        nat = engine.nature(opt, w)
        if not nat:
            write(s, labs, [(stuck, one)], 0)
            continue
        keep_weights = not engine.hybrid or engine.machine.may_choose(opt.next)
        succ = []
        for a, p in nat:
            b2 = engine.successor_belief(b, a, depth[s], keep_weights)
            succ.append((intern(opt.next, engine.model.do(a, w), b2, depth[s] + 1, s, a), p if exact else float(p)))
        merged = merge(succ, f"state {s}")
        if epsilon is not None:
            edges[s] = [(t, float(p)) for t, p in merged]
        write(s, labs, merged, 1)
        if progress is not None and len(states) % 1000 == 0:
            progress(len(states))
    absorbing_until(len(states))
    n = len(states)
    name = Path(engine.program.path).name if getattr(engine.program, "path", None) else "program"
    rep = f"{engine.rep.name} representation, {'exact rationals' if exact else 'floats'}"
    head = [
        f"// dsctl export of {name}" + (" (refined through its mapping)" if engine.mapping is not None else ""),
        f"// a Markov chain; {rep}; written while exploring",
        f"// {n - 3 - len(ends)} program states ({n} with the start, terminated and stuck states), "
        f"{n_trans} transitions",
        f"// state 0: start; state {term}: terminated; state {stuck}: stuck",
    ]
    if bound_hit:
        head.append(f"// {frontier} unexplored states (the exploration stopped at {bound_hit})")
    if cut is not None and proven is not None:
        head.append(
            f"// the runs reaching the unexplored states have probability at most {proven:.4g} (proven below "
            f"--epsilon {epsilon:g}): this is not the whole chain"
        )
    if ends:
        example = next((atom_labels.get(a) for w in ends for a in w.atom_list() if atom_labels.get(a)), None)
        head.append(
            f"// a run that terminates ends in a terminated state of its final world ({len(ends)} of them, "
            f"counted above), labelled with its true atoms (state {term}: no atom true)"
            + (f': P=? [F "terminated" & "{example}"] asks about the final world' if example else "")
        )
    if ids.split:
        head.append(f"// {ids.split} beliefs agree with another to 12 digits but not in exact arithmetic: kept apart")
    head.append("// labels: the true atoms of the true world (Loc(3) as Loc_3, Loc(-1) as Loc_m1, At(r,k) as At_r_k),")
    head.append("// and the program's conditions where the belief satisfies them:" + ("" if conds else " none"))
    head += [f"//   {label}: {where}" for label, _, where in conds]
    unlabelled = sorted(clashes) + sorted(
        a for a, lab in atom_labels.items() if lab is None and not any(c.startswith(a + " ") for c in clashes)
    )
    if unlabelled:
        head.append(
            "// atoms without a label (their names clash or are no identifier): " + _safe(", ".join(unlabelled))
        )
    head += [
        "@type: DTMC",
        "@parameters",
        "",
        "@reward_models",
        REWARD,
        "@nr_states",
        str(n),
        "@nr_choices",
        str(n),
        "@model",
    ]
    out.write("\n".join(head) + "\n")
    body.seek(0)
    shutil.copyfileobj(body, out)
    body.close()
    return StreamResult(
        n,
        n_trans,
        frontier,
        bound_hit,
        epsilon if cut is not None else None,
        proven if cut else None,
        ids.split,
        len(ends),
    )


__all__ = ["StreamResult", "closed_conditions", "stream_drn"]
