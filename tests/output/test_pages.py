"""Every page kind says what the terminal says (issue 17, item 6): the verdict, bound and misread
sentences come from dsctl.output.phrases, and the terminal and the HTML page of the same command
show the same strings; in a headless browser the visible text of each page contains them."""

from __future__ import annotations

import html
import json
import re
from collections.abc import Callable
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from dsctl.cli import main
from dsctl.output import phrases as say
from dsctl.output import violations as words

from .test_html import _browser, _errors, needs_chromium

ROOT = Path(__file__).resolve().parents[2]
GRIPPER = "domains/gripper"
TOGGLE = "domains/textbook/toggle.bat"

BLOCKS = {"p", "div", "li", "ul", "td", "th", "tr", "table", "h1", "h2", "br", "pre", "title"}


class _Text(HTMLParser):
    """The text a reader sees: no script, style or SVG; a space between blocks and cells."""

    def __init__(self) -> None:
        super().__init__()
        self.out: list[str] = []
        self.hidden = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in ("script", "style", "svg", "head"):
            self.hidden += 1
        elif tag in BLOCKS:
            self.out.append(" ")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("script", "style", "svg", "head"):
            self.hidden -= 1
        elif tag in BLOCKS:
            self.out.append(" ")

    def handle_data(self, data: str) -> None:
        if not self.hidden:
            self.out.append(data)


def visible(page: str) -> str:
    p = _Text()
    p.feed(page)
    return norm("".join(p.out))


def norm(s: str) -> str:
    return " ".join(s.split())


def region(page: str, id_: str) -> str:
    """The visible text of the element with this id (a div; nested divs are counted)."""
    start = page.index(f'id="{id_}"')
    start = page.rindex("<", 0, start)
    depth, pos = 0, start
    for m in re.finditer(r"<(/?)div\b", page[start:]):
        depth += -1 if m.group(1) else 1
        if depth == 0:
            pos = start + m.end()
            break
    return visible(page[start:pos])


# ---------------------------------------------------------------- the five page kinds


@dataclass
class Case:
    terminal: str
    page: str
    path: Path
    sentences: list[str]
    result: Any


def _capture(monkeypatch: pytest.MonkeyPatch, module: str, name: str) -> dict[str, Any]:
    """Record the result a report function is given (the CLI imports it when it writes the page)."""
    import importlib

    mod = importlib.import_module(module)
    real = getattr(mod, name)
    seen: dict[str, Any] = {}

    def spy(*args: Any, **kw: Any) -> str:
        seen["args"] = args
        return str(real(*args, **kw))

    monkeypatch.setattr(mod, name, spy)
    return seen


def _case(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    args: list[str],
    module: str,
    name: str,
    sentences: Callable[[Any], list[str]],
) -> Case:
    monkeypatch.chdir(ROOT)
    seen = _capture(monkeypatch, module, name)
    out = tmp_path / "page.html"
    res = CliRunner().invoke(main, [*args, "--html", str(out), "--force"])
    assert res.exit_code in (0, 1, 3), res.output
    result = seen["args"][0]
    return Case(res.stdout, out.read_text(encoding="utf-8"), out, sentences(result), result)


def analysis_sentences(an: Any) -> list[str]:
    out = [str(x) for x in say.analysis_head(an)]
    out += [f"{label} {v}" for label, v in say.analysis_rows(an)]
    out += [f"{q} {v}" for q, v in say.query_rows(an)]
    out += say.analysis_notes(an) + [" ".join(r) for r in say.hl_trace_rows(an)]
    if an.misread is not None:
        out.append(say.MISREAD_NOTE)
    if an.traces:
        out.append(say.traces_title(an))
    return out


def explanation_sentences(ex: Any) -> list[str]:
    out = [str(say.verdict(ex)), *say.verdict_reasons(ex), *(str(say.misread(m)) for m in ex.misread)]
    chance = say.nature_probability(ex)
    out += [chance] if chance else []
    if ex.mapping is not None:
        out.append(str(say.zh_line(ex)))
        out += [str(x) for x in [say.hl_state_line(ex)] if x is not None]
        out += say.reading_lines(ex) + [str(x) for x in say.segmentation_lines(ex) + say.unexplained_lines(ex)]
    return out


def run_sentences(r: Any) -> list[str]:
    out = [str(x) for x in say.run_head(r, 3)] + [str(say.run_outcome(r))]
    out += [say.run_reason(r) or ""] + [str(x) for x in [say.run_final(r)] if x is not None]
    return out + ([str(say.run_zh(r))] if r.hl_initial is not None else [])


def samples_sentences(s: Any) -> list[str]:
    out = [str(say.samples_head(s)), say.samples_lengths(s) or ""]
    if s.intervals is not None:
        out.append(say.INTERVALS_TITLE)
        out += [" ".join(r) for r in say.interval_rows(s.intervals, s.runs)]
        done = say.precision_line(s.intervals, s.runs)
        out += [str(done)] if done is not None else []
    ci = s.intervals is not None
    out += [" ".join(r) for r in say.frequent_rows(s.traces, s.runs, 5, ci)]
    out += [" ".join(r) for r in say.frequent_rows(s.hl_traces, s.runs, 5, ci)]
    return out


def verification_sentences(v: Any) -> list[str]:
    out = [str(say.verification_verdict(v)), say.threshold_line(v), say.explored_line(v)]
    out += [str(x) for x in [say.bound_line(v)] if x is not None]
    head = say.error_head(v)
    if head is not None:
        out.append(head)
        if head != say.ERROR_BY_CONSTRUCTION:
            out += [" ".join(r).strip() for r in say.error_rows(v.action_errors)]
    out += [x for x in [say.violations_head(v)] if x]
    for k, x in enumerate(v.violations, 1):
        out += [say.violation_title(k, x), words.message(x) + say.violation_again(v, x)]
        out += say.violation_lines(v, x) + [x for x in [say.replay(v, x)] if x]
    return out


CASES: dict[str, tuple[list[str], str, str, Callable[[Any], list[str]]]] = {
    "analysis": (
        ["run", f"{GRIPPER}/retry.golog", "--enumerate"],
        "dsctl.output.html.analysis",
        "analysis_report",
        analysis_sentences,
    ),
    "analysis-hl": (
        ["run", f"{GRIPPER}/pick.golog", "--enumerate", "--query", "Holding"],
        "dsctl.output.html.analysis",
        "analysis_report",
        analysis_sentences,
    ),
    "run": (
        ["run", f"{GRIPPER}/pick.golog", "--seed", "3"],
        "dsctl.output.html.runs",
        "run_report",
        run_sentences,
    ),
    "samples": (
        ["run", f"{GRIPPER}/pick.golog", "--samples", "120", "--precision", "0.2", "--seed", "1"],
        "dsctl.output.html.runs",
        "samples_report",
        samples_sentences,
    ),
    "explanation": (
        ["explain", "trace", f"{GRIPPER}/z_false_positive.trace", "--program", f"{GRIPPER}/pick.golog"],
        "dsctl.output.html.explanation",
        "explanation_report",
        explanation_sentences,
    ),
    "explanation-impossible": (
        ["explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/goto.golog"],
        "dsctl.output.html.explanation",
        "explanation_report",
        explanation_sentences,
    ),
    "verification": (
        ["verify-mapping", f"{GRIPPER}/pick.map"],
        "dsctl.output.html.verification",
        "verification_report",
        verification_sentences,
    ),
    "verification-bounded": (
        ["verify-mapping", f"{GRIPPER}/pick.map", "--threshold", "0.95", "--max-pairs", "40"],
        "dsctl.output.html.verification",
        "verification_report",
        verification_sentences,
    ),
}


@pytest.fixture(params=sorted(CASES))
def case(request: pytest.FixtureRequest, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Case:
    args, module, name, sentences = CASES[request.param]
    return _case(tmp_path, monkeypatch, args, module, name, sentences)


def test_terminal_and_page_say_the_same_sentences(case: Case) -> None:
    term, page = norm(case.terminal), visible(case.page)
    assert len(case.sentences) >= 3
    for s in case.sentences:
        assert norm(s) in term, f"not on the terminal: {s!r}"
        assert norm(s) in page, f"not on the page: {s!r}"


@needs_chromium
def test_page_in_a_headless_browser(case: Case, tmp_path: Path) -> None:
    res = _browser(tmp_path, case.path, "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    assert 'data-ready="yes"' in res.stdout, "the page's script did not run"
    assert not _errors(res), _errors(res)
    seen = visible(res.stdout)
    for s in case.sentences:
        assert norm(s) in seen, f"the browser does not show: {s!r}"


# ---------------------------------------------------------------- what each page used to get wrong


def _invoke(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, *args: str) -> tuple[str, str]:
    monkeypatch.chdir(ROOT)
    out = tmp_path / "p.html"
    res = CliRunner().invoke(main, [*args, "--html", str(out), "--force"])
    assert res.exit_code in (0, 1, 3), res.output
    return res.stdout, out.read_text(encoding="utf-8")


def test_bounded_analysis_page_shows_the_bounds_and_no_infinity(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    term, page = _invoke(tmp_path, monkeypatch, "run", f"{GRIPPER}/retry.golog", "--enumerate")
    text = visible(page)
    assert "stopped at --epsilon" in term
    assert "∞" not in text
    assert "expected number of actions at least 2.6558" in text
    assert re.search(r"stuck probability at least 0, at most 1\.1\d*e-16", text), text


def test_misread_is_in_the_verdict_box_and_marks_its_segment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    args = ("explain", "trace", f"{GRIPPER}/z_false_positive.trace", "--program", f"{GRIPPER}/pick.golog")
    term, page = _invoke(tmp_path, monkeypatch, *args)
    sentence = "misread: z_h reads Holding after step 1 (at the end of pick()), believed 0.973, but actually ¬Holding"
    assert sentence in term
    assert sentence in region(page, "verdict") and "false positive" in region(page, "verdict")
    # the z_h segment pick() is marked as misread, and so is step 1, where it ends; grasp(slip) at
    # step 0 went off: it is noise, which is not called a misread
    assert page.count('class="seg misread"') == 1
    assert page.count('class="misread"') == 1 and 'data-tip="t-m1"' in page and 'data-tip="t-m0"' not in page
    assert 'data-tip="t-n0"' in page and 'data-tip="t-n1"' in page
    assert "◆" not in page
    tips = json.loads(page.split('id="data">', 1)[1].split("</script>", 1)[0])["tips"]
    assert tips["t-n0"].startswith("step 0 grasp(slip): noise: went off (in the actual world")
    assert "misread" not in tips["t-n0"] and "misread" not in tips["t-c0"]
    assert tips["t-m1"] == f"step 1 sense(yes): {sentence}: the reading at step 1 (sense(yes)) was a false positive"


def test_noise_of_a_sampled_run_is_judged_against_its_true_world(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # seed 1: grasp(slip) in the empty world, then sense(no): the first went off where the robot was
    # (a run knows its true world); against the belief it would only "disagree with the most likely world"
    term, page = _invoke(tmp_path, monkeypatch, "run", f"{GRIPPER}/pick.golog", "--seed", "1")
    assert "0  grasp(slip)" in term
    tips = json.loads(page.split('id="data">', 1)[1].split("</script>", 1)[0])["tips"]
    assert (
        tips["t-n0"]
        == "step 0 grasp(slip): noise: went off (in the actual world {} (no atom true): grasp(ok): 4/5, this one: 1/5)"
    )
    assert not any("most likely world" in v for v in tips.values())
    assert "misread" not in visible(page)  # a run has no misreadings to mark: the key leaves the mark out


def test_explanation_page_of_a_stuck_trace_says_it_cannot_go_on(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    prog = tmp_path / "s.golog"
    prog.write_text(f'theory "{ROOT / TOGGLE}";\nlook(); ?(Know(On)); flip()\n')
    term, page = _invoke(tmp_path, monkeypatch, "explain", "trace", "look(off)", "--program", str(prog))
    said = "the program cannot go on: it is stuck"
    assert said in norm(term)
    assert said in region(page, "verdict") and "would go on" not in visible(page)


def test_verify_page_shows_threshold_error_table_margin_and_witnesses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, page = _invoke(
        tmp_path, monkeypatch, "verify-mapping", f"{GRIPPER}/pick.map", "--threshold", "0.95", "--max-pairs", "40"
    )
    text = visible(page)
    assert "θ-isomorphism, θ = 0.95" in region(page, "verdict")
    assert "the smallest belief margin above θ seen is" in region(page, "verdict")
    assert 'id="errors"' in page and "pick()" in visible(page.split('id="errors"', 1)[1].split("</table>", 1)[0])
    assert "sound: no violation (bounded)" in text
    _, page = _invoke(tmp_path, monkeypatch, "verify-mapping", f"{GRIPPER}/pick.map")
    text = visible(page)
    assert "m-isomorphism by Know (θ = 1)" in text
    assert "low-level witness: ⟨grasp(ok), sense(yes)⟩" in text
    assert "replay: dsctl explain trace 'grasp(ok), sense(yes)'" in text
    table = visible(page.split('id="errors"', 1)[1].split("</table>", 1)[0])
    assert "introduced inherited" in table and "pick() at least 0.02439 0.0244 0" in table and "⟨⟩" in table


def test_samples_page_shows_intervals_and_high_level_traces(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _, page = _invoke(
        tmp_path, monkeypatch, "run", f"{GRIPPER}/pick.golog", "--samples", "120", "--precision", "0.2", "--seed", "1"
    )
    text = visible(page)
    assert say.INTERVALS_TITLE in text and 'id="intervals"' in page
    assert re.search(r"mean run length \d\.\d\d \[\d", text)
    assert 'id="hl"' in page and "⟨pick()⟩" in visible(page.split('id="hl"', 1)[1])


def test_phrases_are_plain_text() -> None:
    line = say.line(("verdict: complete", "good"), " — all 2 actions")
    assert str(line) == "verdict: complete — all 2 actions" and line.tone == "good"
    assert html.escape(str(say.line("<b>"))) == "&lt;b&gt;"


# ---------------------------------------------------------------- JSON and CSV say it in the same words


def _both(monkeypatch: pytest.MonkeyPatch, *args: str) -> tuple[str, dict[str, Any]]:
    monkeypatch.chdir(ROOT)
    r = CliRunner()
    term = r.invoke(main, list(args))
    js = r.invoke(main, [*args, "--json"])
    assert term.exit_code == js.exit_code and term.exit_code in (0, 1, 3), term.output
    return norm(term.stdout), json.loads(js.stdout)


def test_json_has_the_terminal_sentences(monkeypatch: pytest.MonkeyPatch) -> None:
    term, js = _both(monkeypatch, "run", f"{GRIPPER}/retry.golog", "--enumerate")
    assert js["bound_sentence"] and norm(js["bound_sentence"]) in term
    rows = {r["label"]: r["text"] for r in js["summary"]}
    assert rows["stuck probability"] == "at least 0, at most 1.127e-16"
    assert all(norm(f"{label} {text}") in term for label, text in rows.items())
    term, js = _both(monkeypatch, "run", f"{GRIPPER}/pick.golog", "--enumerate", "--query", "Holding")
    assert "misread probability" in {r["label"] for r in js["summary"]}
    assert norm(f"Holding {js['queries'][0]['text']}") in term
    term, js = _both(monkeypatch, "run", "domains/robot/robot.golog", "--enumerate")
    assert js["bound_sentence"] is None and js["summary"][0] == {"label": "termination probability", "text": "1"}
    args = ("explain", "trace", f"{GRIPPER}/z_false_positive.trace", "--program", f"{GRIPPER}/pick.golog")
    term, js = _both(monkeypatch, *args)
    assert js["verdict"] == "verdict: complete — all 2 actions are a whole run of the program"
    assert js["verdict"] in term and js["verdict_reasons"] == []
    assert js["misread"][0]["message"].startswith("misread: z_h reads Holding after step 1")
    assert norm(js["misread"][0]["message"]) in term
    term, js = _both(
        monkeypatch, "explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/goto.golog"
    )
    assert js["verdict"].startswith("verdict: impossible at step 7")
    assert all(norm(x) in term for x in [js["verdict"], *js["verdict_reasons"]])
    term, js = _both(monkeypatch, "verify-mapping", f"{GRIPPER}/pick.map", "--threshold", "0.95", "--max-pairs", "40")
    assert norm(js["verdict"]) in term and len(js["sentences"]) == 4
    assert all(norm(x) in term for x in js["sentences"])
    assert any("the smallest belief margin above θ seen is" in x for x in js["sentences"])
    term, js = _both(monkeypatch, "run", f"{GRIPPER}/pick.golog", "--seed", "3")
    assert js["runs"][0]["outcome"] in term
    term, js = _both(
        monkeypatch, "run", f"{GRIPPER}/pick.golog", "--samples", "120", "--precision", "0.2", "--seed", "1"
    )
    assert len(js["summary"]["sentences"]) == 3 and all(norm(x) in term for x in js["summary"]["sentences"])


def test_csv_has_the_noise_and_misread_words(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import csv

    monkeypatch.chdir(ROOT)
    out = tmp_path / "b.csv"
    args = ["explain", "trace", f"{GRIPPER}/z_false_positive.trace", "--program", f"{GRIPPER}/pick.golog"]
    term = norm(CliRunner().invoke(main, [*args, "--csv", str(out)]).stdout)
    rows = list(csv.DictReader(out.open(encoding="utf-8")))
    assert {r["misread"] for r in rows if r["actions"] != "2"} == {""}
    misread = {r["misread"] for r in rows if r["actions"] == "2"}
    assert len(misread) == 1 and norm(misread.pop()) in term
    noise = {r["actions"]: r["noise"] for r in rows}
    assert noise["0"] == "" and norm(f"noise[1] step 0 grasp(slip): {noise['1']}") in term
    assert norm(f"noise[2] step 1 sense(yes): {noise['2']}") in term


def test_verify_page_lists_the_violations_the_terminal_lists(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    for extra in ((), ("--all",)):
        term, page = _invoke(tmp_path, monkeypatch, "verify-mapping", f"{GRIPPER}/pick.map", *extra)
        listed = re.findall(r"^\[(\d+)\] ", term, flags=re.M)
        assert listed and len(listed) == page.count('id="violation-')
        found = int(re.search(r"^(\d+) violations", term, flags=re.M).group(1))  # type: ignore[union-attr]
        assert len(listed) == (found if extra else 2) and found > 2
