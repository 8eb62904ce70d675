"""The pictures of the reports, as inline SVG: the timeline (the z_h band with its misread segments,
the z_l actions, noise and misread marks, the heat strip of the belief with the actual world outlined) and the bars of a
length distribution."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from ...numbers import short
from ..timeline import OTHER, Timeline, describe_column
from .page import esc

LEFT = 180  # the width of the row labels
TOP_BAND = 40  # the z_h band
LABELS = 120  # the z_l actions, written upwards
MARKS = 22  # noise and misread markers
ROW = 20  # one world of the heat strip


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
    """The timeline as SVG: the z_h band above the z_l actions (a segment at whose end z_h misreads
    the actual world outlined in red), noise and misread markers, and the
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
        stroke = ' stroke="#c62828" stroke-width="3"' if band.misread else ' stroke="#555"'
        tip = f"{key}-seg{k}"
        lines = [f"{band.label}: steps {band.start} to {band.end - 1}"]
        lines += [f"  {i}" for i in band.intent]
        if band.state_after:
            lines.append(f"high-level state after: {band.state_after}")
        if not band.complete and not band.unexplained:
            lines.append("(in progress)")
        lines += band.misread
        tips[tip] = "\n".join(lines)
        label = (
            band.label + (" ⇒ " + band.state_after if band.state_after else "") + (" ✗ misread" if band.misread else "")
        )
        out.append(
            f'<g data-tip="{esc(tip)}" class="seg{" misread" if band.misread else ""}"><rect x="{x0 + 1}" y="4" '
            f'width="{x1 - x0 - 2}" height="{TOP_BAND - 8}" rx="4" fill="{fill}"{stroke}{dash}/>'
            f'<text x="{(x0 + x1) / 2}" y="{TOP_BAND / 2 + 4}" text-anchor="middle" class="mono">'
            f"{esc(_fit(label, x1 - x0))}</text><title>{esc(tips[tip])}</title></g>"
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
            tips[tip] = f"step {c.index} {c.action}: " + "; ".join(c.misread)
            dx = -7 if c.noise else 0
            out.append(
                f'<circle data-tip="{esc(tip)}" class="misread" cx="{cx + dx}" cy="{my}" r="5" fill="#fff" '
                f'stroke="#c62828" stroke-width="2.5"><title>{esc(tips[tip])}</title></circle>'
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


def legend(misread: bool = True) -> str:
    """The key to the timeline (``misread``: with the misread mark, for pages that draw it)."""
    ring = (
        '<span><span style="color:#c62828">○</span> misread (z_h reads a mapped atom otherwise than the actual '
        "world; its high-level step outlined in red)</span>"
    )
    return (
        '<p class="legend" id="legend"><span><span class="sw" style="background:#08306b"></span>belief 1</span>'
        '<span><span class="sw" style="background:#c6d9ec"></span>belief low</span>'
        '<span><span class="sw" style="border:2px solid #ff1744"></span>where the robot actually is '
        "(dashed: one of several possibilities)</span>"
        '<span><span style="color:#c2185b">▲</span> noise (an outcome that is not the most likely one where '
        "the robot actually was)</span>"
        + (ring if misread else "")
        + '<span><span class="sw" style="background:#d9ecff"></span>high-level action (dashed: in progress)</span></p>'
    )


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
