"""The time-against-error plot of a report, with the Pareto front marked (matplotlib)."""

from __future__ import annotations

import numpy as np

from sampling._files import atomic_write


def pareto_front(times: list[float], errors: list[float]) -> list[int]:
    """Indices of the configurations no other is both faster and more accurate than, by time."""
    order = sorted(range(len(times)), key=lambda i: (times[i], errors[i]))
    front, best = [], np.inf
    for i in order:
        if errors[i] < best:
            front.append(i)
            best = errors[i]
    return front


def time_error_plot(path: str, rows: list[dict], error_key: str = "rmse") -> None:
    """Scatter of time per frame against ``error_key``, one colour per family, Pareto front joined."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    times = [r["time_s"] * 1e3 for r in rows]
    errors = [r[error_key] for r in rows]
    fig, ax = plt.subplots(figsize=(8, 5), dpi=110)
    families = sorted({r["family"] for r in rows})
    colours = plt.get_cmap("tab10")
    for k, fam in enumerate(families):
        idx = [i for i, r in enumerate(rows) if r["family"] == fam]
        ax.scatter([times[i] for i in idx], [errors[i] for i in idx], color=colours(k), label=fam, s=36, zorder=3)
    for i, r in enumerate(rows):
        ax.annotate(r["name"], (times[i], errors[i]), fontsize=7, xytext=(4, 3), textcoords="offset points")
    front = pareto_front(times, errors)
    ax.plot([times[i] for i in front], [errors[i] for i in front], "k--", lw=1, label="Pareto front", zorder=2)
    ax.set_xscale("log")
    ax.set_xlabel("texture time per frame (ms, median, log scale)")
    ax.set_ylabel(f"{error_key.upper()} against the ground truth (linear)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")
    plt.close(fig)
