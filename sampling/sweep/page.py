"""The sweep report, ``--out/index.html``.

The corpus's error and cost per configuration, the Pareto fronts, a sortable table, and each
texture's tasks with links to their comparison reports.

Like the comparison report, the page is one file with inline CSS, script and SVG plots (each also
written under ``images/``), so the folder can be moved whole. The plots are drawn as SVG with the
comparison report's building blocks (sampling.report.plots, sampling.report.boxplot), not by
matplotlib, whose import and drawing cost the sweep's client about 3 s of CPU.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sampling._files import atomic_write_text
from sampling.report.assets import SCRIPT, STYLE
from sampling.report.boxplot import Panel, box_plot_svg
from sampling.report.plots import Point, Polyline, point_styles, scatter_svg, write_svg
from sampling.report.sections import esc, ms, num, plot_figure, toc
from sampling.sweep.aggregate import COSTS, ERRORS, ConfigSummary, corpus_front, summarise, texture_fronts
from sampling.sweep.tasks import Task


def distributions_plot(path: str, summaries: Sequence[ConfigSummary]) -> tuple[str, int, int]:
    """Write the box plots over the corpus (SVG): one row per configuration, one panel per error and cost figure.

    Returns the SVG, its width and its height in pixels.
    """
    keys = [(k, t) for k, t in ERRORS + COSTS if any(s.values.get(k, np.zeros(0)).size for s in summaries)]
    panels = []
    for key, title in keys:
        scale, unit = (1e3, " ms") if key == "time_s" else (1.0, "")  # times shown in ms
        panels.append(Panel(title.replace("(s)", "(ms)"), [s.values.get(key, np.zeros(0)) * scale for s in summaries],
                            unit))  # fmt: skip
    rows = [s.median_row() for s in summaries]
    styles, _ = point_styles(rows, range(len(rows)))
    svg = box_plot_svg([s.name for s in summaries], panels, [c for c, _ in styles],
                       "error and cost per configuration over the corpus", "tasks")  # fmt: skip
    return write_svg(path, svg)


def front_plot(path: str, summaries: Sequence[ConfigSummary], rows: Sequence[dict], key: str, title: str,
               time_kind: str) -> tuple[str, int, int]:  # fmt: skip
    """Write one truth's front plot (SVG); return the SVG, its width and its height in pixels.

    The corpus medians (bars: median q1–q3 of the tasks' repeats), coloured by family, their front
    ringed and joined bold; each texture's own front a thin grey line.
    """
    medians = [s.median_row() for s in summaries]
    ok = [i for i, m in enumerate(medians) if m.get(key) and m["time_s"] > 0]
    styles, legend = point_styles(medians, ok)
    front = set(corpus_front(summaries, key))
    points = []
    for i, (colour, marker) in zip(ok, styles, strict=True):
        m = medians[i]
        t, q1, q3 = (m.get(k, m["time_s"]) * 1e3 for k in ("time_s", "time_s_q1", "time_s_q3"))
        points.append(Point(t, m[key], m["name"], colour, marker, q1, q3, m["name"] in front,
                            f"{m['name']}: median {t:.3g} ms (q1–q3 {q1:.3g}–{q3:.3g}), median {title} {m[key]:.4g}"
                            + (", on the front of the corpus medians" if m["name"] in front else "")))  # fmt: skip
    line = sorted((p for p in points if p.ring), key=lambda p: p.x)
    # joined as well as ringed: the corpus front reads as one curve beside the textures' own
    lines = [Polyline([(r["time_s"] * 1e3, r[key]) for r in f], tip=f"{texture}: its own front ("
                      + ", ".join(r["name"] for r in f) + ")")
             for texture, f in texture_fronts(rows, key).items() if f]  # fmt: skip
    lines.append(Polyline([(p.x, p.y) for p in line], "#000", 2.0, 1.0, False, "front of the corpus medians"))
    legend = [("#000", "front", "front of the corpus medians"), ("#8c8c8c", "line", "each texture's own front"),
              *legend]  # fmt: skip
    xlabel = (f"median texture {time_kind} per frame over the corpus", "(ms; bars: median q1–q3 of repeats; log)")
    svg = scatter_svg(points, xlabel, f"median {title} (log)", f"time against {title}: corpus medians", legend,
                      False, lines)  # fmt: skip
    return write_svg(path, svg)


_TABLE = (
    ("configuration", None), ("family", None), ("LOD", None), ("tasks", None),
    ("RMSE box (median)", ("rmse", 2)), ("q1", ("rmse", 1)), ("q3", ("rmse", 3)),
    ("RMSE Gaussian (median)", ("rmse_gaussian", 2)), ("time (median)", ("time_s", 2)),
    ("time q1–q3 of repeats", "spread"), ("texels/px", ("texels_per_pixel", 2)),
    ("DRAM B/px", ("dram_bytes_per_pixel", 2)),
)  # fmt: skip


def _td(value, text: str) -> str:
    v = "" if value is None else f" data-v='{esc(str(value))}'"
    return f"<td class='num'{v}>{text}</td>"


def config_table(summaries: Sequence[ConfigSummary], front: set[str]) -> str:
    """The per-configuration table, sortable by any column (click its head)."""
    head = "".join(f"<th>{esc(t)}</th>" for t, _ in _TABLE)
    body = []
    for s in summaries:
        cells = [f"<td>{esc(s.name)}</td>", f"<td>{esc(s.family)}</td>", f"<td>{esc(s.derivatives)}</td>",
                 _td(s.tasks, str(s.tasks))]  # fmt: skip
        for _, how in _TABLE[4:]:
            if how == "spread":
                sp = s.time_spread
                cells.append(_td(sp[1] - sp[0] if sp else None, f"{ms(sp[0])} – {ms(sp[1])}" if sp else "–"))
                continue
            key, i = how
            stat = s.stats.get(key)
            value = stat[i] if stat else None
            cells.append(_td(value, ms(value) if key == "time_s" else num(value, 3)))
        cls = " class='front'" if s.name in front else ""
        body.append(f"<tr{cls}>{''.join(cells)}</tr>")
    return f"<div class='scroll'><table class='sortable' id='configs'><thead><tr>{head}</tr></thead><tbody>" + \
        "".join(body) + "</tbody></table></div>"  # fmt: skip


def _link(task_id: str, reports: set[str], text: str) -> str:
    return f"<a href='reports/{esc(task_id)}/index.html'>{esc(text)}</a>" if task_id in reports else esc(text)


def tasks_table(tasks: Sequence[Task], rows: Sequence[dict], failures: dict[str, str], reports: set[str]) -> str:
    """Per texture its tasks: scene, size, state, the best configuration and a link to its report."""
    by_task: dict[str, list[dict]] = {}
    for r in rows:
        by_task.setdefault(r["task_id"], []).append(r)
    head = "".join(f"<th>{t}</th>" for t in ("texture", "scene", "size", "state", "best (box RMSE)", "RMSE", "report"))
    body = []
    for t in sorted(tasks, key=lambda t: (t.texture_label, t.scene_label, t.width * t.height)):
        mine = [r for r in by_task.get(t.id, []) if isinstance(r.get("rmse"), float)]
        best = min(mine, key=lambda r: r["rmse"]) if mine else None
        rmse = best["rmse"] if best else None
        state = "done" if t.id in by_task else (f"failed: {failures[t.id]}" if t.id in failures else "not run")
        report = _link(t.id, reports, "comparison report") if t.id in reports else "–"
        body.append(f"<tr><td>{esc(t.texture_label)}</td><td>{esc(t.scene_label)}</td>"
                    f"<td data-v='{t.width * t.height}'>{t.width}x{t.height}</td><td>{esc(state)}</td>"
                    f"<td>{esc(best['name']) if best else '–'}</td>{_td(rmse, num(rmse, 3))}"
                    f"<td>{report}</td></tr>")  # fmt: skip
    return f"<div class='scroll'><table class='sortable' id='tasks'><thead><tr>{head}</tr></thead><tbody>" + \
        "".join(body) + "</tbody></table></div>"  # fmt: skip


def cases_table(summaries: Sequence[ConfigSummary], tasks: dict[str, Task], reports: set[str]) -> str:
    """Per configuration its best, median and worst task by box-truth RMSE, linked to their reports."""
    head = "<th>configuration</th><th>best</th><th>median</th><th>worst</th>"
    body = []
    for s in summaries:
        cells = []
        for case in ("best", "median", "worst"):
            t = tasks.get(s.cases.get(case, ""))
            cells.append(f"<td>{_link(t.id, reports, f'{t.texture_label}, {t.scene_label}, {t.width}x{t.height}')}"
                         "</td>" if t else "<td>–</td>")  # fmt: skip
        body.append(f"<tr><td>{esc(s.name)}</td>{''.join(cells)}</tr>")
    return f"<div class='scroll'><table class='sortable' id='cases'><thead><tr>{head}</tr></thead><tbody>" + \
        "".join(body) + "</tbody></table></div>"  # fmt: skip


def write_page(out: str, tasks: Sequence[Task], rows: Sequence[dict], failures: dict[str, str], reports: set[str],
               command: str) -> None:  # fmt: skip
    """Write ``out/index.html`` and its plots under ``out/images``."""
    summaries = summarise(rows)
    done = {r["task_id"] for r in rows}
    time_kind = str(rows[0].get("time_kind", "time")) if rows else "time"
    hosts = sorted({f"{r.get('machine_host')} ({r.get('machine_cpu')}, {r.get('machine_threads')} threads)"
                    for r in rows})  # fmt: skip
    parts = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>texsim sweep</title><style>{STYLE}</style></head><body>",
        f"<h1>texsim sweep: {len(tasks)} tasks</h1><p class='sub'>{len(done)} done, {len(failures)} failed, "
        f"{len(tasks) - len(done) - len(failures)} not run. Every row is in <code>results/*.parquet</code> "
        f"(one file per task).</p><pre>{esc(command)}</pre>",
    ]
    head = len(parts)
    if failures:
        parts.append(f"<p class='warn'>{len(failures)} task(s) failed; their errors are in the "
                     "<a href='#tasks-h'>tasks</a> table and <code>failures/</code>.</p>")  # fmt: skip
    if summaries:
        os.makedirs(os.path.join(out, "images"), exist_ok=True)
        svg, _, _ = distributions_plot(os.path.join(out, "images", "distributions.svg"), summaries)
        parts.append("<section id='distributions'><h2>Error and cost over the corpus</h2><p>Per configuration, "
                     "its figures over every task: boxes q1–q3 (the filter family's colour), the line the median, "
                     "whiskers min and max; hover a box for its numbers.</p>"
                     f"{plot_figure('images/distributions.svg', svg, 'error and cost per configuration')}"
                     "</section>")  # fmt: skip
        parts.append("<section id='front'><h2>Pareto front</h2><p>Each configuration at its corpus median (bars: "
                     "the median over the tasks of their repeats' q1–q3); bold: the noise-aware front of those "
                     "medians (rings); thin grey lines: each texture's own front. Hover a point or a line for "
                     "its numbers.</p><div class='grid'>")  # fmt: skip
        for key, title in ERRORS:
            name = f"images/front_{key}.svg"
            svg, _, _ = front_plot(os.path.join(out, name), summaries, rows, key, title, time_kind)
            parts.append(plot_figure(name, svg, f"time against {title}"))
        parts.append("</div></section>")
        front = set(corpus_front(summaries))
        parts.append("<section id='table'><h2>Configurations</h2><p>Click a column's head to sort by it; bold: "
                     f"on the front of the corpus medians (box truth).</p>{config_table(summaries, front)}</section>")
        by_id = {t.id: t for t in tasks}
        parts.append("<section id='cases'><h2>Best, median and worst cases</h2><p>Per configuration, the tasks of "
                     "its lowest, median and highest box-truth RMSE, linked to their comparison reports.</p>"
                     f"{cases_table(summaries, by_id, reports)}</section>")  # fmt: skip
    parts.append(f"<section id='tasks-h'><h2>Textures and tasks</h2>{tasks_table(tasks, rows, failures, reports)}"
                 "</section>")
    parts.append("<section id='machines'><h2>Machines</h2><ul>" + "".join(f"<li>{esc(h)}</li>" for h in hosts)
                 + "</ul></section>")  # fmt: skip
    parts[head:head] = toc(parts[head:])
    parts.append(f"<script>{SCRIPT}</script></body></html>\n")
    atomic_write_text(os.path.join(out, "index.html"), "\n".join(parts))
