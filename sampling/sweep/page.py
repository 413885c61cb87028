"""The sweep report, ``--out/index.html``.

The corpus's error and cost per configuration, the Pareto fronts, a sortable table, and each
texture's tasks with links to their comparison reports.

Like the comparison report, the page is one file with inline CSS and script, its plots PNGs under
``images/``, so the folder can be moved whole.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sampling._files import atomic_write, atomic_write_text
from sampling.report.assets import SCRIPT, STYLE
from sampling.report.sections import esc, figure, ms, num, toc
from sampling.sweep.aggregate import COSTS, ERRORS, ConfigSummary, corpus_front, summarise, texture_fronts
from sampling.sweep.tasks import Task


def _save(fig, path: str) -> tuple[int, int]:
    import matplotlib.pyplot as plt

    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")
    w, h = (int(round(x)) for x in fig.get_size_inches() * fig.dpi)
    plt.close(fig)
    return w, h


def distributions_plot(path: str, summaries: Sequence[ConfigSummary]) -> tuple[int, int]:
    """Box plots over the corpus, one row per configuration, one panel per error and cost figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(k, t) for k, t in ERRORS + COSTS if any(s.values.get(k, np.zeros(0)).size for s in summaries)]
    height = 1.4 + 0.22 * len(summaries)
    fig, axes = plt.subplots(1, len(panels), figsize=(2.2 * len(panels) + 1.6, height), dpi=100, sharey=True,
                             squeeze=False)  # fmt: skip
    names = [s.name for s in summaries]
    for ax, (key, title) in zip(axes[0], panels, strict=True):
        scale = 1e3 if key == "time_s" else 1.0  # shown in ms
        data = [s.values.get(key, np.zeros(0)) * scale for s in summaries]
        shown = [d[d > 0] if d.size else np.array([np.nan]) for d in data]
        ax.boxplot([d if d.size else np.array([np.nan]) for d in shown], orientation="horizontal", widths=0.6,
                   whis=(0, 100), medianprops={"color": "k"})  # fmt: skip
        if any(d.size and np.nanmax(d) / max(np.nanmin(d), 1e-30) > 20 for d in shown if np.isfinite(d).any()):
            ax.set_xscale("log")
        ax.set_title(title.replace("(s)", "(ms)"), fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(axis="x", alpha=0.3)
    axes[0][0].set_yticks(range(1, len(names) + 1), names)
    axes[0][0].invert_yaxis()
    fig.tight_layout()
    return _save(fig, path)


def front_plot(path: str, summaries: Sequence[ConfigSummary], rows: Sequence[dict], key: str, title: str,
               time_kind: str) -> tuple[int, int]:  # fmt: skip
    """Corpus medians (bars: median q1–q3 of the tasks' repeats), their front bold, each texture's front thin."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import ticker

    fig, ax = plt.subplots(figsize=(6.8, 5.2), dpi=100)
    for k, front in enumerate(texture_fronts(rows, key).values()):
        ax.plot([r["time_s"] * 1e3 for r in front], [r[key] for r in front], "-", marker=".", ms=3, lw=0.7,
                alpha=0.6, color="0.55", label="each texture's own front" if k == 0 else None)  # fmt: skip
    medians = [s.median_row() for s in summaries]
    ok = [m for m in medians if m.get(key) and m["time_s"] > 0]
    palette = plt.get_cmap("tab10")
    families = list(dict.fromkeys(m["family"] for m in ok))
    for m in ok:
        q1, q3 = m.get("time_s_q1", m["time_s"]), m.get("time_s_q3", m["time_s"])
        ax.errorbar([m["time_s"] * 1e3], [m[key]], xerr=[[(m["time_s"] - q1) * 1e3], [(q3 - m["time_s"]) * 1e3]],
                    fmt="o", ms=4, color=palette(families.index(m["family"]) % 10), zorder=3)  # fmt: skip
        ax.annotate(m["name"], (m["time_s"] * 1e3, m[key]), fontsize=6, xytext=(3, 2), textcoords="offset points")
    front = {n for n in corpus_front(summaries, key)}
    line = sorted((m for m in ok if m["name"] in front), key=lambda m: m["time_s"])
    # ringed as well as joined: a front of one configuration is a point, not a line
    ax.plot([m["time_s"] * 1e3 for m in line], [m[key] for m in line], "-", marker="o", ms=11, mfc="none", mec="k",
            color="k", lw=2, zorder=2, label="front of the corpus medians")  # fmt: skip
    for fam in families:
        ax.plot([], [], "o", color=palette(families.index(fam) % 10), label=fam)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):  # plain numbers, not 5x10^0: the medians often span under a decade
        axis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(ticker.FuncFormatter(lambda v, _: f"{v:.2g}"))
    ax.set_xlabel(f"median texture {time_kind} per frame over the corpus (ms, log)")
    ax.set_ylabel(f"median {title} (log)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return _save(fig, path)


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
        w, h = distributions_plot(os.path.join(out, "images", "distributions.png"), summaries)
        parts.append("<section id='distributions'><h2>Error and cost over the corpus</h2><p>Per configuration, "
                     "its figures over every task: boxes q1–q3, the line the median, whiskers min and max.</p>"
                     f"{figure('images/distributions.png', w, h, 'error and cost per configuration over the corpus')}"
                     "</section>")  # fmt: skip
        parts.append("<section id='front'><h2>Pareto front</h2><p>Each configuration at its corpus median (bars: "
                     "the median over the tasks of their repeats' q1–q3); bold: the noise-aware front of those "
                     "medians (rings); thin grey lines: each texture's own front.</p><div class='grid'>")  # fmt: skip
        for key, title in ERRORS:
            name = f"front_{key}.png"
            pw, ph = front_plot(os.path.join(out, "images", name), summaries, rows, key, title, time_kind)
            parts.append(figure(f"images/{name}", pw, ph, f"time against {title}"))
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
