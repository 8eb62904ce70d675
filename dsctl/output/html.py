"""Self-contained HTML reports: one file with inline SVG, CSS and a little script, no network and
no external assets, readable offline and printable.

Every text that comes from an input file (names, atoms, actions, messages quoting them) is escaped
with :func:`esc` before it is written; the script reads its data from a JSON block whose ``<``,
``>`` and ``&`` are escaped, and writes only with ``textContent``.
"""

from __future__ import annotations

import html as _html
import json
from collections.abc import Iterable, Mapping, Sequence

from ..numbers import short
from .timeline import OTHER, Timeline, describe_column

LEFT = 180  # the width of the row labels
TOP_BAND = 40  # the z_h band
LABELS = 120  # the z_l actions, written upwards
MARKS = 22  # noise and misread markers
ROW = 20  # one world of the heat strip


def esc(s: object) -> str:
    """``s`` as HTML text (quotes too, so it is safe in attributes)."""
    return _html.escape(str(s), quote=True)


def _json_script(data: object) -> str:
    text = json.dumps(data, ensure_ascii=True)
    text = text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    return f'<script type="application/json" id="data">{text}</script>'


CSS = """
body{font:14px/1.4 system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em;color:#1b1b1b;background:#fff}
h1{font-size:1.3em;margin:0 0 .4em} h2{font-size:1.1em;margin:1.4em 0 .4em}
.verdict{padding:.6em 1em;border-radius:6px;border-left:8px solid #888;background:#f4f4f4;margin:.6em 0}
.verdict.complete{border-color:#1a7f37;background:#e9f7ee} .verdict.impossible{border-color:#c62828;background:#fdecec}
.verdict.incomplete{border-color:#b08800;background:#fff8e1} .verdict.ok{border-color:#1a7f37;background:#e9f7ee}
.verdict.no{border-color:#c62828;background:#fdecec}
.verdict b.word{font-size:1.15em} .verdict ul{margin:.3em 0 0 1.2em;padding:0}
.scroll{overflow-x:auto;border:1px solid #ddd;border-radius:4px;padding:4px}
svg text{font:12px system-ui,sans-serif} svg .mono{font-family:ui-monospace,Menlo,Consolas,monospace}
.legend span{display:inline-block;margin-right:1.2em} .sw{display:inline-block;width:12px;height:12px;
vertical-align:middle;margin-right:4px;border:1px solid #999}
#info{background:#fffff4;border:1px solid #cc9;padding:.4em .8em;white-space:pre-wrap;
font:12px ui-monospace,Menlo,Consolas,monospace;min-height:3.2em;margin-top:.6em}
table{border-collapse:collapse;margin:.4em 0} td,th{padding:2px 8px;text-align:left;vertical-align:top}
th{border-bottom:1px solid #bbb} td.num{text-align:right;font-variant-numeric:tabular-nums}
.trace{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:12px}
.note{color:#8a6d00} .dim{color:#666}
@media print{#info{display:none} .scroll{overflow:visible;border:none} body{margin:0}}
"""

SCRIPT = """
(function(){
  var data = JSON.parse(document.getElementById('data').textContent);
  var info = document.getElementById('info');
  if (!info) return;
  function show(ev){
    var t = ev.target.closest ? ev.target.closest('[data-tip]') : null;
    if (!t) return;
    var k = t.getAttribute('data-tip');
    if (Object.prototype.hasOwnProperty.call(data.tips, k)) info.textContent = data.tips[k];
  }
  document.addEventListener('mouseover', show);
  document.addEventListener('focusin', show);
  document.body.setAttribute('data-ready', 'yes');
})();
"""

ERRORS = """
window.dsctlErrors = [];
window.addEventListener('error', function(e){ window.dsctlErrors.push(String(e.message));
  document.documentElement.setAttribute('data-errors', window.dsctlErrors.join(' | ')); });
"""


def _page(title: str, body: str, tips: Mapping[str, str]) -> str:
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        '<meta http-equiv="Content-Security-Policy" content="default-src \'none\'; '
        "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">"
        f"<title>{esc(title)}</title><style>{CSS}</style><script>{ERRORS}</script></head>\n<body>\n"
        f"{body}\n{_json_script({'tips': dict(tips)})}<script>{SCRIPT}</script>\n</body></html>\n"
    )


# ---------------------------------------------------------------- colours


def heat_colour(x: float) -> str:
    """White at 0 to a deep blue at 1 (a light tint for anything above 0, so that it shows)."""
    x = max(0.0, min(1.0, x))
    if x <= 0:
        return "#ffffff"
    x = 0.08 + 0.92 * x
    r = round(255 + (8 - 255) * x)
    g = round(255 + (48 - 255) * x)
    b = round(255 + (107 - 255) * x)
    return f"#{r:02x}{g:02x}{b:02x}"


BAND_COLOURS = ("#d9ecff", "#ffe7c7", "#dff3d8", "#f1ddf7", "#fff3b0", "#d7f0ef")


# ---------------------------------------------------------------- the timeline


def timeline_svg(t: Timeline, tips: dict[str, str], key: str = "t") -> str:
    """The timeline as SVG: the z_h band above the z_l actions, noise and misread markers, and the
    heat strip of the belief with the actual world outlined. Tips (hover texts) go into ``tips``."""
    n = len(t.columns) + 1 + (t.failure_index is not None) + len(t.rest)  # the initial belief comes first
    cw = max(18, min(44, 1000 // max(n, 1)))
    heat_top = TOP_BAND + LABELS + MARKS
    width = LEFT + n * cw + 90  # room for the last action's label, written upwards
    height = heat_top + len(t.rows) * ROW + 26
    out: list[str] = [
        f'<svg xmlns="http://www.w3.org/2000/svg" id="{esc(key)}-svg" class="timeline" width="{width}" '
        f'height="{height}" viewBox="0 0 {width} {height}" role="img" aria-label="timeline">'
    ]

    def x_of(col: int) -> int:  # col -1 is the initial belief
        return LEFT + (col + 1) * cw

    # the z_h band
    out.append(f'<g id="{esc(key)}-zh"><text x="4" y="{TOP_BAND - 14}" font-weight="bold">z_h</text>')
    for k, band in enumerate(t.segments):
        x0, x1 = x_of(band.start), x_of(max(band.end, band.start + 1))
        fill = "#ffd6d6" if band.unexplained else BAND_COLOURS[k % len(BAND_COLOURS)]
        dash = "" if band.complete or band.unexplained else ' stroke-dasharray="4 3"'
        tip = f"{key}-seg{k}"
        lines = [f"{band.label}: steps {band.start} to {band.end - 1}"]
        lines += [f"  {i}" for i in band.intent]
        if band.state_after:
            lines.append(f"high-level state after: {band.state_after}")
        if not band.complete and not band.unexplained:
            lines.append("(in progress)")
        tips[tip] = "\n".join(lines)
        out.append(
            f'<g data-tip="{esc(tip)}" class="seg"><rect x="{x0 + 1}" y="4" width="{x1 - x0 - 2}" '
            f'height="{TOP_BAND - 8}" rx="4" fill="{fill}" stroke="#555"{dash}/>'
            f'<text x="{(x0 + x1) / 2}" y="{TOP_BAND / 2 + 4}" text-anchor="middle" class="mono">'
            f"{esc(_fit(band.label + (' ⇒ ' + band.state_after if band.state_after else ''), x1 - x0))}"
            f"</text><title>{esc(tips[tip])}</title></g>"
        )
    out.append("</g>")
    # the z_l actions
    out.append(f'<g id="{esc(key)}-zl"><text x="4" y="{TOP_BAND + LABELS - 6}" font-weight="bold">z_l</text>')
    out.append(
        f'<text x="{x_of(-1) + cw / 2 + 4}" y="{TOP_BAND + LABELS - 4}" transform="rotate(-60 '
        f'{x_of(-1) + cw / 2 + 4} {TOP_BAND + LABELS - 4})" class="dim">initially</text>'
    )
    for c in t.columns:
        x = x_of(c.index) + cw / 2 + 4
        y = TOP_BAND + LABELS - 4
        out.append(
            f'<text x="{x}" y="{y}" transform="rotate(-60 {x} {y})" class="mono" data-tip="{esc(key)}-c{c.index}">'
            f"{esc(c.index)} {esc(_fit(c.action, 150))}</text>"
        )
    out.append("</g>")
    # markers
    my = TOP_BAND + LABELS + MARKS / 2
    out.append(f'<g id="{esc(key)}-marks"><text x="4" y="{my + 4}" font-weight="bold">noise</text>')
    for c in t.columns:
        cx = x_of(c.index) + cw / 2
        if c.noise:
            tip = f"{key}-n{c.index}"
            tips[tip] = f"step {c.index} {c.action}: noise: {c.noise}"
            out.append(
                f'<path data-tip="{esc(tip)}" class="noise" d="M{cx - 6} {my + 6} L{cx} {my - 6} L{cx + 6} {my + 6} Z" '
                f'fill="#c2185b"><title>{esc(tips[tip])}</title></path>'
            )
        if c.misread:
            tip = f"{key}-m{c.index}"
            tips[tip] = f"step {c.index} {c.action}: misread: {c.misread}"
            dx = 7 if c.noise else 0
            out.append(
                f'<rect data-tip="{esc(tip)}" class="misread" x="{cx + dx - 4}" y="{my - 4}" width="8" height="8" '
                f'transform="rotate(45 {cx + dx} {my})" fill="#ef6c00"><title>{esc(tips[tip])}</title></rect>'
            )
    out.append("</g>")
    # the heat strip
    out.append(f'<g id="{esc(key)}-heat">')
    heat = t.heat()
    init = [(t.initial.get(r, 0.0) if r != OTHER else _other(t.initial, t.rows)) for r in t.rows]
    init_exact = ", ".join(f"{k} {v}" for k, v in t.initial_exact.items())
    tips[f"{key}-c-1"] = "initially: " + init_exact
    for r, row in enumerate(t.rows):
        y = heat_top + r * ROW
        out.append(
            f'<text x="{LEFT - 6}" y="{y + ROW - 6}" text-anchor="end" class="mono">'
            f"{esc(_fit(row if row != OTHER else 'other worlds', LEFT - 10))}</text>"
        )
        cells = [(-1, init[r])] + [(c.index, heat[r][i]) for i, c in enumerate(t.columns)]
        for col, v in cells:
            x = x_of(col)
            label = f"{key}-c{col}"
            if label not in tips:
                tips[label] = describe_column(t, t.columns[col])
            value = short(v, 3) if v else "0"
            out.append(
                f'<rect data-tip="{esc(label)}" x="{x}" y="{y}" width="{cw - 1}" height="{ROW - 1}" '
                f'fill="{heat_colour(v)}"><title>{esc(row)} after {"the start" if col < 0 else "step " + str(col)}: '
                f"{esc(value)}</title></rect>"
            )
            if cw >= 30 and v >= 0.005:
                out.append(
                    f'<text x="{x + cw / 2}" y="{y + ROW - 6}" text-anchor="middle" font-size="10" '
                    f'fill="{"#fff" if v > 0.5 else "#123"}" pointer-events="none">{_two(v)}</text>'
                )
    # the actual world
    rows_of = {row: r for r, row in enumerate(t.rows)}
    for world, p0 in t.initial_actual.items():
        r0 = rows_of.get(world, rows_of.get(OTHER))
        if r0 is not None and len(t.initial_actual) == 1:
            out.append(_actual_mark(x_of(-1), heat_top + r0 * ROW, cw, p0))
    for r1, c1, p1 in t.marked():
        out.append(_actual_mark(x_of(t.columns[c1].index), heat_top + r1 * ROW, cw, p1))
    out.append("</g>")
    # the failure
    if t.failure_index is not None:
        x = x_of(t.failure_index)
        tips[f"{key}-fail"] = f"step {t.failure_index} ({t.failure_action}) cannot happen here"
        out.append(
            f'<g id="{esc(key)}-fail" data-tip="{esc(key)}-fail"><rect x="{x}" y="2" width="{cw - 1}" '
            f'height="{height - 4}" fill="#fdecec" fill-opacity="0.5" stroke="#c62828" stroke-width="2"/>'
            f'<text x="{x + cw / 2}" y="{heat_top + 14}" text-anchor="middle" fill="#c62828" font-size="16" '
            f'font-weight="bold">✗</text><text x="{x + cw / 2 + 4}" y="{TOP_BAND + LABELS - 4}" '
            f'transform="rotate(-60 {x + cw / 2 + 4} {TOP_BAND + LABELS - 4})" class="mono" fill="#c62828">'
            f"{esc(t.failure_index)} {esc(_fit(t.failure_action or '', 150))}</text>"
            f"<title>{esc(tips[f'{key}-fail'])}</title></g>"
        )
    if t.failure_index is not None and t.rest:
        tips[f"{key}-rest"] = "not explained: the trace cannot happen after step " + str(t.failure_index)
        out.append(f'<g id="{esc(key)}-rest" data-tip="{esc(key)}-rest" fill="#999">')
        for k, act in enumerate(t.rest, t.failure_index + 1):
            x = x_of(k) + cw / 2 + 4
            y = TOP_BAND + LABELS - 4
            out.append(
                f'<text x="{x}" y="{y}" transform="rotate(-60 {x} {y})" class="mono">{k} {esc(_fit(act, 150))}</text>'
            )
        xr = x_of(t.failure_index + 1)
        out.append(
            f'<text x="{xr + 4}" y="{heat_top + 14}" class="dim">not explained after the impossible step</text>'
            f"<title>{esc(tips[f'{key}-rest'])}</title></g>"
        )
    out.append(
        f'<text x="{LEFT}" y="{height - 8}" class="dim">columns: the belief after each step (hover for exact values); '
        "outlined: where the robot actually is</text>"
    )
    out.append("</svg>")
    return "".join(out)


def _actual_mark(x: int, y: int, cw: int, p: float) -> str:
    dash = "" if p >= 1 else ' stroke-dasharray="3 2"'
    return (
        f'<rect class="actual" x="{x + 1.5}" y="{y + 1.5}" width="{cw - 4}" height="{ROW - 4}" fill="none" '
        f'stroke="#ff1744" stroke-width="2.5"{dash} pointer-events="none"/>'
    )


def _other(d: Mapping[str, float], rows: Sequence[str]) -> float:
    named = set(rows)
    return sum(v for k, v in d.items() if k not in named)


def _two(v: float) -> str:
    if v >= 0.995:
        return "1"
    return f"{v:.2f}".lstrip("0")


def _fit(s: str, px: float) -> str:
    """``s`` cut to about ``px`` pixels of 7-pixel characters."""
    n = max(3, int(px // 7))
    return s if len(s) <= n else s[: n - 1] + "…"


def legend() -> str:
    return (
        '<p class="legend" id="legend"><span><span class="sw" style="background:#08306b"></span>belief 1</span>'
        '<span><span class="sw" style="background:#c6d9ec"></span>belief low</span>'
        '<span><span class="sw" style="border:2px solid #ff1744"></span>where the robot actually is '
        "(dashed: one of several possibilities)</span>"
        '<span><span style="color:#c2185b">▲</span> noisy step</span>'
        '<span><span style="color:#ef6c00">◆</span> misread</span>'
        '<span><span class="sw" style="background:#d9ecff"></span>high-level action (dashed: in progress)</span></p>'
    )


def _list(items: Iterable[str], prefix: str = "") -> str:
    items = list(items)
    if not items:
        return ""
    return "<ul>" + "".join(f"<li>{esc(prefix + i)}</li>" for i in items) + "</ul>"


# ---------------------------------------------------------------- reports


def explanation_report(ex: object, t: Timeline, trace_name: str) -> str:
    """The HTML report of an explanation, with its timeline ``t`` (see timeline.from_explanation)."""
    from ..analysis.explain import Explanation

    assert isinstance(ex, Explanation)
    tips: dict[str, str] = {}
    against = ex.program or "any sequence of refinements"
    head = (
        f'<h1>Explaining {esc(trace_name)}</h1><p class="dim">against {esc(against)}'
        + (f" through {esc(ex.mapping)}" if ex.mapping else "")
        + "</p>"
    )
    n = len(ex.trace)
    body = [head, f'<div class="verdict {esc(ex.status)}" id="verdict">']
    if ex.status == "complete":
        body.append(f'<b class="word">complete</b> — all {n} actions are a whole run of the program.')
    elif ex.status == "incomplete":
        body.append(
            f'<b class="word">incomplete</b> — the {n} actions are a valid beginning of a run, but the program '
            "would go on."
        )
        body.append(_list(ex.next_steps, "next it would: "))
        body.append(_list(ex.why, "because "))
    else:
        f = ex.failure
        assert f is not None
        body.append(f'<b class="word">impossible</b> at step {f.index} ({esc(ex.trace[f.index].pretty())})')
        prefix = "because " if f.kind in ("program", "refinement") else ""
        body.append(_list([f.reason] + [prefix + d for d in f.details]))
    if ex.status != "impossible":
        body.append(
            f'<div class="dim">probability that nature makes exactly these choices: {esc(short(ex.probability))}</div>'
        )
    body.append("</div>")
    if ex.mapping is not None:
        zh = ", ".join(a.pretty() for a in ex.hl_trace)
        open_seg = [s for s in ex.segments if not s.complete]
        extra = f" and {open_seg[-1].hl_action.pretty()} in progress" if open_seg else ""
        body.append(f'<p id="zh">z_h = <span class="trace">⟨{esc(zh)}⟩</span>{esc(extra)}')
        if ex.hl_states:
            body.append(f"; high-level state after it: <b>{esc(', '.join(ex.hl_states[-1].atom_list()))}</b>")
        if ex.segmentations > 1:
            body.append(f' <span class="note">(ambiguous: {ex.segmentations} segmentations)</span>')
        body.append("</p>")
        if ex.unexplained is not None:
            body.append(
                f'<p class="note">unexplained from step {ex.unexplained.index}: {esc(ex.unexplained.reason)}</p>'
            )
    body.append("<h2>Timeline</h2>" + legend())
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    noisy = [c for c in t.columns if c.noise or c.misread]
    if noisy:
        body.append('<h2>Noise</h2><table id="noise"><tr><th>step</th><th>action</th><th>what</th></tr>')
        for c in noisy:
            what = "; ".join(x for x in (c.noise and f"noise: {c.noise}", c.misread and f"misread: {c.misread}") if x)
            body.append(
                f'<tr><td class="num">{c.index}</td><td class="trace">{esc(c.action)}</td><td>{esc(what)}</td></tr>'
            )
        body.append("</table>")
    for note in ex.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    return _page(f"dsctl: {trace_name}", "\n".join(body), tips)


def run_report(r: object, t: Timeline, program: str, seed: int | None) -> str:
    """The HTML report of one sampled run."""
    from ..analysis.sampling import Run

    assert isinstance(r, Run)
    tips: dict[str, str] = {}
    cls = (
        "complete" if r.status == "terminated" else "impossible" if r.status in ("stuck", "diverged") else "incomplete"
    )
    words = {
        "terminated": "terminated",
        "stuck": "stuck",
        "diverged": "runs for ever without acting",
        "limit": "stopped at the action limit",
    }
    body = [
        f"<h1>A run of {esc(program)}</h1>",
        f'<p class="dim">true initial world {esc(", ".join(r.initial_world.atom_list()) or "{}")}'
        + (f", seed {seed}" if seed is not None else "")
        + "</p>",
        f'<div class="verdict {cls}" id="verdict"><b class="word">{esc(words[r.status])}</b> after {len(r.steps)} '
        f"actions; probability of this run {esc(short(r.probability))}",
        _list([r.reason] if r.reason else []),
        "</div>",
    ]
    if r.hl_initial is not None:
        zh = ", ".join(a.pretty() for a in r.hl_trace())
        body.append(f'<p id="zh">z_h = <span class="trace">⟨{esc(zh)}⟩</span></p>')
    body.append("<h2>Timeline</h2>" + legend())
    body.append(f'<div class="scroll" id="timeline">{timeline_svg(t, tips)}</div>')
    body.append('<div id="info">hover over a step for its exact values</div>')
    for note in r.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    return _page(f"dsctl: a run of {program}", "\n".join(body), tips)


def bars_svg(dist: Mapping[int, float], key: str, tips: dict[str, str], label: str = "actions") -> str:
    """A distribution over lengths as vertical bars, the exact value on hover."""
    items = sorted((k, float(v)) for k, v in dist.items())
    if not items:
        return '<p class="dim">(no run ended within the bound)</p>'
    lo, hi = items[0][0], items[-1][0]
    span = hi - lo + 1
    bw = max(3, min(28, 900 // span))
    h = 160
    top = max(v for _, v in items) or 1.0
    width = 50 + span * bw + 10
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" id="{esc(key)}" width="{width}" height="{h + 40}" '
        f'viewBox="0 0 {width} {h + 40}" role="img" aria-label="distribution">'
    ]
    out.append(f'<line x1="48" y1="{h}" x2="{width}" y2="{h}" stroke="#333"/>')
    out.append(f'<text x="44" y="14" text-anchor="end">{esc(_two(top) if top < 1 else "1")}</text>')
    for k, v in items:
        x = 50 + (k - lo) * bw
        bh = max(1, round(h * v / top)) if v > 0 else 0
        tip = f"{key}-{k}"
        tips[tip] = f"{k} {label}: probability {short(v)}"
        out.append(
            f'<rect data-tip="{esc(tip)}" class="bar" x="{x}" y="{h - bh}" width="{bw - 1}" height="{bh}" '
            f'fill="#2f6fb0"><title>{esc(tips[tip])}</title></rect>'
        )
    step = max(1, span // 12)
    for k in range(lo, hi + 1, step):
        out.append(f'<text x="{50 + (k - lo) * bw + bw / 2}" y="{h + 16}" text-anchor="middle">{k}</text>')
    out.append(f'<text x="{50}" y="{h + 34}" class="dim">number of {esc(label)}</text></svg>')
    return "".join(out)


def analysis_report(an: object, program: str) -> str:
    """The HTML report of ``run --enumerate``: the numbers, the length distribution, the most likely
    traces and high-level traces."""
    from ..analysis.statistics import Analysis, Interval

    assert isinstance(an, Analysis)
    tips: dict[str, str] = {}

    def val(v: object) -> str:
        if isinstance(v, Interval):
            return short(v.min) if v.min == v.max else f"min {short(v.min)}, max {short(v.max)}"
        return "∞" if v is None else short(v)  # type: ignore[arg-type]

    body = [
        f"<h1>Exact analysis of {esc(program)}</h1>",
        f'<div class="verdict" id="verdict"><table>'
        f"<tr><th>termination probability</th><td>{esc(val(an.termination))}</td></tr>"
        f"<tr><th>stuck probability</th><td>{esc(val(an.stuck))}</td></tr>"
        f"<tr><th>expected number of actions</th><td>{esc(val(an.expected_actions))}</td></tr>"
        f"<tr><th>states, transitions</th><td>{an.states}, {an.transitions}</td></tr></table>",
    ]
    if an.bound_hit:
        body.append(f'<p class="note">bound hit ({esc(an.bound_hit)}): the numbers cover only the runs within it</p>')
    body.append("</div>")
    body.append('<h2>Run length</h2><div class="scroll" id="lengths">')
    body.append(bars_svg({k: float(v) for k, v in an.length_distribution.items()}, "len", tips))
    body.append("</div>")
    if an.hl_traces:
        body.append('<h2>High-level traces</h2><table id="hl"><tr><th>probability</th><th>ends</th><th>z_h</th></tr>')
        for tr, p, how in an.hl_traces[:10]:
            body.append(
                f'<tr><td class="num">{esc(short(p))}</td><td>{esc(how)}</td>'
                f'<td class="trace">⟨{esc(", ".join(a.pretty() for a in tr))}⟩</td></tr>'
            )
        body.append("</table>")
    if an.traces:
        body.append(
            f'<h2>Most likely traces</h2><p class="dim">{len(an.traces)} shown, together {esc(short(an.trace_mass))}</p>'
            '<table id="traces"><tr><th>probability</th><th>length</th><th>trace</th></tr>'
        )
        top = max(float(tp.probability) for tp in an.traces) or 1.0
        for tp in an.traces:
            w = round(120 * float(tp.probability) / top)
            status = "" if tp.status == "terminated" else f" [{tp.status}]"
            body.append(
                f'<tr><td class="num">{esc(short(tp.probability))} <svg width="124" height="10">'
                f'<rect width="{w}" height="10" fill="#2f6fb0"/></svg></td><td class="num">{len(tp.trace)}</td>'
                f'<td class="trace">⟨{esc(", ".join(a.pretty() for a in tp.trace))}⟩{esc(status)}</td></tr>'
            )
        body.append("</table>")
    for note in an.notes:
        body.append(f'<p class="note">note: {esc(note)}</p>')
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return _page(f"dsctl: exact analysis of {program}", "\n".join(body), tips)


def samples_report(s: object, program: str, top: int = 5) -> str:
    """The HTML report of ``run --samples``: the outcomes, the length distribution, the frequent traces."""
    from ..analysis.sampling import SampleSummary

    assert isinstance(s, SampleSummary)
    tips: dict[str, str] = {}
    n = s.runs
    body = [
        f"<h1>{n} sampled runs of {esc(program)}</h1>",
        '<div class="verdict" id="verdict">'
        + ", ".join(f"{esc(k)} {v}" for k, v in sorted(s.status.items()) if v)
        + (f" (seed {s.seed})" if s.seed is not None else "")
        + "</div>",
        '<h2>Run length</h2><div class="scroll" id="lengths">',
        bars_svg({k: v / n for k, v in s.lengths.items()} if n else {}, "len", tips),
        "</div>",
        '<h2>Most frequent traces</h2><table id="traces"><tr><th>runs</th><th>trace</th></tr>',
    ]
    for tr, c in s.traces.most_common(top):
        body.append(f'<tr><td class="num">{c}</td><td class="trace">⟨{esc(", ".join(tr))}⟩</td></tr>')
    body.append("</table>")
    body.append('<div id="info">hover over a bar for its exact value</div>')
    return _page(f"dsctl: samples of {program}", "\n".join(body), tips)


def verification_report(v: object, witnesses: Sequence[Timeline | None]) -> str:
    """The HTML report of verify-mapping: the verdict, and each violation with its low-level witness
    as a timeline (``witnesses[k]`` for ``v.violations[k]``)."""
    from ..analysis.verify import Verification

    assert isinstance(v, Verification)
    tips: dict[str, str] = {}

    def word(x: bool | None) -> str:
        return "bounded" if x is None else "yes" if x else "no"

    body = [
        f"<h1>verify-mapping {esc(v.mapping)}</h1>",
        f'<div class="verdict {"ok" if v.ok else "no"}" id="verdict"><b class="word">sound: {word(v.sound)}, '
        f'complete: {word(v.complete)}</b><div class="dim">explored {v.pairs} pairs, {v.hl_actions} ground '
        f"high-level actions, {v.ll_states} low-level states</div>",
    ]
    if v.bounded:
        body.append(f'<p class="note">the answer is bounded ({esc(v.bound_reason or "")})</p>')
    body.append("</div>")
    for k, (x, t) in enumerate(zip(v.violations, witnesses), 1):
        body.append(f'<h2 id="violation-{k}">[{k}] {esc(x.kind)}</h2><p>{esc(x.message)}</p>{_list(x.details)}')
        body.append(
            f'<p>high-level trace: <span class="trace">⟨{esc(", ".join(a.pretty() for a in x.hl_trace))}⟩</span></p>'
        )
        if t is not None and t.columns:
            body.append(f'<div class="scroll">{timeline_svg(t, tips, key=f"v{k}")}</div>')
        else:
            body.append('<p class="dim">low-level witness: ⟨⟩ (the initial belief)</p>')
    if v.violations:
        body.insert(3, legend())
    body.append('<div id="info">hover over a step for its exact values</div>')
    return _page(f"dsctl: verify-mapping {v.mapping}", "\n".join(body), tips)
