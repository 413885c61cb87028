"""The report's index.html: summary, A/B viewer, plot, table, crops, maps, what ran, caveats, skipped work.

Every picture is a PNG under the report folder, referenced by a relative path, so the folder can be
moved or zipped as a whole; the page has no external resource (its CSS and script are inline).
"""

from __future__ import annotations

from sampling._files import atomic_write_text
from sampling.report.assets import SCRIPT, STYLE
from sampling.report.describe import FAMILY_DOCS, FAMILY_TEXT, accuracy_sentences
from sampling.report.lod_sources import lod_sources_section
from sampling.report.residency_study import residency_section
from sampling.report.sections import (
    colour_bar,
    display_zoom,
    esc,
    figure,
    ms,
    num,
    plot_figure,
    results_table,
    summary,
    toc,
    viewer,
)
from sampling.report.stochastic import study_section


def crops_section(report: dict, pictures: dict) -> list[str]:
    """Every crop of the truth and of every filter, at the same place and zoom, with its pixel rectangle."""
    crops, scale = pictures["crop_list"], pictures["crop_scale"]
    w, h = report["settings"]["width"], report["settings"]["height"]
    overview = display_zoom(w, 640)  # large enough to find the outlines
    out = [
        "<section id='crops'><h2>Crops where filters differ</h2><p>Windows chosen from the images: the zone plate "
        "(where its filters disagree most), then the windows where the filters' images vary most from one another "
        f"(non-overlapping). Each is shown {scale}x with square pixels, the truth first. Magenta outlines on the "
        "truth mark them.</p>",
        "<div class='grid'>",
        figure(pictures["truth_outlined"], w * overview, h * overview, "truth with the crops outlined"),
        "</div>",
    ]
    for k, c in enumerate(crops):
        side = (c.x1 - c.x0) * scale
        out.append(f"<div class='crop-row'><h3 id='crop-{k}'>{esc(c.label)}: {esc(c.rect_text)}</h3><div class='grid'>")
        out.append(figure(pictures["truth_crops"][k], side, side, "truth (box)"))
        for r in report["results"]:
            out.append(figure(pictures[r["name"]]["crops"][k], side, side, f"{r['name']} (RMSE {num(r['rmse'], 3)})"))
        out.append("</div></div>")
    out.append("</section>")
    return out


def truth_section(report: dict, pictures: dict) -> list[str]:
    """The truth images and their standard error (and samples per pixel where known), with colour bars."""
    t, w, h = report["truth"], report["settings"]["width"], report["settings"]["height"]
    z = display_zoom(w)
    scales = pictures["scales"]
    out = ["<section id='truth'><h2>Ground truth</h2><div class='grid'>"]
    out.append(
        figure(pictures["truth"], w * z, h * z, f"truth, box pixel filter ({t['samples_per_pixel']} samples/px)")
    )
    if "truth_gaussian" in pictures:
        out.append(figure(pictures["truth_gaussian"], w * z, h * z, "truth, Gaussian pixel filter (radius 1)"))
    err_bar = colour_bar(scales["stderr"], w * z)
    out.append(figure(pictures["truth_stderr"], w * z, h * z, "standard error of the box truth", err_bar))
    if "truth_samples" in pictures:
        bar = colour_bar(scales["samples"], w * z)
        out.append(figure(pictures["truth_samples"], w * z, h * z, "sub-samples each pixel took (adaptive)", bar))
    out.append("</div>")
    out.append(
        f"<p>Standard error: median {num(t.get('stderr_median'), 2)} over the pixels that hit a surface, max "
        f"{num(t['stderr_max'], 2)} (linear). Differences below it are truth noise, so the |error| maps start at "
        f"{num(scales['error'].vmin, 2)} (that median, or 10^-4 of the maps' top if larger).</p></section>"
    )
    return out


def filters_section(report: dict, pictures: dict) -> list[str]:
    """Per filter: image, |error| (log scale), signed difference, λ, texels and probes, each with its colour bar."""
    w, h = report["settings"]["width"], report["settings"]["height"]
    z = display_zoom(w)
    maps = (("error", "|error| against the box truth"), ("signed", "signed difference from the box truth"),
            ("lod", "λ map"), ("texels", "texels read per pixel"), ("probes", "probes per pixel"))
    out = [
        "<section id='filters'><h2>Every filter: image and maps</h2><p>All maps of a kind share one colour scale, "
        "stated under each. |error| is on a log scale from the truth's median standard error up; the signed "
        "difference is on a symmetric linear scale, ± the median filter's 90th percentile of |difference| (worse "
        "filters saturate). Grey: no "
        f"texture lookup there. Shown at {z}x; click an image for the file itself.</p>"
    ]
    for r in report["results"]:
        p = pictures[r["name"]]
        fam = r["family"]
        out.append(
            f"<h3 id='f-{esc(r['name'])}'>{esc(r['name'])}</h3><p class='sub'>{esc(r.get('description', ''))} "
            f"(<a href='#family-{esc(fam)}'>{esc(fam)} family</a>): {ms(r['time_s'])}, RMSE {num(r['rmse'], 3)} "
            f"(box), {num(r.get('rmse_gaussian'), 3)} (Gaussian), {num(r['texels_per_pixel'], 3)} texels/px</p>"
        )
        out += ["<div class='grid'>", figure(p["image"], w * z, h * z, "image")]
        out += [figure(p[k], w * z, h * z, text, colour_bar(pictures["scales"][k], w * z)) for k, text in maps]
        out.append("</div>")
    out.append("</section>")
    return out


def _table(rows: list[dict], keys: list[tuple[str, str]]) -> str:
    head = "".join(f"<th>{esc(h)}</th>" for _, h in keys)
    body = "".join("<tr>" + "".join(f"<td>{esc(str(r.get(k, '')))}</td>" for k, _ in keys) + "</tr>" for r in rows)
    return f"<div class='scroll'><table><tr>{head}</tr>{body}</table></div>"


def _truth_lines(t: dict) -> list[str]:
    cached = {True: "yes, read from the truth cache", False: "no, computed in this run", None: "not recorded"}
    lines = [
        f"pixel filter: {t['pixel_filter']} (and Gaussian, radius 1); {num(t['samples'])} sub-samples, "
        f"{t['samples_per_pixel']} per pixel",
        f"time: {num(t.get('seconds'), 3)} s, {num(t.get('samples_per_second'), 3)} samples/s; "
        f"cached: {cached.get(t.get('cached'), str(t.get('cached')))}",
        f"standard-error target: {num(t.get('stderr_target'), 3)}; pixels that stopped before the strata cap: "
        + ("–" if t.get("early_share") is None else f"{100 * t['early_share']:.1f} %")
        + f"; pixels at the cap: {num(t.get('pixels_at_strata_cap'))}",
    ]
    if t.get("samples_cap"):
        lines.append(f"samples a fixed-strata truth at the cap would take: {num(t['samples_cap'])}")
    g = t.get("gaussian")
    if g and t.get("one_pass"):
        met = 100 * (g.get("early_share") or 0)
        lines.append(f"Gaussian truth: the same sub-samples, weighted by its filter; max standard error "
                     f"{num(g['stderr_max'], 2)}, pixels that met the target: {met:.1f} %")  # fmt: skip
    elif g:
        lines.append(f"Gaussian truth: {num(g['samples'])} sub-samples, {num(g.get('seconds'), 3)} s, "
                     f"max standard error {num(g['stderr_max'], 2)}")  # fmt: skip
    return lines


def setup_section(report: dict) -> list[str]:
    """The command line, the machine, the scene, the truth's details and the filter families explained."""
    m, d = report["machine"], report["scene_description"]
    rebuilt = " (rebuilt from the settings: the run did not record its command line)" if report.get(
        "command_rebuilt") else ""  # fmt: skip
    out = [
        "<section id='setup'><h2>What ran, and how to rerun it</h2>",
        f"<h3>Command{esc(rebuilt)}</h3><pre>{esc(report['command'])}</pre>",
        "<h3>Machine</h3><ul>",
        f"<li>CPU: {esc(str(m['cpu']))}; {m['logical_cpus']} logical CPUs, {m.get('physical_cores') or '?'} "
        f"physical cores, {m['usable_cpus']} usable; texsim used {m['texsim_threads']} threads</li>",
        f"<li>device: {esc(str(m['device_name']))}; {esc(str(m['os']))}</li>",
        "<li>versions: " + ", ".join(f"{esc(k)} {esc(str(v))}" for k, v in m.get("versions", {}).items()) + "</li>",
        "</ul><h3>Scene</h3>",
        f"<p>{esc(d['summary'])}</p><ul><li>camera: {esc(d['camera'])}</li><li>{esc(d['environment'])}</li></ul>",
        _table(d["primitives"], [("index", "#"), ("kind", "primitive"), ("geometry", "where, how big"),
                                 ("material", "material"), ("uv", "uv")]),
        _table(d["materials"], [("name", "material"), ("kind", "kind"), ("what", "what it shows")]),
        "<h3>Ground truth</h3><ul>" + "".join(f"<li>{esc(x)}</li>" for x in _truth_lines(report["truth"])) + "</ul>",
        "<h3>The filters</h3><p>One paragraph per family; the formulas are in texsim's documentation at the "
        "path given (relative to the repository).</p>",
    ]
    families = list(dict.fromkeys(r["family"] for r in report["results"]))
    standing = accuracy_sentences(report["results"])
    for fam in families:
        members = ", ".join(
            f"<a href='#f-{esc(r['name'])}'>{esc(r['name'])}</a>" for r in report["results"] if r["family"] == fam
        )
        out.append(
            f"<h4 id='family-{esc(fam)}'>{esc(fam)}</h4>"
            f"<p>{esc(FAMILY_TEXT.get(fam, ''))} {esc(standing.get(fam, ''))} "
            f"<code>{esc(FAMILY_DOCS.get(fam, 'docs/filters.md'))}</code></p><p class='sub'>{members}</p>"
        )
    out.append("</section>")
    return out


def study_command(command: str, name: str) -> str:
    """``command`` with ``--study name`` added to the studies it already ran (``--all`` stays as is)."""
    import shlex

    try:
        words = shlex.split(command)
    except ValueError:
        words = command.split()
    if "--all" in words:
        return command
    chosen: list[str] = []
    kept: list[str] = []
    it = iter(words)
    for w in it:
        if w == "--study":
            chosen += next(it, "").split(",")
        elif w.startswith("--study="):
            chosen += w.split("=", 1)[1].split(",")
        else:
            kept.append(w)
    chosen = [c for c in dict.fromkeys([*chosen, name]) if c]
    return shlex.join([*kept, "--study", ",".join(chosen)])


def studies_section(report: dict) -> list[str]:
    """The deeper studies: which ran, and for each that did not, the command that runs it."""
    from sampling.report.configs import studies

    ran = set(report["settings"].get("studies") or [])
    out = ["<section id='studies'><h2>Studies</h2><p>A plain <code>texsim compare</code> runs the default "
           "filter set; each study below adds its configurations or analysis (<code>--study NAME[,NAME]</code>, "
           "or <code>--all</code> for every one).</p><div class='scroll'><table><tr><th>study</th><th>what it adds"
           "</th><th>in this report</th></tr>"]  # fmt: skip
    for name, study in studies().items():
        if name in ran:
            status = "ran"
        else:
            status = f"not run: <code>{esc(study_command(report['command'], name))}</code>"
        out.append(f"<tr><td><b>{esc(name)}</b></td><td>{esc(study.what)}</td><td>{status}</td></tr>")
    out.append("</table></div></section>")
    return out


def caveats_section(report: dict) -> list[str]:
    """Every warning the run printed, and what the page itself could not show."""
    warnings = list(report["warnings"])
    if report["results"] and "time_s_q1" not in report["results"][0]:
        warnings.append("no timing quartiles recorded: the Pareto front used median times without spread")
    out = ["<section id='caveats'><h2>Caveats</h2>"]
    if warnings:
        out.append("<ul class='warn'>" + "".join(f"<li>{esc(w)}</li>" for w in warnings) + "</ul>")
    else:
        out.append("<p>None: the run printed no warning.</p>")
    out.append("</section>")
    return out


def skipped_section(report: dict) -> list[str]:
    """What the run did not have to do, with counts."""
    out = ["<section id='skipped'><h2>Work skipped</h2><p>What this scene did not need, so texsim did not do it.</p>"]
    items = report["skipped"]
    out.append("<ul class='note'>" + "".join(f"<li><b>{esc(k)}</b>: {esc(str(v))}</li>" for k, v in items.items()))
    out.append("</ul></section>")
    return out


def write_index(path: str, report: dict, pictures: dict) -> None:
    """Write ``index.html``.

    Args:
        path: the file to write (through a temporary file: no partial file is left).
        report: the results.json content (``scene``, ``settings``, ``results``, ``truth``, ``machine``, ...).
        pictures: relative PNG paths (``truth``, ``truth_gaussian``, ``truth_stderr``, ``truth_outlined``,
            ``truth_crops``, ``plot``, and per configuration name a dict with ``image``, ``error``, ``signed``,
            ``lod``, ``texels``, ``probes``, ``crops``), the colour ``scales``, ``crop_list`` and ``crop_scale``.
    """
    s = report["settings"]
    w, h = s["width"], s["height"]
    title = f"texsim filter comparison: {report['scene']}, {w}x{h}"
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>",
        f"<h1>{esc(title)}</h1><p class='sub'>texsim {esc(report['versions'].get('texsim', '?'))}, "
        f"device {esc(report['device'])}. Every number is in <a href='results.json'>results.json</a>.</p>",
    ]
    parts += summary(report)
    head = len(parts)
    parts += viewer(report, pictures, w, h)
    time_kind = esc(s["timing"]["time_kind"])
    parts.append(
        "<section id='plot'><h2>Time against error</h2><p>Against the box truth and against the Gaussian truth "
        f"(EWA's own weight). Median {time_kind} per frame of {esc(s['timing'].get('rank_what', 'the frame'))}; "
        "bars q1–q3 of the interleaved repeats; "
        "rings: Pareto front (dominated only by a filter at least as accurate and faster beyond both spreads); "
        "hover a point for its numbers. "
        "The traffic plot puts the error against the DRAM bytes per pixel a texture cache pulls for all the "
        "frame's texture and cube-map lookups (docs/cost.md; a configuration with an untraced lookup is left out)."
        "</p><div class='grid'>"
    )
    for src, (svg, _, _), caption in pictures["plots"]:
        parts.append(plot_figure(src, svg, caption))
    parts.append("</div></section>")
    parts += results_table(report)
    parts += crops_section(report, pictures)
    parts += truth_section(report, pictures)
    parts += filters_section(report, pictures)
    parts += lod_sources_section(report, pictures)
    parts += study_section(report, pictures)
    parts += residency_section(report, pictures)
    parts += studies_section(report)
    parts += setup_section(report)
    parts += caveats_section(report)
    parts += skipped_section(report)
    parts[head:head] = toc(parts[head:])
    parts.append(f"<script>{SCRIPT}</script></body></html>\n")
    atomic_write_text(path, "\n".join(parts))
