"""A sweep's rows summarised over the corpus.

Per configuration: the spread of error and cost over the tasks, its best, median and worst cases;
the Pareto front of the corpus medians and each texture's own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sampling.report.pareto import front_of_rows

ERRORS = (("rmse", "RMSE, box truth"), ("rmse_gaussian", "RMSE, Gaussian truth"))
COSTS = (("time_s", "texture time (s)"), ("texels_per_pixel", "texels / pixel"),
         ("dram_bytes_per_pixel", "DRAM bytes / pixel"))  # fmt: skip
QUANTILES = (0.0, 0.25, 0.5, 0.75, 1.0)


def _finite(values) -> np.ndarray:
    out = np.array([float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)])
    return out[np.isfinite(out)]


def quantiles(values) -> tuple[float, ...] | None:
    """(min, q1, median, q3, max) of the finite values; None when there are none."""
    v = _finite(values)
    return tuple(float(q) for q in np.quantile(v, QUANTILES)) if v.size else None


@dataclass
class ConfigSummary:
    """One configuration over the corpus.

    Attributes:
        name, family, derivatives: the configuration.
        tasks: how many tasks measured it.
        stats: per figure (``rmse``, ``rmse_gaussian``, ``time_s``, ...) its (min, q1, median, q3, max), or None.
        time_spread: median over the tasks of each task's own q1 and q3 of its timed repeats (seconds).
        values: per figure the task values, in task order (for the box plots).
        cases: "best", "median", "worst" -> the task id whose box-truth RMSE it is.
    """

    name: str
    family: str
    derivatives: str
    tasks: int
    stats: dict[str, tuple[float, ...] | None]
    time_spread: tuple[float, float] | None
    values: dict[str, np.ndarray] = field(repr=False, default_factory=dict)
    cases: dict[str, str] = field(default_factory=dict)

    def median_row(self) -> dict:
        """A results-like row of the corpus medians (what the fronts are computed over)."""
        time = self.stats.get("time_s")
        row = {"name": self.name, "family": self.family, "derivatives": self.derivatives,
               "time_s": time[2] if time else math.nan}  # fmt: skip
        if self.time_spread is not None and time:
            row["time_s_q1"], row["time_s_q3"] = min(self.time_spread[0], time[2]), max(self.time_spread[1], time[2])
        for key, _ in ERRORS:
            s = self.stats.get(key)
            row[key] = s[2] if s else None
        return row


def _cases(rows: Sequence[dict]) -> dict[str, str]:
    """The tasks of the best, median and worst box-truth RMSE among ``rows`` (one configuration's)."""
    scored = sorted((float(r["rmse"]), r["task_id"]) for r in rows if _finite([r.get("rmse")]).size)
    if not scored:
        return {}
    return {"best": scored[0][1], "median": scored[(len(scored) - 1) // 2][1], "worst": scored[-1][1]}


def summarise(rows: Sequence[dict]) -> list[ConfigSummary]:
    """Per configuration (in the order rows first name them), its spread over the corpus."""
    by_name: dict[str, list[dict]] = {}
    for r in rows:
        by_name.setdefault(r["name"], []).append(r)
    out = []
    for name, group in by_name.items():
        keys = [k for k, _ in ERRORS + COSTS]
        values = {k: _finite(r.get(k) for r in group) for k in keys}
        q1 = _finite(r.get("time_s_q1") for r in group)
        q3 = _finite(r.get("time_s_q3") for r in group)
        spread = (float(np.median(q1)), float(np.median(q3))) if q1.size and q3.size else None
        out.append(ConfigSummary(name, str(group[0].get("family", "")), str(group[0].get("derivatives", "exact")),
                                 len(group), {k: quantiles(values[k]) for k in keys}, spread, values,
                                 _cases(group)))  # fmt: skip
    return out


def corpus_front(summaries: Sequence[ConfigSummary], error_key: str = "rmse") -> list[str]:
    """Names of the configurations on the noise-aware Pareto front of the corpus medians."""
    rows = [s.median_row() for s in summaries]
    return [rows[i]["name"] for i in front_of_rows(rows, error_key)] if rows else []


def texture_fronts(rows: Sequence[dict], error_key: str = "rmse") -> dict[str, list[dict]]:
    """Per texture, its front over its own tasks' medians: the front's median rows, by time."""
    by_texture: dict[str, list[dict]] = {}
    for r in rows:
        by_texture.setdefault(str(r["texture"]), []).append(r)
    fronts = {}
    for texture, group in by_texture.items():
        medians = [s.median_row() for s in summarise(group)]
        medians = [m for m in medians if m.get(error_key) is not None and math.isfinite(m["time_s"])]
        fronts[texture] = [medians[i] for i in front_of_rows(medians, error_key)]
    return fronts
