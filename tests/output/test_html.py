"""The HTML report and the CSV of beliefs: the data behind the pictures, escaping of hostile text,
and the report in a real headless browser (skipped, with the reason, when chromium is absent)."""

from __future__ import annotations

import csv
import io
import os
import shutil
import struct
import subprocess
import zlib
from collections import defaultdict
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from dsctl import api
from dsctl.cli import main
from dsctl.output import csvout, timeline
from dsctl.output.html import charts
from dsctl.output.html.explanation import explanation_report
from dsctl.output.html.page import page as html_page

ROOT = Path(__file__).resolve().parents[2]
ROBOT = ROOT / "domains/robot"


@pytest.fixture(scope="module")
def refined() -> api.Explanation:
    prog = api.load_program(ROBOT / "goto.golog")
    return api.explain(str(ROBOT / "z_l-refined.trace"), prog, exact=True)


@pytest.fixture(scope="module")
def paper() -> api.Explanation:
    prog = api.load_program(ROBOT / "goto.golog")
    return api.explain(str(ROBOT / "z_l.trace"), prog)


def test_timeline_of_the_refined_trace(refined: api.Explanation) -> None:
    t = timeline.from_explanation(refined)
    assert len(t.columns) == 20
    assert [(b.label, b.start, b.end, b.complete) for b in t.segments] == [
        ("goto(near)", 0, 7, True),
        ("goto(far)", 7, 20, True),
    ]
    assert [b.state_after for b in t.segments] == ["At(near)", "At(far)"]
    assert all(c.segment == (0 if c.index < 7 else 1) for c in t.columns)
    # every column of the heat strip is a distribution: the rows (with "other") sum to 1
    heat = np.array(t.heat())
    assert heat.shape == (len(t.rows), 20)
    assert np.allclose(heat.sum(axis=0), 1.0)
    # the belief after move(-1, 0) from Loc(3): .6 at Loc(2), .2 at Loc(1) and Loc(3)
    c1 = t.columns[1]
    assert c1.belief == pytest.approx({"Loc(2)": 0.6, "Loc(1)": 0.2, "Loc(3)": 0.2})
    assert c1.exact == {"Loc(2)": "3/5", "Loc(1)": "1/5", "Loc(3)": "1/5"}
    # the robot really stayed at Loc(3): the only actual cell of that column
    rows = {r: k for k, r in enumerate(t.rows)}
    marks = {(r, c) for r, c, _ in t.marked()}
    assert (rows["Loc(3)"], 1) in marks and (rows["Loc(2)"], 1) not in marks
    # noise as explain judges it, against the actual world (DESIGN.md): the same steps as the explanation's
    assert [c.index for c in t.columns if c.noise] == [1, 9, 11, 14, 17, 18]
    assert [c.index for c in t.columns if c.noise] == [i for i, s in enumerate(refined.steps) if s.noise]
    # rows in the order of the worlds, at most 8 and "other"
    assert t.rows[-1] == timeline.OTHER and len(t.rows) == 9
    assert t.rows[:-1] == sorted(t.rows[:-1], key=timeline.natural_key)


def test_noise_is_judged_against_the_actual_world(refined: api.Explanation) -> None:
    t = timeline.from_explanation(refined)
    # step 9 reads 3 where the robot is at 2; step 2 reads 3 at 3 (unlikely only for the belief)
    assert t.columns[9].noise == "unlikely in the actual world Loc(2) (there sonar(2): 4/5, this one: 1/10)"
    assert t.columns[2].noise is None and t.columns[0].noise is None


def test_failure_column_and_band_of_the_paper_trace(paper: api.Explanation) -> None:
    t = timeline.from_explanation(paper)
    assert t.failure_index == 7 and t.failure_action == "move(1, 1)"
    assert len(t.columns) == 7
    assert [(b.label, b.start, b.end) for b in t.segments] == [("goto(near)", 0, 7)]
    svg = charts.timeline_svg(t, {})
    assert 'id="t-fail"' in svg and svg.count('class="noise"') == 1  # step 1, move(-1, 0): went off


def test_csv_has_every_world_at_every_step(refined: api.Explanation) -> None:
    t = timeline.from_explanation(refined)
    rows = list(csv.DictReader(io.StringIO(csvout.beliefs_csv(t))))
    assert tuple(rows[0]) == csvout.HEADER
    by_step: dict[int, Fraction] = defaultdict(Fraction)
    actual: dict[int, Fraction] = defaultdict(Fraction)
    for r in rows:
        by_step[int(r["actions"])] += Fraction(r["belief"])
        actual[int(r["actions"])] += Fraction(r["actual"])
    assert sorted(by_step) == list(range(21))
    # with --exact the cells are exact (p/q, as in JSON): every step's degrees add up to 1 exactly
    assert all(v == 1 for v in by_step.values()) and all(v == 1 for v in actual.values())
    worlds_after_2 = {r["world"] for r in rows if r["actions"] == "2"}
    assert worlds_after_2 == {"Loc(1)", "Loc(2)", "Loc(3)"}
    assert {r["hl_action"] for r in rows if r["actions"] == "20"} == {"goto(far)"}


def test_csv_with_exact_is_exact_and_without_is_floats(refined: api.Explanation) -> None:
    rows = list(csv.DictReader(io.StringIO(csvout.beliefs_csv(timeline.from_explanation(refined)))))
    step2 = {r["world"]: (r["belief"], r["actual"]) for r in rows if r["actions"] == "2"}
    assert step2 == {"Loc(2)": ("3/5", "0"), "Loc(1)": ("1/5", "0"), "Loc(3)": ("1/5", "1")}  # the move went off
    from dsctl.output.jsonout.explanation import explanation_json

    js: Any = explanation_json(refined)
    final = {item["world"][0]: item["probability"] for item in js["steps"][-1]["belief"]}
    assert {r["world"]: r["belief"] for r in rows if r["actions"] == "20"} == final  # the same numbers as JSON
    floats = api.explain(str(ROBOT / "z_l-refined.trace"), api.load_program(ROBOT / "goto.golog"))
    rows = list(csv.DictReader(io.StringIO(csvout.beliefs_csv(timeline.from_explanation(floats)))))
    assert {r["world"]: r["belief"] for r in rows if r["actions"] == "2"} == {
        "Loc(2)": "0.6",
        "Loc(1)": "0.2",
        "Loc(3)": "0.2",
    }


def test_csv_of_an_exact_sampled_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    out = tmp_path / "r.csv"
    res = CliRunner().invoke(main, ["run", "domains/robot/robot.golog", "--seed", "1", "--exact", "--csv", str(out)])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert rows[0]["belief"] == "1" and rows[0]["actual"] == "1"
    assert {r["world"]: r["belief"] for r in rows if r["actions"] == "2"} == {
        "Loc(2)": "3/5",
        "Loc(1)": "1/5",
        "Loc(3)": "1/5",
    }
    steps: dict[str, Fraction] = defaultdict(Fraction)
    for r in rows:
        steps[r["actions"]] += Fraction(r["belief"])
    assert set(steps.values()) == {1}


def test_csv_cells_that_a_spreadsheet_would_run_are_quoted() -> None:
    t = timeline.Timeline({"=cmd()": 1.0}, {"=cmd()": "1"}, {}, [], [], ["=cmd()"])
    assert "'=cmd()" in csvout.beliefs_csv(t)


def test_input_text_is_escaped(refined: api.Explanation) -> None:
    hostile = '<script>alert("x")</script><img src=x onerror=alert(1)>'
    t = timeline.from_explanation(refined)
    t.columns[0].action = hostile
    t.columns[0].noise = hostile
    t.segments[0].label = hostile
    page = explanation_report(refined, t, hostile)
    assert "<script>alert" not in page and "<img" not in page
    assert "&lt;script&gt;alert(&quot;x&quot;)" in page
    # the hover texts live in a JSON block that cannot end the script element early
    data = page.split('<script type="application/json" id="data">', 1)[1].split("</script>", 1)[0]
    assert "<" not in data and ">" not in data


def test_report_is_self_contained(refined: api.Explanation) -> None:
    page = explanation_report(refined, timeline.from_explanation(refined), "z_l-refined.trace")
    lowered = page.lower()
    for ref in ("http:", "https:", "src=", "@import", "url("):
        assert ref not in lowered.replace("http://www.w3.org/2000/svg", ""), ref
    assert "default-src 'none'" in page


def test_heat_colour_is_monotone() -> None:
    def darkness(c: str) -> int:
        return -sum(int(c[i : i + 2], 16) for i in (1, 3, 5))

    xs = [0, 0.01, 0.2, 0.5, 0.8, 1]
    ds = [darkness(charts.heat_colour(x)) for x in xs]
    assert ds == sorted(ds) and len(set(ds)) == len(ds)
    assert charts.heat_colour(0) == "#ffffff"


def test_bars_of_a_length_distribution() -> None:
    tips: dict[str, str] = {}
    svg = charts.bars_svg({3: 0.25, 5: 0.75}, "len", tips)
    assert svg.count('class="bar"') == 2
    assert tips == {"len-3": "3 actions: probability 0.25", "len-5": "5 actions: probability 0.75"}


def test_cli_writes_reports(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    r = CliRunner()
    out = tmp_path / "e.html"
    res = r.invoke(main, ["explain", "trace", "domains/robot/z_l.trace", "--program", "domains/robot/goto.golog",
                          "--html", str(out), "--csv", str(tmp_path / "e.csv")])  # fmt: skip
    assert res.exit_code == 1, res.output  # the paper's trace is impossible for goto.golog
    assert "impossible" in out.read_text() and (tmp_path / "e.csv").read_text().startswith("actions,")
    res = r.invoke(main, ["run", "domains/robot/robot.golog", "--enumerate", "--html", str(tmp_path / "a.html")])
    assert res.exit_code == 0 and 'id="len"' in (tmp_path / "a.html").read_text()
    res = r.invoke(main, ["run", "domains/robot/goto.golog", "--seed", "2", "--html", str(tmp_path / "r.html")])
    assert res.exit_code == 0 and "goto(far)" in (tmp_path / "r.html").read_text()
    res = r.invoke(main, ["verify-mapping", "domains/broken/robot-goto-once.map", "--html", str(tmp_path / "v.html")])
    assert res.exit_code == 1
    page = (tmp_path / "v.html").read_text()
    assert 'id="violation-1"' in page and 'class="timeline"' in page
    res = r.invoke(main, ["run", "domains/robot/robot.golog", "--enumerate", "--csv", str(tmp_path / "x.csv")])
    assert res.exit_code == 2 and "--csv" in res.output


# ---------------------------------------------------------------- in a real browser


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
    "--window-size=1300,800",
]


def _browser(tmp_path: Path, page: Path, *what: str) -> subprocess.CompletedProcess[str]:
    exe = _chromium()
    assert exe is not None
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *what, page.as_uri()]
    env = dict(os.environ, HOME=str(tmp_path))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)


def _png_rgb(data: bytes) -> np.ndarray:
    """A PNG (8 bits per channel, RGB or RGBA, not interlaced) as an array of RGB pixels."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert header is not None
    w, h, depth, ctype, _, _, interlace = header
    assert depth == 8 and ctype in (2, 6) and interlace == 0
    ch = 3 if ctype == 2 else 4
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(h, 1 + w * ch)
    out = np.zeros((h, w * ch), dtype=np.int32)
    prev = np.zeros(w * ch, dtype=np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) % 256
        elif f == 1:
            cur = line.reshape(w, ch).cumsum(axis=0).reshape(-1) % 256
        else:
            cur = np.zeros_like(line)
            for x in range(0, w * ch, ch):
                a = cur[x - ch : x] if x else np.zeros(ch, dtype=np.int32)
                b, c = prev[x : x + ch], prev[x - ch : x] if x else np.zeros(ch, dtype=np.int32)
                if f == 3:
                    cur[x : x + ch] = (line[x : x + ch] + (a + b) // 2) % 256
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
                    cur[x : x + ch] = (line[x : x + ch] + pred) % 256
        out[y] = cur
        prev = cur
    return out.reshape(h, w, ch)[:, :, :3]


def _rows_with(img: np.ndarray, rgb: tuple[int, int, int], tol: int = 6, least: int = 60) -> np.ndarray:
    """The pixel rows with at least ``least`` pixels of the colour (more than the legend's swatches)."""
    close = (np.abs(img - np.array(rgb)) <= tol).all(axis=2)
    return np.nonzero(close.sum(axis=1) >= least)[0]


def _errors(res: subprocess.CompletedProcess[str]) -> list[str]:
    """The script errors a page reported (into its html element) and the console lines chromium logged."""
    import re

    m = re.search(r'<html[^>]*data-errors="([^"]*)"', res.stdout)
    return ([m.group(1)] if m else []) + [line for line in res.stderr.splitlines() if "CONSOLE" in line]


needs_chromium = pytest.mark.skipif(_chromium() is None, reason="chromium is not installed (apt-get install chromium)")


@needs_chromium
def test_the_browser_check_sees_a_script_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # in the page's own script (whose hash the policy names): an injected script does not run at all
    from dsctl.output.html import page as html

    monkeypatch.setattr(html, "SCRIPT", html.SCRIPT + "undefinedFunction();\n")
    page = tmp_path / "broken.html"
    page.write_text(html.page("t", "<p>x</p>", {}), encoding="utf-8")
    res = _browser(tmp_path, page, "--dump-dom")
    assert any("undefinedFunction" in e for e in _errors(res))


# What an escaping slip would let through: inline handlers and a script of the input's own.
INJECTED = (
    "<svg onload=\"document.documentElement.setAttribute('data-pwned', 'svg')\"></svg>"
    "<img src=\"data:,\" onerror=\"document.documentElement.setAttribute('data-pwned', 'img')\">"
    "<p id=\"t\" onclick=\"document.documentElement.setAttribute('data-pwned', 'click')\">x</p>"
    "<script>document.documentElement.setAttribute('data-pwned', 'script')</script>"
    "<script>document.getElementById('t').click()</script>"
)


@needs_chromium
def test_the_policy_runs_no_injected_handler_or_script(tmp_path: Path) -> None:
    page = tmp_path / "injected.html"
    page.write_text(html_page("t", f'<p>x</p>{INJECTED}<div id="info"></div>', {}), encoding="utf-8")
    res = _browser(tmp_path, page, "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    assert 'data-ready="yes"' in res.stdout, "the page's own script did not run"
    assert "data-pwned=" not in res.stdout.split("<body", 1)[0], res.stdout[:600]
    # the same page with the former policy runs them: the check above can fail
    loose = page.read_text(encoding="utf-8")
    start = loose.index("script-src ")
    loose = loose[:start] + "script-src 'unsafe-inline'" + loose[loose.index('"', start) :]
    page.write_text(loose, encoding="utf-8")
    assert "data-pwned=" in _browser(tmp_path, page, "--dump-dom").stdout.split("<body", 1)[0]


def test_the_policy_names_only_the_pages_own_scripts() -> None:
    import base64
    import hashlib
    import re

    from dsctl.output.html import page as html

    text = html_page("t", "<p>x</p>", {"a": "b"})
    policy = re.search(r'http-equiv="Content-Security-Policy" content="([^"]*)"', text)
    assert policy is not None
    sources = dict(part.strip().split(" ", 1) for part in policy.group(1).split(";"))
    assert sources["default-src"] == "'none'"
    assert "unsafe-inline" not in sources["script-src"] and "unsafe-hashes" not in sources["script-src"]
    scripts = re.findall(r"<script>(.*?)</script>", text, flags=re.S)
    assert scripts == [html.ERRORS, html.SCRIPT]
    want = {f"'sha256-{base64.b64encode(hashlib.sha256(s.encode()).digest()).decode()}'" for s in scripts}
    assert set(sources["script-src"].split()) == want


@needs_chromium
def test_report_in_a_headless_browser(tmp_path: Path, refined: api.Explanation) -> None:
    t = timeline.from_explanation(refined)
    page = tmp_path / "report.html"
    page.write_text(explanation_report(refined, t, "z_l-refined.trace"), encoding="utf-8")
    # the page loads and its script runs, without an error
    res = _browser(tmp_path, page, "--dump-dom")
    assert res.returncode == 0, res.stderr[-2000:]
    dom = res.stdout
    assert 'data-ready="yes"' in dom, "the report's script did not run"
    assert not _errors(res), _errors(res)
    # a screenshot shows the regions, top to bottom: the verdict, the z_h band, the heat strip with
    # the actual world outlined
    shot = tmp_path / "shot.png"
    res = _browser(tmp_path, page, f"--screenshot={shot}")
    assert shot.exists(), res.stderr[-2000:]
    img = _png_rgb(shot.read_bytes())
    verdict = _rows_with(img, (0xE9, 0xF7, 0xEE))  # the green box of a complete verdict
    near = _rows_with(img, (0xD9, 0xEC, 0xFF))  # goto(near) in the band
    far = _rows_with(img, (0xFF, 0xE7, 0xC7))  # goto(far)
    certain = _rows_with(img, (0x08, 0x30, 0x6B), tol=10)  # belief 1 in the heat strip
    actual = _rows_with(img, (0xFF, 0x17, 0x44), tol=30)  # the outline of the actual world
    noise = _rows_with(img, (0xC2, 0x18, 0x5B), tol=10, least=25)  # several triangles in a row
    for name, rows in (("verdict", verdict), ("z_h band", near), ("goto(far)", far), ("heat", certain),
                       ("actual world", actual), ("noise", noise)):  # fmt: skip
        assert len(rows) > 3, f"no {name} in the screenshot"
    assert verdict.min() < near.min() < noise.min() < certain.min()
    assert abs(int(near.min()) - int(far.min())) < 3  # the two high-level actions side by side


def test_actions_after_an_impossible_step_are_shown_unexplained(paper: api.Explanation) -> None:
    t = timeline.from_explanation(paper)
    assert t.rest[:2] == ["sonar(3)", "move(1, 1)"] and len(t.rest) == 19 - 8
    svg = charts.timeline_svg(t, {})
    assert 'id="t-rest"' in svg and "18 sonar(7)" in svg
