"""Every verdict, bound and misread sentence of the reports, phrased once, as plain text.

The terminal (render/), the HTML pages (html/), the JSON ("verdict", "summary", a misreading's
"message") and the CSV (a step's noise and misreadings) all take their sentences from here, so that
they say the same thing in the same words. A sentence is a :class:`Line`: plain text in parts, each
with a tone (emphasis, a warning, a failure) that a renderer may show as a colour or leave out;
``str(line)`` is the sentence. Nothing here knows of rich or HTML.

The words: a *misread* (a misreading) is z_h reading a mapped atom otherwise than the actual world
at the end of a high-level step (DESIGN.md); a step whose outcome is not the most likely one where
the robot actually was is *noise* (explain_text.noise says why). No other thing is called a misread.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Union

from ..numbers import short
from . import explain_text as say
from . import violations as words
from .render.worlds import belief_inline, trace_str, world_str

if TYPE_CHECKING:
    from ..analysis.explain import Explanation
    from ..analysis.explain.result import Misread
    from ..analysis.properties import PropertyResult
    from ..analysis.sampling import Run, SampleSummary
    from ..analysis.shards import Intervals
    from ..analysis.statistics import Analysis
    from ..analysis.verify import ActionError, Verification, Violation

Tone = Literal["", "strong", "good", "warn", "caution", "bad", "alert", "dim", "noise"]
"""How a part is emphasised: strong (bold), good (a verdict that holds), warn (a verdict that holds
only so far), caution (a bound, an ambiguity), bad (a failed verdict, a misreading), alert (an
error's words), dim (a side remark), noise (a noise note)."""


@dataclass(frozen=True)
class Line:
    """A sentence in parts, each ``(text, tone)``."""

    parts: tuple[tuple[str, Tone], ...]

    def __str__(self) -> str:
        return "".join(t for t, _ in self.parts)

    @property
    def tone(self) -> Tone:
        """The tone of the first emphasised part ('' when none is)."""
        return next((k for _, k in self.parts if k), "")


Part = Union[str, tuple[str, Tone]]


def line(*parts: Part) -> Line:
    """A Line from plain strings and ``(text, tone)`` pairs (empty parts left out)."""
    out: list[tuple[str, Tone]] = []
    for p in parts:
        q: tuple[str, Tone] = (p, "") if isinstance(p, str) else p
        if q[0]:
            out.append(q)
    return Line(tuple(out))


def texts(lines: Iterable[Line]) -> list[str]:
    return [str(x) for x in lines]


# ---------------------------------------------------------------- the exact analysis


def value(v: object) -> str:
    """A probability or expectation: a number, min and max over the agent's choices, or ∞."""
    from ..analysis.statistics import Interval

    if isinstance(v, Interval):
        if v.min == v.max:
            return f"{short(v.min)}  (the same for every strategy)"
        return f"min {short(v.min)}, max {short(v.max)}  (over the agent's choices)"
    if v is None:
        return "∞ (some runs never end)"
    return short(v)  # type: ignore[arg-type]


def _side(x: object, down: bool) -> str:
    """``x`` printed as a bound that stays true: a lower bound never rounded up, an upper one never
    rounded down (``at least 0.02439`` for 1/41, not 0.0244); a digit more where four would cross it."""
    from ..numbers import less

    text = short(x)  # type: ignore[arg-type]
    if not isinstance(x, (int, float)) and not hasattr(x, "denominator"):
        return text
    for digits in range(4, 18):
        text = short(x, digits)  # type: ignore[arg-type]
        core = text.removeprefix("≈")
        try:
            shown = float(core)
        except ValueError:
            return text  # p/q (exact), or a form such as 1 - ≈1e-16 that says its own gap
        if not (less(x, shown) if down else less(shown, x)):  # type: ignore[arg-type]
            return text
    return text


def at_least(x: object) -> str:
    return _side(x, True)


def at_most(x: object) -> str:
    return _side(x, False)


def between(lo: object, hi: object, gap: object = 0) -> str:
    """A value proven to lie in [lo, hi]: both ends, or one number and the width when they look alike
    (marked ≈ unless one end is that very number). ``gap``: the probability of the unexplored runs,
    which floats may have lost in ``hi - lo`` (1 minus 2e-26 is 1 in floats); a value is shown alone
    only when nothing is unexplored."""
    a, b = short(lo), short(hi)  # type: ignore[arg-type]
    width = hi - lo if hi != lo else gap  # type: ignore[operator]
    if a == b and not width:
        return a
    core_a, core_b = _looks(a), _looks(b)
    if core_a == core_b:
        shown = core_a if core_a in (a, b) else "≈" + core_a
        return f"{shown}  (proven to within {short(width)})"  # type: ignore[arg-type]
    return f"at least {at_least(lo)}, at most {at_most(hi)}"


def _looks(text: str) -> str:
    """What a number printed by ``short`` looks like to a reader: ``≈0.0244`` and ``1 - ≈1e-16``
    look like ``0.0244`` and ``1``."""
    import re

    m = re.fullmatch(r"(-?\d+) [-+] ≈1e-\d+", text)
    return m.group(1) if m else text.removeprefix("≈")


def bounded(v: object, top: object, gap: object = 0) -> str:
    """A value known to lie between ``v`` (the explored part's) and ``top``; for a program with
    choices both are intervals, and the minimum and the maximum over the agent's strategies each get
    their own bounds."""
    from ..analysis.statistics import Interval

    if isinstance(v, Interval) and isinstance(top, Interval):
        if v.min == v.max and top.min == top.max:
            return f"{between(v.min, top.min)}  (the same for every strategy)"
        # (each end has its own upper bound: no gap, which is the unexplored probability of some strategy)
        return f"min {between(v.min, top.min)}; max {between(v.max, top.max)}{CHOICES}"
    return between(v, top, gap)


def analysis_title(program: str) -> Line:
    return line(("exact analysis of ", "strong"), program)


def analysis_head(an: Analysis) -> list[Line]:
    """What was analysed and how: the representation, the size, and where exploration stopped."""
    rep = (
        f"support abstraction ({an.representation_reason})"
        if an.representation == "support"
        else f"beliefs with their weights ({an.representation_reason})"
    )
    out = [
        line(f"representation: {rep}"),
        line(
            f"states: {an.states}, transitions: {an.transitions}; numbers "
            f"{'exact (rationals)' if an.exact else 'in floating point'}"
        ),
    ]
    stop = analysis_stop(an)
    if stop is not None:
        out.append(stop)
    if an.ties:
        out.append(
            line(
                ("decided by rounding:", "warn"),
                f" {an.ties} comparisons of a float degree of belief with a number came within 1e-9 and were "
                "taken as equal; the runs may differ in exact arithmetic, and the values below are not exact "
                "(--exact decides)",
            )
        )
    if an.rounded:
        out.append(
            line(
                ("closed by rounding:", "warn"),
                f" {an.rounded} states were taken for one because their float beliefs agree to 12 digits, "
                "not proved equal; the values below are not exact (--exact decides)",
            )
        )
    return out


def analysis_stop(an: Analysis) -> Line | None:
    """The sentence that says the numbers are bounds, and why (None for a closed chain)."""
    if an.interrupted == "analysis":
        return line(
            ("partial result (interrupted during the analysis):", "warn"),
            " the chain was explored in full and the values below are computed; what is named "
            "in the note below was not",
        )
    if an.partial:
        return line(
            ("partial result (interrupted):", "warn"),
            " the numbers below cover the runs explored so far; "
            f"probability of reaching unexplored states: {value(an.unexplored)}",
        )
    if an.epsilon is not None:
        return line(
            f"stopped at --epsilon {an.epsilon:g}: the runs not followed to their end have probability "
            f"{value(an.unexplored)}; each value below is proven to lie in the interval shown"
        )
    if an.bound_hit:
        return line(
            (f"bound hit ({an.bound_hit}):", "caution"),
            " the numbers below cover only the runs within it; "
            f"probability of reaching unexplored states: {value(an.unexplored)}",
        )
    return None


CHOICES = "  (over the agent's choices)"


def diverged_at_most(an: Analysis) -> object:
    """What the diverged probability may grow to with the unexplored runs (each end of the interval
    over the agent's choices apart), at most 1."""
    from ..analysis.statistics import Interval, bounds

    d, u = an.diverged, an.unexplored
    if isinstance(d, Interval):
        return Interval(bounds(d.min, u)[1], bounds(d.max, u)[1])
    return bounds(d, u)[1]


def analysis_rows(an: Analysis) -> list[tuple[str, str]]:
    """The numbers of the analysis, (label, value), with their bounds when exploration stopped."""
    from ..analysis.statistics import Interval, bounds

    rows: list[tuple[str, str]] = []
    if an.bound_hit:
        # the unexplored runs may still end either way: each value lies between what the explored part
        # gives and that plus the probability of reaching the unexplored part
        for label, v, top in (
            ("termination probability", an.termination, an.termination_at_most),
            ("stuck probability", an.stuck, an.stuck_at_most),
        ):
            if top is None:  # nothing unexplored after all (interrupted at the very end)
                top = bounds(v, an.unexplored)[1] if not isinstance(v, Interval) else v
            gap = an.unexplored.max if isinstance(an.unexplored, Interval) else an.unexplored
            rows.append((label, bounded(v, top, gap)))
    else:
        rows.append(("termination probability", value(an.termination)))
        rows.append(("stuck probability", value(an.stuck)))
    never = "  (runs that never end)"
    if an.bound_hit:
        # the unexplored runs may diverge too: the explored part's value, up to that plus theirs
        rows.append(("diverged probability", bounded(an.diverged, diverged_at_most(an)) + never))
    else:
        rows.append(("diverged probability", value(an.diverged) + (never if an.diverged else "")))
    ex = an.expected_actions
    if an.bound_hit and ex is None:
        low = an.expected_at_least
        rows.append(
            (
                "expected number of actions",
                f"at least {at_least(low) if not isinstance(low, Interval) else value(low)}  (the unexplored runs, probability {value(an.unexplored)}, add more)"
                if low is not None
                else value(None),
            )
        )
    else:
        rows.append(("expected number of actions", value(ex)))
    if an.misread is not None:
        m = an.misread
        rows.append(
            ("misread probability", bounded(m.probability, m.at_most) if an.bound_hit else value(m.probability))
        )
    return rows


MISREAD_NOTE = (
    "note: misread = z_h reads a mapped atom otherwise than the true world at the end of some high-level step"
)
QUERIES_TITLE = "queries (probability that a run terminates with the formula true)"


def query_rows(an: Analysis) -> list[tuple[str, str]]:
    """Each --query and its probability (with its bounds when exploration stopped) and what it is about."""
    rows = []
    for r in an.queries:
        where = "in the true world" if r.about == "world" else "in the final belief"
        if an.bound_hit:
            val = bounded(r.probability, r.at_most)
        else:
            val = value(r.probability)
        rows.append((r.text, f"{val}  ({where})"))
    return rows


def analysis_notes(an: Analysis) -> list[str]:
    return [f"note: {n}" for n in an.notes] + ([f"note: {an.strategy_note}"] if an.strategy_note else [])


def hl_trace_rows(an: Analysis, limit: int = 10) -> list[tuple[str, str, str]]:
    """The most likely high-level traces: (probability, how they end, ⟨z_h⟩)."""
    return [(short(p), how, "⟨" + trace_str(tr) + "⟩") for tr, p, how in an.hl_traces[:limit]]


def hl_stat_lines(an: Analysis) -> list[str]:
    return [
        f"  {h.action}: runs {short(h.executions)} time(s) per run, "
        f"{short(h.expected_actions)} low-level actions on average"
        for h in an.hl_stats
    ]


def traces_title(an: Analysis) -> str:
    return f"most likely traces (of {len(an.traces)} shown, together {short(an.trace_mass)})"


def trace_status(status: str) -> str:
    """The mark after a trace that does not terminate: ' [stuck]', ' [diverged]'."""
    return "" if status == "terminated" else f" [{status}]"


# ---------------------------------------------------------------- an explanation

STOPPED = {
    None: "would go on",
    "stuck": "cannot go on: it is stuck",
    "diverged": "cannot go on: it loops for ever without acting",
}
VERDICT_TONE: dict[str, Tone] = {"complete": "good", "incomplete": "warn", "impossible": "bad"}


def explanation_title(ex: Explanation, trace_name: str) -> Line:
    against = ex.program or "any sequence of refinements"
    return line(
        ("explaining ", "strong"),
        trace_name,
        (" against ", "strong"),
        against,
        *((" through ", "strong"), ex.mapping or "") if ex.mapping else (),
    )


def verdict(ex: Explanation) -> Line:
    """The verdict on a trace in one sentence."""
    tone = VERDICT_TONE[ex.status]
    n = len(ex.trace)
    if ex.status == "complete":
        return line(("verdict: complete", tone), f" — all {n} actions are a whole run of the program")
    if ex.status == "incomplete":
        return line(
            ("verdict: incomplete", tone),
            f" — the {n} actions are a valid beginning of a run, but the program {STOPPED[ex.stopped]}",
        )
    f = ex.failure
    assert f is not None
    return line(("verdict: impossible", tone), f" at step {f.index} ({ex.trace[f.index].pretty()})")


def verdict_reasons(ex: Explanation) -> list[str]:
    """The lines under the verdict: what the program would do next and why, or why the trace fails."""
    if ex.status == "complete":
        return []
    if ex.status == "incomplete":
        return [f"next it would: {', '.join(say.alternatives(ex.next_steps)) or 'nothing'}"] + [
            f"because {say.decision(d)}" for d in ex.why
        ]
    f = ex.failure
    assert f is not None
    return [say.reason(f)] + [f"because {d}" if say.because(f) else d for d in say.details(f)]


def misread(m: Misread) -> Line:
    """A misreading: what z_h says, when, the belief, and what the actual world says (and its cause)."""
    said = m.atom if m.z_h else f"¬{m.atom}"
    really = f"¬{m.atom}" if m.z_h else m.atom
    where = f"after step {m.step}" if m.step >= 0 else "initially"
    return line(
        ("misread: ", "bad"),
        f"z_h reads {said} {where} (at the end of {m.hl_action.pretty()}), believed {short(m.belief)}, "
        f"but actually {really}" + (f": {say.cause(m)}" if m.cause else ""),
    )


def nature_probability(ex: Explanation) -> str | None:
    if ex.status == "impossible":
        return None
    return f"probability that nature makes exactly these choices: {short(ex.probability)}"


def noise_note(k: int, step: int, action: str, words_: str) -> str:
    return f"noise[{k}] step {step} {action}: {words_}"


def hl_blocked_line(ex: Explanation) -> Line | None:
    """That z_h cannot be executed at the high level (the action that is not possible there)."""
    if ex.hl_blocked is None:
        return None
    return line((ex.hl_blocked.describe(), "bad"))


def zh_line(ex: Explanation) -> Line:
    open_seg = [s for s in ex.segments if not s.complete]
    extra = f" and {open_seg[-1].hl_action.pretty()} in progress" if open_seg else ""
    return line(("z_h = ", "strong"), "⟨" + trace_str(ex.hl_trace) + "⟩", extra)


def hl_state_line(ex: Explanation) -> Line | None:
    if not ex.hl_states:
        return None
    return line(("high-level state after z_h  ", "strong"), world_str(ex.hl_states[-1]))


READINGS_TITLE = "at the end of each high-level step: z_h, the belief, the actual world"


def reading_lines(ex: Explanation) -> list[str]:
    """Per high-level step with readings: z_h's reading of each mapped atom, its belief, the actual world."""
    out = []
    for s in ex.segments:
        if not s.readings:
            continue
        parts = []
        for r in s.readings:
            said = r.atom if r.z_h else f"¬{r.atom}"
            if r.actual is None:
                actual = "the trace does not determine the actual world"
            elif r.actual == r.z_h:
                actual = "the actual world agrees"
            else:
                actual = "but actually " + ("¬" if r.z_h else "") + r.atom
            parts.append(f"{said} (B({r.atom}) = {short(r.belief)}, {actual})")
        out.append(f"{s.hl_action.pretty()} [{s.start}:{s.end}]: " + "; ".join(parts))
    return out


def segmentation_lines(ex: Explanation) -> list[Line]:
    """Whether the high-level reading is unique, and the other segmentations when it is not."""
    if ex.segmentations > 1:
        out = [line(("ambiguous:", "caution"), f" {ex.segmentations} segmentations explain the trace; the others:")]
        for alt in ex.alternatives:
            out.append(
                line(
                    "  "
                    + ", ".join(
                        f"{s.hl_action.pretty()} [{s.start}:{s.end}]" + ("" if s.complete else " (in progress)")
                        for s in alt
                    )
                )
            )
        return out
    if ex.segments:
        return [line(("the segmentation is unique", "dim"))]
    return []


def unexplained_lines(ex: Explanation) -> list[Line]:
    u = ex.unexplained
    if u is None:
        return []
    return [line(("unexplained from step ", "alert"), (str(u.index), "alert"), (": ", "alert"), say.unexplained(u))] + [
        line(f"  because {d}") for d in say.details(u)
    ]


# ---------------------------------------------------------------- sampled runs

RUN_STATUS: dict[str, tuple[str, Tone]] = {
    "terminated": ("terminated", "good"),
    "stuck": ("stuck", "bad"),
    "diverged": ("runs for ever without acting", "bad"),
    "limit": ("stopped at the action limit", "caution"),
}


def run_head(r: Run, seed: int | None = None, given_world: bool = False) -> list[Line]:
    """Where a sampled run starts: the true initial world (and how it was chosen), the initial
    belief, the high-level state."""
    how = (
        "given"
        if given_world
        else (f"drawn from the initial belief, seed {seed}" if seed is not None else "drawn from the initial belief")
    )
    out = [
        line(("true initial world  ", "strong"), world_str(r.initial_world), (f"  ({how})", "dim")),
        line(("initial belief      ", "strong"), belief_inline(r.initial_belief)),
    ]
    if r.hl_initial is not None:
        out.append(line(("high-level state    ", "strong"), world_str(r.hl_initial)))
    return out


def run_misreads(r: Run) -> list[Line]:
    """Where z_h misread the run's true world at the end of a high-level step."""
    return [line(("misread: ", "bad"), m.describe()) for m in r.misreads]


def samples_misread(s: SampleSummary) -> list[str]:
    """How many sampled runs misread the true world, with the Wilson interval, and what misread means."""
    freq = s.misread_frequency()
    if freq is None or not s.runs:
        return []
    return [
        f"misread in {s.misread_runs} runs ({100 * freq.value:.1f}%), "
        f"95% Wilson interval [{short(freq.low)}, {short(freq.high)}]",
        MISREAD_NOTE,
    ]


def run_final(r: Run) -> Line | None:
    if r.hl_initial is None or r.hl_final is None:
        return None
    return line(("final high-level state  ", "strong"), world_str(r.hl_final))


def run_outcome(r: Run) -> Line:
    """How a sampled run ended, after how many actions, and its probability."""
    n = len(r.steps)
    done = f"after {n} action{'s' if n != 1 else ''}"
    if r.status == "diverged":
        return line(
            ("diverged", "bad"),
            f" {done}: the program loops for ever without acting; probability of this run {short(r.probability)}",
        )
    return line(RUN_STATUS[r.status], f" {done}; probability of this run {short(r.probability)}")


def run_reason(r: Run) -> str | None:
    return r.reason if r.reason and r.status != "diverged" else None


def run_zh(r: Run) -> Line:
    n = len(r.steps)
    return line(
        ("z_h = ", "strong"),
        "⟨" + trace_str(r.hl_trace()) + "⟩",
        f"   ({len(r.hl_trace())} high-level, {n} low-level actions)",
    )


def samples_head(s: SampleSummary) -> Line:
    n = s.runs
    st = s.status
    pct = (lambda k: f"{100 * st[k] / n:.1f}%") if n else (lambda k: "–")
    seeded = ""
    if s.seed is not None:
        seeded = f" (per-run seeds from {s.seed})" if s.intervals is not None else f" (seed {s.seed})"
    return line(
        (f"{n} runs", "strong"),
        seeded,
        f": terminated {st['terminated']} ({pct('terminated')}), stuck {st['stuck']} "
        f"({pct('stuck')}), action limit {st['limit']} ({pct('limit')})"
        + (f", run for ever without acting {st['diverged']} ({pct('diverged')})" if st["diverged"] else ""),
    )


def samples_lengths(s: SampleSummary) -> str | None:
    if not s.runs:
        return None
    lens = s.lengths
    return f"run length: mean {s.mean_length():.2f}, min {min(lens)}, max {max(lens)}"


INTERVALS_TITLE = "95% confidence intervals (Wilson for probabilities, Student's t for the mean)"


def interval(e: object) -> str:
    lo, hi = e.low, e.high  # type: ignore[attr-defined]
    if lo == -math.inf or hi == math.inf:
        return "unbounded (fewer than 2 runs)"
    return f"[{short(lo)}, {short(hi)}]"


def interval_rows(iv: Intervals, n: int) -> list[tuple[str, str, str]]:
    """(what, estimate, 95% interval) for each outcome and the mean run length."""
    names = {"terminated": "terminated", "stuck": "stuck", "limit": "action limit", "diverged": "run for ever"}
    rows = []
    for k, e in iv.probabilities.items():
        if k == "diverged" and not e.value:
            continue
        rows.append((names[k], short(e.value), interval(e)))
    rows.append(("mean run length", f"{iv.mean_length.value:.2f}" if n else "–", interval(iv.mean_length)))
    return rows


def precision_line(iv: Intervals, n: int) -> Line | None:
    if iv.precision is None:
        return None
    batches = f"{iv.batches} batch" + ("" if iv.batches == 1 else "es")
    if iv.met:
        return line(f"stopped after {n} runs ({batches}): every half-width is at most {short(iv.precision)}")
    return line(
        (
            f"precision {short(iv.precision)} not reached after {n} runs ({batches}): "
            "raise --samples, or ask for less precision",
            "caution",
        )
    )


def frequent_rows(counts: object, n: int, top: int, ci: bool) -> list[list[str]]:
    """The most frequent traces: runs, share, (95% interval,) ⟨trace⟩."""
    from ..analysis.confidence import wilson

    rows = []
    for tr, c in counts.most_common(top):  # type: ignore[attr-defined]
        e = wilson(c, n)
        cells = [str(c), f"{100 * c / n:.1f}%"] + ([f"{100 * e.low:.1f}–{100 * e.high:.1f}%"] if ci else [])
        rows.append(cells + ["⟨" + ", ".join(tr) + "⟩"])
    return rows


# ---------------------------------------------------------------- a mapping's verification


def sound_word(v: Verification, x: bool | None) -> tuple[str, Tone]:
    if x is None and v.errors:
        return ("unknown (the exploration stopped at an error)", "caution")
    if x is None:
        return ("no violation (bounded)", "caution")
    return ("yes", "good") if x else ("no", "bad")


def verification_title(v: Verification) -> Line:
    return line(("verify-mapping ", "strong"), v.mapping)


def verification_verdict(v: Verification) -> Line:
    return line(("sound: ", "strong"), sound_word(v, v.sound), ("   complete: ", "strong"), sound_word(v, v.complete))


def threshold_line(v: Verification) -> str:
    if v.threshold == 1:
        return "m-isomorphism by Know (θ = 1): every high-level atom known true or known false"
    th = short(v.threshold)
    return (
        f"θ-isomorphism, θ = {th}: each high-level atom believed (through m) to at least {th} to be as the "
        "high level says"
    )


def explored_line(v: Verification) -> str:
    rep = (
        "support abstraction (exact: the refinements' conditions are Know-based)"
        if v.representation == "support"
        else "beliefs with weights"
    )
    return (
        f"explored {v.pairs} pair{'s' if v.pairs != 1 else ''} of high-level state and low-level belief, "
        f"{v.hl_actions} ground high-level action{'s' if v.hl_actions != 1 else ''}, {v.ll_states} low-level "
        f"states in their refinements; {rep}"
    )


ERRORS_LINE = "the exploration stopped: the theories break a rule of the semantics"


def bound_line(v: Verification) -> Line | None:
    """That the verdict holds only for the pairs explored, with the margin; or the margin alone."""
    if v.errors:
        return None
    if v.bounded:
        margin = f"; the smallest belief margin above θ seen is {short(v.margin)}" if v.margin is not None else ""
        return line(
            ("bounded", "caution"),
            f" ({', '.join(v.bounds or [v.bound_reason or ''])}): the verdict holds for the pairs explored, most likely first, to high-level "
            f"depth {v.depth} ({v.expanded} pairs expanded); {v.queued} pair{'s' if v.queued != 1 else ''} found "
            f"were not explored{margin}",
        )
    if v.margin is not None:
        return line(f"the smallest belief margin above θ seen is {short(v.margin)}")
    return None


ERROR_BY_CONSTRUCTION = "abstraction error: 0 for every action, by construction (θ = 1: what the agent knows is true)"
ERROR_TITLE = (
    "abstraction error: the probability that the refinement ends where a mapped atom is in fact not as the "
    "high level says; introduced: from a true world that agreed with the high level before the action, "
    "inherited: from one that already disagreed"
)


def error_columns(errors: Sequence[ActionError]) -> tuple[str, ...]:
    """The columns of the error table: an "unexplored" column only where some refinement was cut."""
    cut = ("unexplored",) if any(e.unexplored for e in errors) else ()
    return ("action", "abstraction error", "introduced", "inherited", *cut, "largest after the high-level trace")


def error_rows(errors: Sequence[ActionError]) -> list[tuple[str, ...]]:
    """The abstraction error per ground high-level action, one row per action in the columns of
    :func:`error_columns`: the action, the error ("at least" when only a lower bound), its introduced and
    inherited parts, the unexplored probability where a refinement was cut, and where it is largest."""
    cut = any(e.unexplored for e in errors)
    rows: list[tuple[str, ...]] = []
    for e in errors:
        if e.error is None:
            rows.append((e.action.pretty(), "—", "", "", *([""] if cut else []), e.note or ""))
            continue
        val = f"at least {at_least(e.error)}" if e.bounded else short(e.error)
        parts = [short(x) if x is not None else "" for x in (e.introduced, e.inherited)]
        if cut:
            parts.append(f"≤ {short(e.unexplored)}" if e.unexplored else "")
        if e.by_construction:
            where = "0 by construction"
        elif e.error == 0:
            where = ""
        else:
            where = f"⟨{trace_str(e.hl_trace)}⟩"
        rows.append((e.action.pretty(), val, *parts, where))
    return rows


def error_note(errors: Sequence[ActionError]) -> str | None:
    """The line under the error table when some error is only a lower bound."""
    if not any(e.bounded for e in errors):
        return None
    more = (
        "; at the pair shown it is at most that plus the unexplored probability"
        if any(e.unexplored for e in errors)
        else ""
    )
    return f"at least: a refinement of the action was cut short (a bound or --epsilon), so the error is only a lower bound{more}"


def error_head(v: Verification) -> str | None:
    """The sentence above the error table (None: no table; ERROR_BY_CONSTRUCTION says it all)."""
    if v.errors or not v.action_errors:
        return None
    if all(e.by_construction for e in v.action_errors):
        return ERROR_BY_CONSTRUCTION
    return ERROR_TITLE


def violations_head(v: Verification) -> str | None:
    listed = v.all_violations if v.all_violations is not None else v.violations
    if not listed:
        return None
    n = v.found
    groups = len(v.violations) + v.truncated
    head = f"{n} violation{'s' if n != 1 else ''}"
    if v.all_violations is None and n != groups:
        head += f", in {groups} group{'s' if groups != 1 else ''} by kind and high-level action (--all lists every one)"
    return head


def violation_title(k: int, x: Violation) -> str:
    return f"[{k}] {x.kind}"


def violation_again(v: Verification, x: Violation) -> str:
    if x.occurrences > 1 and v.all_violations is None:
        return f" (and {x.occurrences - 1} more of this kind and action; this witness is the shortest)"
    return ""


def violation_lines(v: Verification, x: Violation) -> list[str]:
    """The lines under a violation's message: its details, the high-level trace, the witness, the replay."""
    out = list(words.details(x))
    out.append(f"high-level trace: ⟨{trace_str(x.hl_trace)}⟩")
    out.append(
        f"low-level witness: ⟨{trace_str(x.ll_trace)}⟩" if x.ll_trace else "low-level witness: ⟨⟩ (the initial belief)"
    )
    return out


def replay(v: Verification, x: Violation) -> str | None:
    if not x.ll_trace:
        return None
    return f"replay: dsctl explain trace '{', '.join(str(a) for a in x.ll_trace)}' --map {v.mapping}"


def truncated_line(v: Verification) -> str | None:
    if v.truncated and v.all_violations is None:
        return f"… and {v.truncated} more group{'s' if v.truncated != 1 else ''} (see --all)"
    return None


# ---------------------------------------------------------------- temporal properties


PROPERTIES_NOTE_UNEXPLORED = (
    "exploration stopped before every run ended: each value is the interval it is proven to lie in "
    "(the unexplored runs counted as failing, then as satisfying the property)"
)


def property_value(r: PropertyResult) -> str:
    """A property's value: a probability or expected number of actions, with its proven bounds;
    for a program with choices the minimum and maximum over the agent's strategies."""
    from ..analysis.statistics import Interval

    if r.property.syntax.kind == "R" and r.at_most is None:
        return f"at least {at_least(r.value)}" if r.value != math.inf else "∞ (some runs never reach it)"
    if r.property.syntax.kind == "R" and isinstance(r.at_most, Interval) and None in (r.at_most.min, r.at_most.max):
        lo = r.value
        return f"min at least {at_least(lo.min)}, max at least {at_least(lo.max)}{CHOICES}"
    if r.unexplored:
        return bounded(r.value, r.at_most)
    if r.value == math.inf:
        return "∞ (some runs never reach it)"
    return value(r.value)


def property_verdict(r: PropertyResult) -> Line:
    """holds / fails / undecided (within the bounds), for a property with a bound; empty otherwise."""
    if not r.property.bounded:
        return line()
    if r.holds is True:
        return line(("holds", "good"))
    if r.holds is False:
        return line(("fails", "bad"))
    if r.tied:
        return line(
            ("undecided", "caution"),
            " (a float degree of belief within 1e-9 of a number decided a comparison; --exact decides)",
        )
    return line(("undecided", "caution"), " within the proven bounds")


def property_witness(r: PropertyResult) -> str | None:
    """The witness of a property: the most probable run that satisfies it (or, for a bound that
    fails, violates it), as far as it decides the property."""
    w = r.witness
    if w is None:
        return None
    how = "satisfies" if w.satisfies else "violates"
    run = {"terminated": "run", "stuck": "run (stuck)", "decided": "beginning of a run"}[w.ends]
    actions = ", ".join(str(a) for a in w.trace) or "no action (the initial state decides it)"
    return f"the most probable {run} that {how} it ({short(w.probability)}): {actions}"


def property_replay(r: PropertyResult, program: str, mapping: str | None) -> str | None:
    w = r.witness
    if w is None or not w.trace:
        return None
    extra = f" --map {mapping}" if mapping else ""
    return f"replay: dsctl explain trace '{', '.join(str(a) for a in w.trace)}' --program {program}{extra}"
