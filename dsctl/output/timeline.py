"""The data behind a picture of a trace: one column per step, the high-level segment each step
belongs to, the belief per world per step (the most believed worlds and "other"), where the robot
actually was, and which steps were noisy. Plain values, built from an explanation or a sampled run,
so that the HTML reports (html/) and the CSV export (csvout.py) draw the same thing, and tests can
check the numbers without a browser."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..numbers import RATIONALS, Num, prob, rational, short
from ..semantics.belief import Belief

if TYPE_CHECKING:
    from .. import core as C
    from ..analysis.explain import Explanation
    from ..analysis.sampling import Run

OTHER = "other"


@dataclass
class Column:
    """One step: the action, the belief after it (world label -> degree), where the robot actually
    is after it (label -> probability; one label with 1 when it is known), and the markers."""

    index: int
    action: str
    belief: dict[str, float]
    exact: dict[str, str]  # the same degrees, printed exactly (for hover)
    actual: dict[str, float]
    noise: str | None = None
    segment: int | None = None  # index into Timeline.segments
    belief_values: dict[str, Num] = field(default_factory=dict)  # the degrees as computed (exact with --exact)
    actual_values: dict[str, Num] = field(default_factory=dict)  # the same for ``actual``
    misread: list[str] = field(default_factory=list)  # the misreadings of z_h after this step (phrases.misread)


@dataclass
class Band:
    """A high-level action over the steps ``start`` .. ``end - 1``."""

    label: str
    start: int
    end: int
    complete: bool
    intent: list[str] = field(default_factory=list)
    state_after: str | None = None
    unexplained: bool = False
    misread: list[str] = field(default_factory=list)  # z_h misreads the actual world at its end (phrases.misread)


@dataclass
class Timeline:
    initial: dict[str, float]
    initial_exact: dict[str, str]
    initial_actual: dict[str, float]
    columns: list[Column]
    segments: list[Band]
    rows: list[str]  # the worlds drawn as rows of the heat strip, most believed first, then OTHER
    failure_index: int | None = None
    failure_action: str | None = None
    rest: list[str] = field(default_factory=list)  # the actions after an impossible one, not explained
    initial_values: dict[str, Num] = field(default_factory=dict)  # ``initial`` as computed
    initial_actual_values: dict[str, Num] = field(default_factory=dict)  # ``initial_actual`` as computed
    exact: bool = False  # the degrees are exact rationals (--exact)
    initial_misread: list[str] = field(default_factory=list)  # z_h misreads the initial state (phrases.misread)

    def heat(self) -> list[list[float]]:
        """``heat()[r][c]``: the belief in row ``r`` after step ``c`` ("other" sums the rest)."""
        return [[_row_value(col.belief, row, self.rows) for col in self.columns] for row in self.rows]

    def marked(self) -> list[tuple[int, int, float]]:
        """(row, column, probability) of the cells where the robot actually is after a step."""
        out = []
        for c, col in enumerate(self.columns):
            for r, row in enumerate(self.rows):
                p = _row_value(col.actual, row, self.rows)
                if p > 0:
                    out.append((r, c, p))
        return out


def _row_value(d: dict[str, float], row: str, rows: Sequence[str]) -> float:
    if row != OTHER:
        return d.get(row, 0.0)
    named = set(rows)
    return sum(v for k, v in d.items() if k not in named)


def world_label(w: object) -> str:
    atoms = w.atom_list()  # type: ignore[attr-defined]
    return ", ".join(atoms) if atoms else "{}"


def _belief(b: Belief) -> tuple[dict[str, float], dict[str, str]]:
    ws = b.worlds()
    if b.weights is None:  # only the support is known: spread evenly, print "possible"
        return {world_label(w): 1.0 / len(ws) for w in ws}, {world_label(w): "possible" for w in ws}
    return (
        {world_label(w): float(b.weights[w]) for w in ws},
        {world_label(w): short(b.weights[w]) for w in ws},
    )


def _values(b: Belief | None, positive: bool = False) -> dict[str, Num]:
    """The degrees of ``b`` per world label as computed (rationals with --exact; an even spread over
    the support when only the support is kept)."""
    if b is None:
        return {}
    if b.weights is None:
        ws = b.worlds() if not positive else list(b.support)
        return {world_label(w): rational(1, len(ws)) for w in ws}
    if positive:
        return {world_label(w): p for w, p in b.weights.items() if p}
    return {world_label(w): b.weights[w] for w in b.worlds()}


def _is_exact(beliefs: Sequence[Belief | None]) -> bool:
    return any(
        b is not None and b.weights is not None and any(isinstance(p, RATIONALS) for p in b.weights.values())
        for b in beliefs
    )


def _actual(b: Belief | None) -> dict[str, float]:
    if b is None:
        return {}
    if b.weights is None:
        return {world_label(w): 1.0 / len(b.support) for w in b.support}
    return {world_label(w): float(p) for w, p in b.weights.items() if p}


def choose_rows(beliefs: Sequence[dict[str, float]], actual: Sequence[dict[str, float]], top: int) -> list[str]:
    """The ``top`` worlds with the highest belief at any step (worlds where the robot actually was
    come first among equals), and "other" when any world is left out."""
    best: dict[str, float] = {}
    for d in list(beliefs) + list(actual):
        for k, v in d.items():
            best[k] = max(best.get(k, 0.0), v)
    for d in actual:  # the actual world is always shown when it can be
        for k in d:
            best[k] = best.get(k, 0.0) + 1.0
    ordered = sorted(best, key=lambda k: (-best[k], natural_key(k)))
    rows = sorted(ordered[:top], key=natural_key)
    if len(ordered) > top:
        rows.append(OTHER)
    return rows


def natural_key(label: str) -> tuple[tuple[int, object], ...]:
    """Order world labels as a person would: Loc(-1), Loc(0), Loc(2), Loc(10)."""
    import re

    parts = re.split(r"(-?\d+)", label)
    return tuple((0, int(p)) if i % 2 else (1, p) for i, p in enumerate(parts))


def from_explanation(ex: Explanation, *, top: int = 8) -> Timeline:
    """The timeline of an explanation: its steps up to the failure, the segments of its high-level
    reading (and the unexplained rest, and the misreadings at their ends), the noise (in the words
    of the explanation: judged against the actual world where the trace determines it), and the
    failure's position."""
    from .explain_text import noise
    from .phrases import misread

    cols: list[Column] = []
    for st in ex.steps:
        b, e = _belief(st.belief)
        said = noise(st.noise) if st.noise is not None else None
        cols.append(Column(st.index, st.action.pretty(), b, e, _actual(st.worlds), said,
                           belief_values=_values(st.belief), actual_values=_values(st.worlds, True)))  # fmt: skip
    bands: list[Band] = []
    for k, s in enumerate(ex.segments):
        after = ex.hl_states[k] if s.complete and k < len(ex.hl_states) else None
        bands.append(
            Band(
                s.hl_action.pretty(),
                s.start,
                s.end,
                s.complete,
                list(s.intent),
                world_label(after) if after is not None else None,
            )
        )
    initial_misread: list[str] = []
    for m in ex.misread:
        said = str(misread(m))
        if 0 <= m.segment < len(bands):
            bands[m.segment].misread.append(said)
        if 0 <= m.step < len(cols):
            cols[m.step].misread.append(said)
        elif m.step < 0:
            initial_misread.append(said)
    if ex.unexplained is not None and ex.unexplained.index < len(cols):
        bands.append(Band("(unexplained)", ex.unexplained.index, len(cols), False, [], None, True))
    _tag(cols, bands)
    b0, e0 = _belief(ex.initial_belief)
    init_actual = {k: v for k, v in b0.items() if v > 0} if ex.initial_belief.weights is not None else b0
    rows = choose_rows([b0] + [c.belief for c in cols], [c.actual for c in cols], top)
    f = ex.failure
    return Timeline(
        b0,
        e0,
        init_actual,
        cols,
        bands,
        rows,
        f.index if f is not None else None,
        ex.trace[f.index].pretty() if f is not None and f.index < len(ex.trace) else None,
        [a.pretty() for a in ex.trace[f.index + 1 :]] if f is not None else [],
        _values(ex.initial_belief),
        {k: v for k, v in _values(ex.initial_belief).items() if v}
        if ex.initial_belief.weights is not None
        else _values(ex.initial_belief),
        _is_exact([ex.initial_belief] + [st.belief for st in ex.steps] + [st.worlds for st in ex.steps]),
        initial_misread,
    )


def from_run(r: Run, *, top: int = 8, noise: dict[int, str] | None = None) -> Timeline:
    """The timeline of a sampled run: the true world is known at every step."""
    cols: list[Column] = []
    for st in r.steps:
        b, e = _belief(st.belief)
        cols.append(
            Column(
                st.index,
                st.action.pretty(),
                b,
                e,
                {world_label(st.world): 1.0},
                (noise or {}).get(st.index),
                belief_values=_values(st.belief),
                actual_values={world_label(st.world): 1},
            )
        )
    bands: list[Band] = []
    if r.hl_initial is not None:
        from .render.layout import segments_of_run

        for tag, a, b_ in segments_of_run(r.steps):
            if tag is None:
                continue
            ends = _ends(r, b_ - 1)
            after = (r.steps[b_].hl_state if b_ < len(r.steps) else r.hl_final) if ends else None
            bands.append(Band(tag.pretty(), a, b_, ends, [], world_label(after) if after is not None else None))
    _tag(cols, bands)
    b0, e0 = _belief(r.initial_belief)
    actual0 = {world_label(r.initial_world): 1.0}
    rows = choose_rows([b0] + [c.belief for c in cols], [actual0] + [c.actual for c in cols], top)
    exact = _is_exact([r.initial_belief] + [st.belief for st in r.steps])
    init = _values(r.initial_belief)
    return Timeline(b0, e0, actual0, cols, bands, rows, None, None, [], init, {world_label(r.initial_world): 1}, exact)


def _ends(r: object, i: int) -> bool:
    steps = r.steps  # type: ignore[attr-defined]
    if i + 1 < len(steps):
        return any(e.kind == "end" for e in steps[i + 1].events)
    return any(e.kind == "end" for e in r.final_events)  # type: ignore[attr-defined]


def _tag(cols: list[Column], bands: list[Band]) -> None:
    for k, band in enumerate(bands):
        for i in range(band.start, min(band.end, len(cols))):
            cols[i].segment = k


def describe_column(t: Timeline, c: Column) -> str:
    """A column's exact values, one per line (the hover text)."""
    lines = [f"step {c.index}: {c.action}"]
    if c.segment is not None:
        lines.append(f"part of {t.segments[c.segment].label}")
    lines.append("belief after: " + ", ".join(f"{k} {v}" for k, v in c.exact.items()))
    if c.actual:
        lines.append("actually: " + ", ".join(f"{k} {prob(v)}" if v < 1 else k for k, v in c.actual.items()))
    if c.noise:
        lines.append(f"noise: {c.noise}")
    lines.extend(c.misread)
    return "\n".join(lines)


def witness_timeline(mapping: C.MappingDef, trace: Sequence[object]) -> Timeline | None:
    """A low-level witness trace (of verify-mapping) read through any sequence of refinements of
    ``mapping``, as a timeline; None for the empty witness, or when the theories break a rule on it."""
    from ..analysis.explain import any_refinement, explain_trace
    from ..diagnostics import ModelError
    from ..semantics.engine import Engine
    from ..semantics.model import Model

    if not trace:
        return None
    model = Model(mapping.low)
    try:
        seg = Engine(any_refinement(mapping), representation="beliefs", model=model)
        ex = explain_trace(list(trace), engine=None, segmenter=seg, model=model)  # type: ignore[arg-type]
    except ModelError:
        return None
    return from_explanation(ex)
