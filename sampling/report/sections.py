"""The top of the report page: summary, contents, A/B viewer, results table; and the HTML helpers.

Images are shown at their natural size or an integer zoom, never scaled by the browser: every
``<img>`` gets its displayed size in pixels as ``width``/``height``.
"""

from __future__ import annotations

import html
import math
import re

esc = html.escape
def num(v, digits: int = 4) -> str:
    """A number for the page: ``digits`` significant digits, thousands separators for integers, – for None."""
    if v is None:
        return "–"
    if isinstance(v, str):
        return "∞" if v == "inf" else esc(v)
    if isinstance(v, float) and math.isinf(v):
        return "∞"
    if isinstance(v, int):
        return f"{v:,}"
    return f"{v:.{digits}g}"


def ms(seconds) -> str:
    """Seconds as milliseconds, three significant digits."""
    return "–" if seconds is None else f"{seconds * 1e3:.3g} ms"


def display_zoom(width: int, shown: int = 320) -> int:
    """Integer zoom of ``width``-pixel images: 1 at ``shown`` px and wider, up to 4 for tiny test images."""
    return int(min(max(shown // max(width, 1), 1), 4))


def colour_bar(scale, width: int) -> str:
    """A colour bar of ``scale`` (CSS gradient and tick labels), ``width`` px wide (at least 160)."""
    width = max(width, 160)
    stops = ", ".join(scale.gradient_stops())
    ticks = scale.ticks()
    spans = []
    for k, (t, label) in enumerate(ticks):
        cls = " class='first'" if k == 0 and t < 0.05 else (" class='last'" if t > 0.95 else "")
        spans.append(f"<span{cls} style='left:{100 * t:.1f}%'>{esc(label)}</span>")
    kind = "log10 scale" if scale.log else "linear scale"
    return (
        f"<div class='bar' style='width:{width}px'><div class='ramp' style='background:linear-gradient(to right, "
        f"{stops})'></div><div class='ticks'>{''.join(spans)}</div>{esc(scale.label)} ({kind}, "
        f"{num(scale.vmin, 2)} to {num(scale.vmax, 2)}, clipped at both ends)</div>"
    )


def figure(src: str, w: int, h: int, caption: str, bar: str = "") -> str:
    """An image in a horizontally scrolling box, its colour bar (HTML) and a caption.

    The image is shown at ``w`` x ``h`` (its natural size or a whole multiple) and links to the file itself.
    """
    return (
        "<figure><div class='scroll'>"
        f'<a class="full" href="{esc(src)}" title="open at full size"><img src="{esc(src)}" width="{w}" height="{h}" '
        f'alt="{esc(caption)}"></a></div>{bar}<figcaption>{esc(caption)}</figcaption></figure>'
    )


def plot_figure(src: str, svg: str, caption: str) -> str:
    """A plot drawn inline (``svg``: hover a point for its numbers), a caption, and a link to its file ``src``."""
    return (
        f"<figure class='plot'><div class='scroll'>{svg}</div><figcaption>{esc(caption)} "
        f"(<a href='{esc(src)}'>{esc(src)}</a>)</figcaption></figure>"
    )


def rank_key(report: dict) -> str:
    """The time the summary, the fronts and the plots rank by (``time_s_textured`` or ``time_s``)."""
    return report["settings"]["timing"].get("rank_key", "time_s")


def _front_words(report: dict, key: str, names: list[str]) -> str:
    rows, t = {r["name"]: r for r in report["results"]}, rank_key(report)
    items = [
        f"<a href='#f-{esc(n)}'>{esc(n)}</a> ({ms(rows[n].get(t))}, RMSE {num(rows[n].get(key), 3)})" for n in names
    ]
    return " → ".join(items) if items else "–"


def summary(report: dict) -> list[str]:
    """The summary: the scene, size, the Pareto fronts and the cheapest filter within X % of the best."""
    s, rows = report["settings"], {r["name"]: r for r in report["results"]}
    out = [f"<section id='summary'><h2>Summary</h2><p><b>Scene</b> {esc(report['scene_description']['summary'])}</p>"]
    out.append(
        f"<p><b>Run</b>: {s['width']}x{s['height']} pixels, {len(rows)} filter configurations, median of "
        f"{s['repeats']} timed repeats each, on {esc(report['machine']['cpu'])} "
        f"({report['machine']['texsim_threads']} threads). Errors are RMSE of linear values clamped to [0, 1].</p>"
    )
    what = s["timing"].get("rank_what", "the whole frame's lookups (time_s)")
    out.append(f"<p><b>Times ranked</b>: {esc(what)}.</p>")
    out.append("<p><b>Pareto front</b> (no other filter is at least as accurate <i>and</i> faster beyond both "
               "timing spreads), ordered by time, with RMSE:</p><ul>")  # fmt: skip
    out.append(f"<li>against the box truth: {_front_words(report, 'rmse', report['pareto_front'])}</li>")
    gauss = report["pareto_front_gaussian"]
    if gauss:
        out.append(f"<li>against the Gaussian truth: {_front_words(report, 'rmse_gaussian', gauss)}</li>")
    out.append("</ul>")
    for label, key, pick in (("box", "rmse", "box"), ("Gaussian", "rmse_gaussian", "gaussian")):
        g = report["good_enough"][pick]
        if not g:
            continue
        r, b = rows[g["name"]], rows[g["best"]]
        out.append(
            f"<p><b>Cheapest within {100 * g['tolerance']:.0f} % of the best error</b> (against the {label} truth): "
            f"<a href='#f-{esc(r['name'])}'>{esc(r['name'])}</a>, {ms(r.get(rank_key(report)))}, RMSE "
            f"{num(r[key], 3)}; the most accurate is {esc(b['name'])}, {ms(b.get(rank_key(report)))}, RMSE "
            f"{num(b[key], 3)}.</p>"
        )
    n_warn = len(report["warnings"])
    if n_warn:
        out.append(f"<p class='warn'>{n_warn} caveat(s) about this run: see <a href='#caveats'>Caveats</a>.</p>")
    out.append("</section>")
    return out


SECTION_HEAD = re.compile(r"<section id='([^']+)'><h2>([^<]+)</h2>")


def toc(parts: list[str]) -> list[str]:
    """The table of contents of the sections in ``parts`` (HTML fragments), in their order."""
    heads = [m.groups() for part in parts for m in SECTION_HEAD.finditer(part)]
    items = "".join(f"<li><a href='#{k}'>{v}</a></li>" for k, v in heads)
    return [f"<nav class='toc'><b>Contents</b><ol>{items}</ol></nav>"]


def viewer(report: dict, pictures: dict, w: int, h: int) -> list[str]:
    """A/B viewer: any two of the truths and the filters, slid or flipped, at an integer zoom."""
    choices = [("truth (box)", pictures["truth"])]
    if "truth_gaussian" in pictures:
        choices.append(("truth (Gaussian)", pictures["truth_gaussian"]))
    choices += [(r["name"], pictures[r["name"]]["image"]) for r in report["results"]]
    second = min(1 + ("truth_gaussian" in pictures), len(choices) - 1)

    def options(selected: int) -> str:
        return "".join(
            f"<option value='{esc(src)}'{' selected' if k == selected else ''}>{esc(n)}</option>"
            for k, (n, src) in enumerate(choices)
        )

    z0 = display_zoom(w, 640)  # the viewer is for close looks: 2x at 320 px
    zooms = "".join(f"<option value='{z}'{' selected' if z == z0 else ''}>{z}x</option>" for z in (1, 2, 3, 4, 6, 8))
    return [
        "<section id='viewer'><h2>A/B viewer</h2><p>Compare any two images pixel for pixel (integer zoom, no "
        "smoothing). Slide: A left of the divider, B right. Flip: the button (or F) swaps them in place.</p>",
        "<div class='ab-controls'>",
        f"<label>A <select id='ab-a'>{options(0)}</select></label>",
        f"<label>B <select id='ab-b'>{options(second)}</select></label>",
        "<label><input type='radio' name='ab-mode' value='slide' checked> slide</label>",
        "<label><input type='radio' name='ab-mode' value='flip'> flip</label>",
        "<label>divider <input type='range' id='ab-pos' min='0' max='100' value='50'></label>",
        "<button type='button' id='ab-flip'>flip A/B</button>",
        f"<label>zoom <select id='ab-zoom'>{zooms}</select></label></div>",
        f"<div class='scroll'><div class='ab-stage' id='ab-stage' data-w='{w}' data-h='{h}'>",
        f"<img class='ab-a' id='ab-img-a' src='{esc(choices[0][1])}' width='{w * z0}' height='{h * z0}' alt='A'>",
        f"<img class='ab-b' id='ab-img-b' src='{esc(choices[second][1])}' "
        f"width='{w * z0}' height='{h * z0}' alt='B'></div></div>",
        "<p id='ab-caption' class='sub'></p></section>",
    ]


COLUMNS = [
    # key, heading, formatter (value -> text); values sort numerically via data-v
    ("name", "filter", None),
    ("family", "family", None),
    ("time_s_textured", "textured lookups (ms, median)", lambda v: f"{v * 1e3:.3g}"),
    ("spread_textured", "textured q1–q3 (ms)", None),
    ("time_s_cube", "cube-map lookups (ms, median)", lambda v: f"{v * 1e3:.3g}"),
    ("time_s", "whole frame (ms, median)", lambda v: f"{v * 1e3:.3g}"),
    ("spread", "q1–q3 (ms)", None),
    ("wall_s", "wall (ms, median)", lambda v: f"{v * 1e3:.3g}"),
    ("ns_per_pixel", "ns/pixel", lambda v: f"{v:.3g}"),
    ("overhead_s", "overhead (ms)", lambda v: f"{v * 1e3:.3g}"),
    ("compile_s", "compile (ms)", lambda v: f"{v * 1e3:.3g}"),
    ("texels_per_pixel", "texels/px", lambda v: f"{v:.3g}"),
    ("probes_per_pixel", "probes/px", lambda v: f"{v:.3g}"),
    ("dram_bytes_per_pixel", "DRAM B/px", lambda v: f"{v:.3g}"),
    ("cache_hit_rate", "cache hits", lambda v: f"{v:.1%}"),
    ("resident_mb", "resident MB", lambda v: f"{v:.3g}"),
    ("resident_share", "of full chain", lambda v: f"{v:.1%}"),
    ("rmse", "RMSE (box truth)", lambda v: f"{v:.4g}"),
    ("rmse_gaussian", "RMSE (Gaussian truth)", lambda v: f"{v:.4g}"),
    ("psnr", "PSNR (dB)", lambda v: f"{v:.3g}"),
    ("ssim", "SSIM", lambda v: f"{v:.4g}"),
    ("flip", "FLIP", lambda v: f"{v:.4g}"),
    ("front", "Pareto front", None),
]


def _cell(r: dict, key: str, fmt, fronts: tuple[set, set]) -> str:
    if key == "name":
        return f"<td data-v='{esc(r['name'])}'><a href='#f-{esc(r['name'])}'>{esc(r['name'])}</a></td>"
    if key == "family":
        return f"<td><a href='#family-{esc(r['family'])}'>{esc(r['family'])}</a></td>"
    if key in ("spread", "spread_textured"):
        stem = "time_s" if key == "spread" else "time_s_textured"
        q1, q3 = r.get(f"{stem}_q1"), r.get(f"{stem}_q3")
        if q1 is None or q3 is None:
            return "<td class='num' data-v='0'>–</td>"
        return f"<td class='num' data-v='{q3 - q1}'>{q1 * 1e3:.3g}–{q3 * 1e3:.3g}</td>"
    if key == "front":
        marks = [m for m, f in zip(("box", "Gaussian"), fronts, strict=True) if r["name"] in f]
        return f"<td data-v='{len(marks)}'>{', '.join(marks) or '–'}</td>"
    v = r.get(key)
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
        return f"<td class='num' data-v='{v!r}'>{fmt(v)}</td>"
    if v == "inf":
        return "<td class='num' data-v='1e308'>∞</td>"
    return "<td class='num' data-v='1e308'>–</td>"


def results_table(report: dict) -> list[str]:
    """The sortable results table (click a heading; again to reverse)."""
    fronts = (set(report["pareto_front"]), set(report["pareto_front_gaussian"]))
    heads = "".join(f"<th scope='col'>{esc(h)}</th>" for _, h, _ in COLUMNS)
    out = [
        "<section id='results'><h2>Results table</h2><p>Click a heading to sort (again to reverse). Times: texture "
        f"work per frame, {esc(report['settings']['timing']['time_kind'])}, the scene's "
        "lookups replayed: the textured surfaces' lookups (which the filter governs, and by which the summary, "
        "fronts and plots rank), the cube-map lookups of mirrors and the background, and the whole frame (those, "
        "the irradiance lookups and the calls' fixed cost); wall: the whole frame on the wall clock; ns/pixel: "
        "that time per lookup; overhead: fixed cost "
        "per call, excluded from ns/pixel. DRAM B/px and cache hits: every texture and cube-map lookup of the frame "
        "through the texture-cache model, one cache per texture (docs/cost.md; – where some lookup of the "
        "configuration has no texel trace: results.json's traffic_untraced names them). Bold: on a Pareto front.</p>",
        f"<div class='scroll'><table class='sortable' id='results-table'><thead><tr>{heads}</tr></thead><tbody>",
    ]
    for r in report["results"]:
        cls = " class='front'" if r["name"] in fronts[0] | fronts[1] else ""
        out.append(f"<tr{cls}>" + "".join(_cell(r, k, f, fronts) for k, _, f in COLUMNS) + "</tr>")
    out.append("</tbody></table></div>")
    profiled = [r for r in report["results"] if "rmse_vs_spec" in r]
    if profiled:
        out.append(
            "<h3>Implementation profiles</h3><p>Each profile against the exact (spec) path of the same filter "
            "and against the ground truth, with what its shortcuts save.</p><div class='scroll'><table><tr>"
        )
        out += [f"<th>{h}</th>" for h in ("profile", "spec run", "RMSE vs spec", "RMSE vs truth", "texels saved/px")]
        out.append("</tr>")
        for r in profiled:
            vals = [r["rmse_vs_spec"], r["rmse"], r["texels_saved_vs_spec"]]
            out.append(
                f"<tr><td>{esc(r['name'])}</td><td>{esc(r['spec_name'])}</td>"
                + "".join(f"<td class='num'>{num(v)}</td>" for v in vals)
                + "</tr>"
            )
        out.append("</table></div>")
    out.append("</section>")
    return out
