"""The report's index.html: images side by side, crops, maps, the results table and the plot.

Every picture is a PNG under the report folder, referenced by a relative path, so the folder can be
moved or zipped as a whole.
"""

from __future__ import annotations

import html
import math

from sampling._files import atomic_write_text

STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em; color: #222; }
h1 { margin-bottom: 0.2em; } .sub { color: #666; margin-top: 0; }
table { border-collapse: collapse; font-size: 0.85em; } th, td { padding: 3px 8px; border-bottom: 1px solid #ddd; }
th { background: #f3f3f3; position: sticky; top: 0; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.pareto td:first-child { font-weight: bold; }
.grid { display: flex; flex-wrap: wrap; gap: 12px; } figure { margin: 0; } figcaption { font-size: 0.8em; color: #444; }
img { image-rendering: pixelated; border: 1px solid #ccc; } .note { background: #f8f8e8; padding: 0.5em 1em; }
"""


def _fmt(v, digits: int = 4) -> str:
    if isinstance(v, float):
        if math.isinf(v):
            return "∞"
        return f"{v:.{digits}g}"
    return html.escape(str(v))


def _figure(src: str, caption: str, width: int | None = None) -> str:
    w = f' width="{width}"' if width else ""
    cap = html.escape(caption)
    return f'<figure><img src="{html.escape(src)}"{w} alt="{cap}"><figcaption>{cap}</figcaption></figure>'


def write_index(path: str, report: dict, pictures: dict) -> None:
    """Write ``index.html``.

    Args:
        path: the file to write (through a temporary file: no partial file is left).
        report: the results.json content (``scene``, ``settings``, ``results``, ``skipped``, ...).
        pictures: relative PNG paths: ``truth``, ``plot``, and per configuration name a dict with
            ``image``, ``error``, ``lod``, ``texels``, ``crops`` (list of (path, caption)).
    """
    results = report["results"]
    pareto = set(report.get("pareto_front", []))
    width = report["settings"]["width"]
    shown = max(160, min(320, width * 2))
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>texsim report: {html.escape(report['scene'])}</title>",
        f"<style>{STYLE}</style></head><body>",
        f"<h1>texsim filter comparison: {html.escape(report['scene'])}</h1>",
        f"<p class='sub'>{width}x{report['settings']['height']} pixels, device {html.escape(report['device'])}, "
        f"{report['settings']['repeats']} timed repeats, texsim {html.escape(report['versions']['texsim'])}, "
        f"warp {html.escape(report['versions']['warp'])}</p>",
    ]
    truth = report["truth"]
    parts.append("<h2>Ground truth</h2><div class='grid'>")
    parts.append(
        _figure(
            pictures["truth"],
            f"truth ({truth['pixel_filter']} pixel filter, {truth['samples_per_pixel']} samples/pixel)",
            shown,
        )
    )
    if "truth_gaussian" in pictures:
        parts.append(_figure(pictures["truth_gaussian"], "truth (Gaussian pixel filter)", shown))
    caption = f"truth standard error (max {truth['stderr_max']:.2g}; colours to the 99th percentile)"
    parts.append(_figure(pictures["truth_stderr"], caption, shown))
    for src, crop_caption in pictures.get("truth_crops", []):
        parts.append(_figure(src, crop_caption))
    parts.append("</div>")

    parts.append("<h2>Time against error</h2>")
    parts.append(_figure(pictures["plot"], "median texture time per frame against RMSE; dashed: Pareto front"))

    parts.append("<h2>Results</h2><table><tr>")
    cols = [
        ("name", "filter"),
        ("family", "family"),
        ("time_s", "time (s)"),
        ("compile_s", "compile (s)"),
        ("texels_per_pixel", "texels/px"),
        ("probes_per_pixel", "probes/px"),
        ("rmse", "RMSE"),
        ("rmse_gaussian", "RMSE (Gaussian truth)"),
        ("psnr", "PSNR (dB)"),
        ("ssim", "SSIM"),
        ("flip", "FLIP"),
    ]
    parts += [f"<th>{html.escape(c[1])}</th>" for c in cols] + ["</tr>"]
    for r in results:
        cls = " class='pareto'" if r["name"] in pareto else ""
        cells = "".join(
            f"<td class='num'>{_fmt(r.get(k))}</td>"
            if isinstance(r.get(k), (int, float))
            else f"<td>{_fmt(r.get(k, ''))}</td>"
            for k, _ in cols
        )
        parts.append(f"<tr{cls}>{cells}</tr>")
    parts.append("</table><p>Bold: on the Pareto front (no other filter is both faster and more accurate).</p>")

    profiled = [r for r in results if "rmse_vs_spec" in r]
    if profiled:
        parts.append(
            "<h2>Implementation profiles</h2><p>Each profile against the exact (spec) path of the same "
            "filter and against the ground truth, with what its shortcuts save.</p><table><tr>"
        )
        heads = ["profile", "spec run", "RMSE vs spec", "RMSE vs truth", "texels/px", "texels saved/px", "time (s)"]
        parts += [f"<th>{h}</th>" for h in heads] + ["</tr>"]
        for r in profiled:
            vals = [
                r["name"],
                r["spec_name"],
                r["rmse_vs_spec"],
                r["rmse"],
                r["texels_per_pixel"],
                r["texels_saved_vs_spec"],
                r["time_s"],
            ]
            parts.append("<tr>" + "".join(f"<td class='num'>{_fmt(v)}</td>" for v in vals) + "</tr>")
        parts.append("</table>")

    parts.append("<h2>Images</h2>")
    for r in results:
        pics = pictures[r["name"]]
        parts.append(
            f"<h3 id='{html.escape(r['name'])}'>{html.escape(r['name'])}: {html.escape(r.get('description', ''))}</h3>"
        )
        parts.append("<div class='grid'>")
        parts.append(_figure(pics["image"], f"{r['name']} (RMSE {_fmt(r['rmse'])})", shown))
        parts.append(_figure(pics["error"], "|error| heatmap", shown))
        parts.append(_figure(pics["lod"], "λ map", shown))
        parts.append(_figure(pics["texels"], "texels read per pixel (log scale)", shown))
        if "probes" in pics:
            parts.append(_figure(pics["probes"], "probes per pixel", shown))
        for src, caption in pics.get("crops", []):
            parts.append(_figure(src, caption))
        parts.append("</div>")

    skipped = report.get("skipped", {})
    if skipped:
        parts.append("<h2>Work skipped because the scene did not need it</h2><ul class='note'>")
        parts += [f"<li><b>{html.escape(k)}</b>: {html.escape(str(v))}</li>" for k, v in skipped.items()]
        parts.append("</ul>")
    parts.append("<p>Every number is in <a href='results.json'>results.json</a> (schema: docs/usage.md).</p>")
    parts.append("</body></html>\n")
    atomic_write_text(path, "\n".join(parts))
