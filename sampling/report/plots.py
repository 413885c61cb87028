"""The time-against-error plots of a report: one per ground truth, spreads as error bars.

Each point is a configuration's median texture time (its interquartile range of interleaved repeats
as a horizontal error bar) against its RMSE; the noise-aware Pareto front (sampling.report.pareto)
is ringed (not joined: with spreads it need not be monotone). Labels are placed by adjustText so
the trilinear and anisotropic clusters stay readable.
"""

from __future__ import annotations

from collections.abc import Sequence

from sampling._files import atomic_write
from sampling.report.pareto import timing_of

# The default report's 40 labels need about half a second of adjustText to stop overlapping (0.3 s
# left clusters unreadable, more on a loaded machine); it stops when settled, the cap bounds a crowd.
LABEL_SECONDS = 1.5
PANELS = (("rmse", "box pixel filter"), ("rmse_gaussian", "Gaussian pixel filter"))
SOURCE_MARKERS = {"exact": "o", "coarse": "v", "fine": "s", "cone": "^", "cone_aniso": "D"}
"""The marker of each LOD source (colours are the filter families)."""


def _groups(rows: Sequence[dict], ok: list[int], colours: dict):
    """(indices, colour, marker, legend label) of the rows ``ok`` per filter family and LOD source."""
    sources = list(dict.fromkeys(rows[i].get("derivatives", "exact") for i in ok))
    for (fam, colour), source in ((fc, s) for fc in colours.items() for s in sources):
        idx = [i for i in ok if rows[i]["family"] == fam and rows[i].get("derivatives", "exact") == source]
        if idx:
            yield idx, colour, SOURCE_MARKERS.get(source, "o"), fam if source == "exact" else f"{fam}, LOD: {source}"


TIME_AXES = {
    "time_s_textured": "textured surfaces' lookups",
    "time_s": "whole frame's lookups",
}
"""What the x axis of a time plot measures, per time key (``settings.timing.rank_key``)."""


def _panel(
    ax, rows: Sequence[dict], error_key: str, front: Sequence[int], title: str, colours: dict, time_kind: str,
    time_key: str = "time_s",
) -> None:
    t = [timing_of(r, error_key, time_key) for r in rows]
    ok = [i for i, x in enumerate(t) if x.error == x.error and x.error > 0 and x.median > 0]
    for idx, colour, marker, label in _groups(rows, ok, colours):
        ax.errorbar(
            [t[i].median * 1e3 for i in idx],
            [t[i].error for i in idx],
            xerr=[[(t[i].median - t[i].q1) * 1e3 for i in idx], [(t[i].q3 - t[i].median) * 1e3 for i in idx]],
            fmt=marker,
            ms=5,
            color=colour,
            ecolor=colour,
            elinewidth=1,
            capsize=2,
            label=label,
            zorder=3,
        )
    shown = [i for i in front if i in ok]
    if shown:
        ax.scatter(
            [t[i].median * 1e3 for i in shown],
            [t[i].error for i in shown],
            s=110,
            facecolors="none",
            edgecolors="k",
            lw=1,
            zorder=4,
            label="Pareto front",
        )
    xs = [t[i].median * 1e3 for i in ok]
    ys = [t[i].error for i in ok]
    _label_points(ax, xs, ys, [rows[i]["name"] for i in ok],
                  f"{TIME_AXES.get(time_key, time_key)}: {time_kind} per frame\n(ms; median, bars: q1–q3 of "
                  "repeats; log)",
                  f"time against RMSE: ground truth with the {title}")  # fmt: skip


def _label_points(ax, xs: list[float], ys: list[float], names: list[str], xlabel: str, title: str) -> None:
    """Log-log axes against RMSE, labelled, titled, and the points named by adjustText."""
    from adjustText import adjust_text

    texts = [ax.text(x, y, name, fontsize=7, zorder=5) for x, y, name in zip(xs, ys, names, strict=True)]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("RMSE (linear, display range; log)")
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    _plain_log_labels(ax)
    if texts:
        adjust_text(
            texts,
            x=xs,
            y=ys,
            ax=ax,
            expand=(1.2, 1.4),
            max_move=None,
            time_lim=LABEL_SECONDS,
        )
        # plain leader lines: adjustText's arrow patches cost a second of bezier clipping per panel
        for text, x, y in zip(texts, xs, ys, strict=True):
            tx, ty = text.get_position()
            ax.plot([x, tx], [y, ty], color="0.6", lw=0.5, zorder=1)


def _plain_log_labels(ax) -> None:
    """Log axes labelled 20, 30, 0.05 rather than 2x10^1: matplotlib picks which ticks, we write them plainly."""
    from matplotlib.ticker import LogFormatterSciNotation

    class Plain(LogFormatterSciNotation):
        def __call__(self, x, pos=None):
            return f"{x:g}" if super().__call__(x, pos) else ""

    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(Plain())
        axis.set_minor_formatter(Plain(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
        axis.set_tick_params(which="minor", labelsize=7)


def time_error_plot(
    path: str, rows: Sequence[dict], error_key: str, front: Sequence[int], time_kind: str = "time",
    time_key: str = "time_s",
) -> tuple[int, int]:
    """Write one truth's plot to ``path`` (PNG); return its size in pixels (width, height).

    One figure per truth (not two panels of one) so that a narrow screen stacks them.

    Args:
        path: the PNG to write (atomically).
        rows: results rows (``name``, ``family``, ``time_s``, optional ``time_s_q1``/``time_s_q3``, ``error_key``).
        error_key: ``"rmse"`` (box truth) or ``"rmse_gaussian"``.
        front: indices of the Pareto front against that truth.
        time_kind: what the times are (e.g. "CPU time (all threads)"), for the axis label.
        time_key: which time the x axis shows (``time_s_textured``: the textured surfaces' lookups).
    """
    return _figure(path, rows, lambda ax, colours: _panel(ax, rows, error_key, front, dict(PANELS)[error_key],
                                                           colours, time_kind, time_key))  # fmt: skip


def traffic_error_plot(path: str, rows: Sequence[dict], model: str) -> tuple[int, int]:
    """Write the DRAM-bytes-per-pixel against RMSE (box truth) plot to ``path``; return its size.

    Rows without a traffic figure (filters without a texel trace) are left out.
    """

    def panel(ax, colours: dict) -> None:
        ok = [i for i, r in enumerate(rows) if r.get("dram_bytes_per_pixel") and r.get("rmse", 0) > 0]
        for idx, colour, marker, label in _groups(rows, ok, colours):
            ax.plot([rows[i]["dram_bytes_per_pixel"] for i in idx], [rows[i]["rmse"] for i in idx], marker, ms=5,
                    color=colour, zorder=3, label=label)  # fmt: skip
        _label_points(ax, [rows[i]["dram_bytes_per_pixel"] for i in ok], [rows[i]["rmse"] for i in ok],
                      [rows[i]["name"] for i in ok], f"DRAM bytes per pixel, all texture lookups (log)\n{model}",
                      "memory traffic against RMSE: ground truth with the box pixel filter")  # fmt: skip

    return _figure(path, rows, panel)


def _figure(path: str, rows: Sequence[dict], panel) -> tuple[int, int]:
    """One plot's figure: ``panel(ax, colours by family)`` drawn, the legend below, written as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 5.6), dpi=100)
    palette = plt.get_cmap("tab10")
    families = list(dict.fromkeys(r["family"] for r in rows))
    panel(ax, {fam: palette(k % 10) for k, fam in enumerate(families)})
    handles, labels = ax.get_legend_handles_labels()
    # The legend's rows grow with the families and LOD sources: the figure grows by their height
    # instead of the legend running over the axis label.
    ncol = 4
    legend_h = 0.2 * -(-len(handles) // ncol) + 0.15  # inches at fontsize 8
    height = 5.2 + legend_h
    fig.set_size_inches(6.5, height)
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, legend_h / height, 1, 1))
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")
    size = fig.get_size_inches() * fig.dpi
    plt.close(fig)
    return int(round(size[0])), int(round(size[1]))
