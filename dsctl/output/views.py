"""Each result of a command in every format dsctl shows it in (text, JSON, and the HTML and CSV files),
as one :class:`View` that ``cli.app.emit`` writes: the commands say what they computed, this module how
it looks. Each format is built only when it is asked for."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .. import core as C
    from ..analysis.explain import Explanation
    from ..analysis.monitor import MonitorEnd, MonitorStep
    from ..analysis.sampling import Run, SampleSummary
    from ..analysis.statistics import Analysis
    from ..analysis.verify import Verification
    from .jsonout.online import OnlineRun, OnlineStep
    from .timeline import Timeline


@dataclass(frozen=True)
class View:
    """One result: ``text`` prints it on a console, ``json`` gives its JSON object (``json_line``: on
    one line, an object of a JSON-lines stream; None: nothing in JSON, as a text-only heading),
    ``html`` and ``csv`` the text of those files (None: the command does not write that file)."""

    text: Callable[[Any], None]
    json: Callable[[], object] | None
    html: Callable[[], str] | None = None
    csv: Callable[[], str] | None = None
    json_line: bool = False


def analysis_view(an: Analysis, program: str) -> View:
    """``run --enumerate``: the analysis of every run."""
    from .html.analysis import analysis_report
    from .jsonout.analysis import analysis_json
    from .render import analysis as render_analysis

    return View(
        text=lambda out: render_analysis.analysis(out, an, program),
        json=lambda: analysis_json(an),
        html=lambda: analysis_report(an, program),
    )


def interrupted_view(program: str, states: int, transitions: int) -> View:
    """``run --enumerate`` stopped by Ctrl-C in the analysis before its first probability: the size of
    the chain explored, and that no value was computed (no HTML: there is nothing to show in it)."""
    from .jsonout.analysis import interrupted_json
    from .render import analysis as render_analysis

    return View(
        text=lambda out: render_analysis.interrupted_before_values(out, program, states, transitions),
        json=lambda: interrupted_json(states, transitions),
    )


def run_view(
    r: Run,
    program: str,
    seed: int | None,
    *,
    given_world: bool,
    intents: Callable[[], dict[str, list[str]]],
    noise: Callable[[], dict[int, str]],
) -> View:
    """One sampled run; ``intents`` and ``noise`` (what the text and the timeline add) asked only when
    a format needs them."""
    from .jsonout.runs import single_run_json
    from .render import runs as render_runs

    @cache
    def tl() -> Timeline:  # the HTML report and the CSV share it
        from . import timeline

        return timeline.from_run(r, noise=noise())

    def html() -> str:
        from .html.runs import run_report

        return run_report(r, tl(), program, seed, given_world=given_world)

    def csv() -> str:
        from .csvout import beliefs_csv

        return beliefs_csv(tl())

    return View(
        text=lambda out: render_runs.run(out, r, intents=intents(), seed=seed, given_world=given_world),
        json=lambda: single_run_json(r, seed),
        html=html,
        csv=csv,
    )


def samples_view(summary: SampleSummary, program: str, top: int) -> View:
    """Many sampled runs (``--samples``, sharded or not)."""
    from .html.runs import samples_report
    from .jsonout.runs import samples_json
    from .render import runs as render_runs

    return View(
        text=lambda out: render_runs.samples(out, summary, top),
        json=lambda: samples_json(summary, top),
        html=lambda: samples_report(summary, program, top),
    )


def explanation_view(ex: Explanation, name: str) -> View:
    """``explain trace``: the verdict on a trace, step by step."""
    from .jsonout.explanation import explanation_json
    from .render.explanation import explanation

    @cache
    def tl() -> Timeline:  # the HTML report and the CSV share it
        from . import timeline

        return timeline.from_explanation(ex)

    def html() -> str:
        from .html.explanation import explanation_report

        return explanation_report(ex, tl(), name)

    def csv() -> str:
        from .csvout import beliefs_csv

        return beliefs_csv(tl())

    return View(text=lambda out: explanation(out, ex, name), json=lambda: explanation_json(ex), html=html, csv=csv)


def verification_view(v: Verification, mapping: C.MappingDef) -> View:
    """``verify-mapping``: the verdict, the violations and the abstraction errors; the HTML report
    shows the first violations' witnesses as timelines."""
    from .jsonout.verification import verification_json
    from .render.verification import verification

    def html() -> str:
        from .html.verification import TIMELINES, listed_violations, verification_report
        from .timeline import witness_timeline

        return verification_report(v, [witness_timeline(mapping, x.ll_trace) for x in listed_violations(v)[:TIMELINES]])

    return View(text=lambda out: verification(out, v), json=lambda: verification_json(v), html=html)


def monitor_step_view(st: MonitorStep, exact: bool) -> View:
    """``monitor``: one action as it is checked (a line of a JSON-lines stream)."""
    from .jsonout.monitor import monitor_step_json
    from .render.monitor import monitor_step

    return View(text=lambda out: monitor_step(out, st), json=lambda: monitor_step_json(st, exact), json_line=True)


def monitor_end_view(end: MonitorEnd) -> View:
    """``monitor``: the verdict once the actions end (or one is impossible)."""
    from .jsonout.monitor import monitor_end_json
    from .render.monitor import monitor_end

    return View(text=lambda out: monitor_end(out, end), json=lambda: monitor_end_json(end), json_line=True)


def online_head_view(program: str, executor: str, shown: Callable[[str], str]) -> View:
    """``run --online``: what performs the actions (text only); ``shown`` escapes what the user typed."""
    from .render.online import online_head

    return View(text=lambda out: online_head(out, program, executor, shown), json=None)


def online_step_view(st: OnlineStep) -> View:
    """``run --online``: one action the executor performed (a line of a JSON-lines stream)."""
    from .jsonout.online import online_step_json
    from .render.online import online_step

    return View(text=lambda out: online_step(out, st), json=lambda: online_step_json(st), json_line=True)


def online_end_view(r: OnlineRun, refined: bool, shown: Callable[[str], str]) -> View:
    """``run --online``: how the run ended; ``shown`` escapes what the executor said."""
    from .jsonout.online import online_end_json
    from .render.online import online_end

    return View(text=lambda out: online_end(out, r, refined, shown), json=lambda: online_end_json(r), json_line=True)
