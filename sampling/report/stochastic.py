"""The report's stochastic-filtering study: error against samples per pixel, bias and variance apart.

Each stochastic configuration of a comparison (family ``stochastic``) is replayed on the scene's
recorded lookups at every spp of :data:`STUDY_SPP`, for :data:`STUDY_SEEDS` seeds, with white and
with blue noise (sampling/bluenoise.py). Per (filter, noise, spp):

- ``rmse`` / ``rmse_gaussian``: sqrt of the mean over seeds of the squared error against the box and
  Gaussian truths (display range, as every other RMSE of the report);
- ``std``: sqrt of the mean over pixels of the variance over seeds (linear values), the estimator's noise;
- ``bias``: the RMS over pixels of (mean over seeds − the deterministic filter's image) (linear), with
  ``bias_floor`` = std / sqrt(seeds), what that difference is from noise alone when the estimator is
  unbiased: a bias well above the floor would be a real one;
- ``texels_per_pixel``: texels read per pixel that did texture work (one per level per estimate).

Bias and std skip the pixels whose deterministic value leaves [0, 1] (an HDR sun in a mirror), where a
handful of pixels would be the whole number. Cost: Σ spp x seeds x 2 renders per filter (spp 1 to 64,
2 seeds: 508 one-texel estimates per pixel per filter). Images over :data:`FULL_STUDY_PIXELS` sweep a
regular grid of every k-th row and column that keeps about that many pixels (the numbers are means
over pixels, which a regular grid of 16000 estimates well); the 1-spp pictures are full images.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable

import numpy as np

from sampling._files import atomic_write
from sampling.report import metrics
from sampling.report.images import Scale, false_colour, to_srgb8
from sampling.report.replay import replay_frame
from sampling.report.sections import colour_bar, display_zoom, esc, figure, num

STUDY_SPP = (1, 2, 4, 8, 16, 32, 64)
STUDY_PLOT = "stochastic_spp.png"
PLOT_SIZE = (1260, 420)  # pixels: shown at 1:1
STUDY_SEEDS = 2
FULL_STUDY_PIXELS = 160 * 120  # above this the spp sweep renders a regular grid of about this many pixels
# Seconds per one-texel estimate and pixel, measured on the default scene (CPU, 2 threads).
_S_PER_ESTIMATE = {"bilinear": 5e-8, "ewa": 4.5e-7}
NOISES = ("white", "blue")
DETERMINISTIC = {"bilinear": "trilinear", "ewa": "ewa", "bspline": "bspline", "gaussian": None}
"""The deterministic configuration each stochastic kind's mean is (None: not a report configuration)."""


def study_step(pixels: int) -> int:
    """The row and column step of the spp sweep, which keeps about :data:`FULL_STUDY_PIXELS` pixels.

    1 up to about that size; 640x400 sweeps every 4th row and column (16000 pixels).
    """
    return max(1, round(math.sqrt(pixels / FULL_STUDY_PIXELS)))


def study_pixels(shape: tuple[int, int]) -> np.ndarray:
    """(H, W) mask of the pixels the spp sweep renders: a regular grid of every ``study_step``-th row and column."""
    mask = np.zeros(shape, bool)
    step = study_step(shape[0] * shape[1])
    mask[::step, ::step] = True
    return mask


def study_cost(configs, pixels: int, spp: tuple[int, ...] = STUDY_SPP, seeds: int = STUDY_SEEDS) -> float:
    """Estimated seconds of the study on an image of ``pixels`` pixels (for the progress estimate)."""
    swept = pixels / study_step(pixels) ** 2
    cost = sum(_S_PER_ESTIMATE.get(str(c.sampler.get("stochastic")), 1e-7) for c in configs if c.family == "stochastic")
    return cost * sum(spp) * seeds * len(NOISES) * swept


def _subset(batches, mask: np.ndarray) -> list:
    """The batches restricted to the pixels of ``mask`` (each request gathers its own buffers)."""
    import dataclasses

    flat = mask.reshape(-1)
    out = []
    for b in batches:
        pixels = b.request.pixels[flat[b.request.pixels]]
        if pixels.size:
            out.append(dataclasses.replace(b, request=dataclasses.replace(b.request, pixels=pixels, recorded={})))
    return out


def _deterministic(config, runs, batches) -> tuple[str, np.ndarray]:
    from sampling.scene.render import sampler_overrides

    kind = str(config.sampler["stochastic"])
    name = DETERMINISTIC.get(kind)
    if name is None:  # no deterministic twin in the report: the mean of many estimates stands in
        frame = replay_frame(batches, config.sampler, config.seamless, {"seed": 1 << 20, "spp": 1024})
        return f"{kind} (1024-spp mean)", frame.image.astype(np.float64)
    for r in runs:
        if r.config.name == name:
            return name, r.image.astype(np.float64)
    return name, replay_frame(batches, sampler_overrides(name), config.seamless).image.astype(np.float64)


def stochastic_study(configs, runs, batches, truths, *, spp: tuple[int, ...] = STUDY_SPP, seeds: int = STUDY_SEEDS,
                     fraction: Callable[[float], None] | None = None) -> dict:  # fmt: skip
    """The study's rows and the 1-spp images for the pictures (see the module docstring).

    Args:
        configs: the comparison's configurations; those of family ``stochastic`` are studied.
        runs: the comparison's runs (the deterministic twins' images are taken from them).
        batches: the scene's recorded lookups (exact derivatives).
        truths: (box truth, Gaussian truth) ``SceneTruth``.
        spp: the estimates per pixel studied.
        seeds: the seeds per spp (at least 2 for a std).
        fraction: progress callback, 0 to 1.
    """
    tv = metrics.display_range(truths[0].reference.image)
    tg = metrics.display_range(truths[1].reference.image)
    studied = [c for c in configs if c.family == "stochastic" and c.derivatives == "exact"]
    total = max(sum(spp) * seeds * len(NOISES) * len(studied), 1)
    done = 0
    rows, images = [], {}
    mask = study_pixels(tv.shape[:2])
    swept = _subset(batches, mask)
    tv, tg = tv[mask], tg[mask]
    for config in studied:
        det_name, det_full = _deterministic(config, runs, batches)
        det = det_full[mask]
        shown_det = metrics.display_range(det)
        displayable = np.all((det >= 0.0) & (det <= 1.0), axis=-1)
        det_rmse = (metrics.rmse(shown_det, tv), metrics.rmse(shown_det, tg))
        for noise in NOISES:
            one = replay_frame(batches, config.sampler, config.seamless, {"seed": 0, "noise": noise})
            images[(config.name, noise)] = (one.image.astype(np.float64), det_full)
            for k in spp:
                stack = []
                texels = 0.0
                for seed in range(seeds):
                    frame = replay_frame(swept, config.sampler, config.seamless,
                                         {"seed": seed, "spp": k, "noise": noise})  # fmt: skip
                    stack.append(frame.image[mask].astype(np.float64))
                    worked = frame.texels[mask] > 0
                    texels += float(frame.texels[mask][worked].mean()) if worked.any() else 0.0
                    done += k
                    if fraction:
                        fraction(done / total)
                stack = np.stack(stack)
                shown = metrics.display_range(stack)
                var = stack[:, displayable].var(axis=0, ddof=1) if seeds > 1 else np.zeros(1)
                std = float(np.sqrt(var.mean()))
                rows.append({
                    "filter": config.name, "deterministic": det_name, "noise": noise, "spp": k, "seeds": seeds,
                    "rmse": metrics.rmse(shown, tv), "rmse_gaussian": metrics.rmse(shown, tg),
                    "deterministic_rmse": det_rmse[0], "deterministic_rmse_gaussian": det_rmse[1],
                    "bias": float(np.sqrt(np.mean((stack.mean(axis=0)[displayable] - det[displayable]) ** 2))),
                    "bias_floor": std / math.sqrt(seeds), "std": std,
                    "texels_per_pixel": texels / seeds,
                    "pixels": int(mask.sum()), "pixels_skipped": int((~displayable).sum()),
                })  # fmt: skip
    return {"rows": rows, "images": images, "spp": list(spp), "seeds": seeds, "pixels": int(mask.sum()),
            "pixel_step": 1 if mask.all() else 2}  # fmt: skip


def study_plot(rows: list[dict], path: str) -> None:
    """Three panels against spp (log-log): RMSE to the box truth, to the Gaussian truth, std and bias."""
    # The Figure API, not pyplot: it draws off the main thread and imports less (no backend selection).
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    filters = list(dict.fromkeys(r["filter"] for r in rows))
    series = {(f, noise): [r for r in rows if r["filter"] == f and r["noise"] == noise]
              for f in filters for noise in NOISES}
    colours = {f: colormaps["tab10"](k % 10) for k, f in enumerate(filters)}
    style = {"white": "-", "blue": "--"}
    fig = Figure(figsize=(PLOT_SIZE[0] / 100, PLOT_SIZE[1] / 100), dpi=100)
    axes = fig.subplots(1, 3)
    panels = (("rmse", "deterministic_rmse", "RMSE, box truth"),
              ("rmse_gaussian", "deterministic_rmse_gaussian", "RMSE, Gaussian truth"))  # fmt: skip
    for ax, (key, det_key, title) in zip(axes[:2], panels, strict=True):
        for f in filters:
            for noise in NOISES:
                sel = series[f, noise]
                ax.plot([r["spp"] for r in sel], [r[key] for r in sel], style[noise], marker="o", ms=3,
                        color=colours[f], label=f"{f}, {noise}")  # fmt: skip
            first = next(r for r in rows if r["filter"] == f)
            ax.axhline(first[det_key], color=colours[f], lw=1, ls=":",
                       label=f"{first['deterministic']} (deterministic)")  # fmt: skip
        ax.set_title(title)
    ax = axes[2]
    for f in filters:
        for noise in NOISES:
            sel = series[f, noise]
            x = [r["spp"] for r in sel]
            ax.plot(x, [r["std"] for r in sel], style[noise], marker="o", ms=3, color=colours[f])
            ax.plot(x, [r["bias"] for r in sel], style[noise], marker="x", ms=4, lw=0.8, color=colours[f], alpha=0.6)
    sel = series[filters[0], "white"]
    ax.plot([r["spp"] for r in sel], [sel[0]["std"] / math.sqrt(r["spp"]) for r in sel], color="grey", lw=0.8,
            ls="-.", label="1/sqrt(spp)")  # fmt: skip
    # The colours and dashes are the left panel's; here only the markers need a key.
    ax.plot([], [], "o", color="black", ms=3, label="std over seeds")
    ax.plot([], [], "x", color="black", ms=4, alpha=0.6, label="RMS bias (mean − deterministic)")
    ax.set_title("noise (std) and RMS bias")
    for a in axes:
        a.set_xscale("log", base=2)
        a.set_yscale("log")
        a.set_xlabel("spp (one-texel estimates per pixel)")
        a.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[2].legend(fontsize=7)
    axes[0].set_ylabel("linear RMSE")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")


def study_pictures(study: dict, put, plot_path: str | None) -> dict:
    """PNG files of the study: 1-spp images and |image − deterministic| maps, white and blue (``put`` writes one)."""
    if not study.get("rows"):
        return {}
    if plot_path:
        study_plot(study["rows"], plot_path)
        plot_path = f"images/{os.path.basename(plot_path)}"
    scale = Scale("magma", 0.0, 0.25, False, "|1-spp image − deterministic filter|, mean of RGB")
    shown = {}
    for (name, noise), (img, det) in study["images"].items():
        tag = f"stochastic_{name}_{noise}"
        shown[(name, noise)] = (
            put(tag, to_srgb8(img)),
            put(f"{tag}_diff", false_colour(np.abs(img - det).mean(axis=-1), scale)),
        )
    return {"scale": scale, "images": shown, "plot": plot_path}


def study_section(report: dict, pictures: dict) -> list[str]:
    """The study's HTML: the plot, white and blue 1-spp images side by side, and the table."""
    study, shown = report.get("stochastic") or {}, pictures.get("stochastic") or {}
    rows = study.get("rows") or []
    if not rows or not shown:
        return []
    w, h = report["settings"]["width"], report["settings"]["height"]
    z = display_zoom(w)
    out = [
        "<section id='stochastic'><h2>Stochastic texture filtering: error against samples per pixel</h2>"
        "<p>Each estimate reads one texel per level, drawn with its weight in the filter, and the pixel averages "
        "spp estimates, shaded one by one (filtering after shading; docs/filters.md). Lines: RMSE against each "
        "truth of one seed's image (the mean over "
        f"{study['seeds']} seeds of the squared error), white noise solid, blue noise dashed; dotted: the "
        "deterministic filter whose mean the estimator is. Right: the noise (std over seeds) and the RMS of "
        "(mean over seeds − deterministic), which for an unbiased estimator stays at std/sqrt(seeds) "
        "(<code>bias floor</code> in the table).</p>",
    ]
    plot = shown.get("plot")
    if plot:
        out.append(f"<div class='scroll'><img src='{esc(plot)}' width='{PLOT_SIZE[0]}' height='{PLOT_SIZE[1]}' "
                   "alt='error against spp'></div>")  # fmt: skip
    bar = colour_bar(shown["scale"], w * z)
    images = shown["images"]
    out.append("<p>One seed at 1 spp, white and blue noise side by side: the images, then their difference "
               "from the deterministic filter (blue noise spreads the same error more evenly).</p>")  # fmt: skip
    for name in dict.fromkeys(n for n, _ in images):
        out.append("<div class='grid'>")
        for noise in NOISES:
            out.append(figure(images[(name, noise)][0], w * z, h * z, f"{name}, 1 spp, {noise} noise"))
        for noise in NOISES:
            out.append(figure(images[(name, noise)][1], w * z, h * z, f"{name}, {noise}: |image − deterministic|", bar))
        out.append("</div>")
    keys = ("spp", "texels_per_pixel", "rmse", "rmse_gaussian", "std", "bias", "bias_floor")
    out.append("<div class='scroll'><table><thead><tr><th>filter</th><th>noise</th>"
               + "".join(f"<th>{esc(k)}</th>" for k in keys) + "</tr></thead><tbody>")  # fmt: skip
    for r in rows:
        cells = "".join(f"<td>{num(r[k], 3)}</td>" for k in keys)
        out.append(f"<tr><td>{esc(r['filter'])}</td><td>{esc(r['noise'])}</td>{cells}</tr>")
    out.append("</tbody></table></div></section>")
    return out
