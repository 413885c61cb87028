"""The report's residency study: the error of rendering within a texture-memory budget, per filter.

For each studied filter, every textured material's lookups (the scene's recorded uv and derivatives)
are prepared once (:class:`~sampling.residency.render.BudgetFrame`) and rendered under budgets from
100 % of the demanded tiles down to the packed tail alone, each texture getting the same share of
its own demanded bytes above its tail (``"demand"`` policy). The error is the RMSE over the textured
pixels (the lookups a budget governs) against the box truth and against the unconstrained render.
The MinMip feedback map of each texture under each filter is kept for the pictures
(docs/residency.md).
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from sampling._files import atomic_write
from sampling.report.images import Scale, false_colour
from sampling.report.sections import esc, figure, num
from sampling.residency import NOT_REQUESTED, TILE_BYTES, Budget, feedback
from sampling.residency.render import BudgetFrame
from sampling.scene.materials import to_rgb
from sampling.scene.render import sampler_overrides

STUDY_FILTERS = ("trilinear", "aniso16", "ewa")
STUDY_SHARES = (1.0, 0.5, 0.25, 0.1, 0.0)
STUDY_PIXELS = 320 * 200  # above this the study takes a regular grid of every step-th row and column
FEEDBACK_REGION = (16, 16)
STUDY_PLOT = "residency_budget.png"
PLOT_SIZE = (900, 420)


_S_PER_STUDY_PIXEL = 2.5e-4  # seconds per study pixel, all filters and budgets (640x400: every 2nd pixel, ~16 s)


def residency_study_cost(pixels: int) -> float:
    """Estimated seconds of the study on an image of ``pixels`` pixels (for the progress estimate)."""
    step = study_step(pixels)
    return _S_PER_STUDY_PIXEL * pixels / step**2


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return float(np.sqrt(np.mean(d * d))) if d.size else 0.0


def study_step(pixels: int) -> int:
    """Row and column step of the study's pixel grid: about :data:`STUDY_PIXELS` pixels at any size."""
    return max(1, int(np.ceil(np.sqrt(pixels / STUDY_PIXELS) - 1e-9)))


def residency_study(batches, truth: np.ndarray, filters=STUDY_FILTERS, shares=STUDY_SHARES, *,
                    device: str | None = "cpu", fraction=None) -> dict:  # fmt: skip
    """Rows (filter, share, budget and resident bytes, RMSE to the truth and to the unconstrained) and feedback maps.

    Args:
        batches: the scene's recorded lookups (``record_lookups``), one batch per material.
        truth: the box truth (H, W, 3), linear.
        filters: filter names (:func:`~sampling.scene.render.sampler_overrides`).
        shares: budget shares of the demanded bytes above the packed tails (1: nothing clamped, 0: tails alone).
        device: the Warp device.
        fraction: called with the share of the study done (progress).
    """
    t0 = time.perf_counter()
    textured = [b for b in batches if getattr(b.request.material, "kind", None) == "textured"]
    flat_truth = np.asarray(truth, np.float64).reshape(-1, 3)
    height, width = truth.shape[:2]
    step = study_step(height * width)
    rows, maps = [], {}
    for k, name in enumerate(filters):
        overrides = sampler_overrides(name)
        frames = []
        for b in textured:
            material, req = b.request.material, b.request
            y, x = np.divmod(np.asarray(req.pixels), width)
            on = (y % step == 0) & (x % step == 0)
            if not on.any():
                continue
            sampler = dataclasses.replace(material.sampler, **overrides)
            frame = BudgetFrame(material.texture, sampler, req.buffer("uv")[on], req.buffer("duv_dx")[on],
                                req.buffer("duv_dy")[on], device=device)  # fmt: skip
            frames.append((np.asarray(req.pixels)[on], frame))
            maps[(name, b.name)] = feedback(frame.trace, material.texture, FEEDBACK_REGION)
        pixels = np.concatenate([p for p, _ in frames]) if frames else np.zeros(0, np.int64)
        for j, share in enumerate(shares):
            images, unconstrained, budget, resident, clamped = [], [], 0, 0, 0
            for _, frame in frames:
                tail = frame.layout.tail_bytes
                spare = (frame.demand_bytes - tail) // TILE_BYTES
                b_bytes = tail + int(round(share * spare)) * TILE_BYTES
                r = frame.render(Budget(b_bytes))
                images.append(to_rgb(r.image))
                unconstrained.append(to_rgb(r.unconstrained))
                budget, resident = budget + b_bytes, resident + r.resident.resident_bytes
                clamped += int((r.clamp > 0).sum())
            image = np.concatenate(images) if images else np.zeros((0, 3))
            base = np.concatenate(unconstrained) if unconstrained else np.zeros((0, 3))
            rows.append({"filter": name, "share": share, "budget_bytes": budget, "resident_bytes": resident,
                         "demand_bytes": sum(f.demand_bytes for _, f in frames),
                         "rmse": _rmse(image, flat_truth[pixels]), "rmse_unconstrained": _rmse(image, base),
                         "rmse_full": _rmse(base, flat_truth[pixels]),
                         "clamped_share": clamped / max(pixels.size, 1)})  # fmt: skip
            if fraction is not None:
                fraction((k + (j + 1) / len(shares)) / len(filters))
    return {"rows": rows, "feedback": maps, "region": list(FEEDBACK_REGION), "filters": list(filters),
            "shares": list(shares), "pixel_step": step, "seconds": time.perf_counter() - t0}  # fmt: skip


def study_plot(rows: list[dict], path: str) -> None:
    """RMSE against the box truth (solid) and against the unconstrained render (dashed) over resident MB."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure

    fig = Figure(figsize=(PLOT_SIZE[0] / 100, PLOT_SIZE[1] / 100), dpi=100)
    ax = fig.subplots()
    for k, name in enumerate(dict.fromkeys(r["filter"] for r in rows)):
        sel = [r for r in rows if r["filter"] == name]
        colour = colormaps["tab10"](k % 10)
        x = [r["resident_bytes"] / 2**20 for r in sel]
        ax.plot(x, [r["rmse"] for r in sel], "-o", ms=4, color=colour, label=f"{name}: vs box truth")
        ax.plot(x, [r["rmse_unconstrained"] for r in sel], "--x", ms=4, color=colour, label=f"{name}: vs unconstrained")
    ax.set_xlabel("resident MB (all textures; left end: packed tails alone, right end: every demanded tile)")
    ax.set_ylabel("linear RMSE over the textured pixels")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"), suffix=".png")


def feedback_picture(min_mip: np.ndarray, levels: int, zoom: int | None = None) -> np.ndarray:
    """A MinMip map as 8-bit RGB: the level through viridis (0 = finest), unrequested regions grey.

    ``zoom``: whole-pixel magnification (None: the largest that keeps the picture within 256 pixels, at least 1).
    """
    zoom = max(1, 256 // max(min_mip.shape)) if zoom is None else zoom
    scale = Scale("viridis", 0.0, float(max(levels - 1, 1)), False, "MinMip: most detailed level requested")
    rgb = false_colour(min_mip.astype(np.float64), scale, mask=min_mip != NOT_REQUESTED)
    return np.repeat(np.repeat(rgb, zoom, 0), zoom, 1)


def study_pictures(study: dict, put, plot_path: str | None) -> dict:
    """The plot and one feedback picture per (filter, material) (``put(name, rgb8)`` writes one)."""
    if not study.get("rows"):
        return {}
    if plot_path:
        study_plot(study["rows"], plot_path)
        plot_path = f"images/{os.path.basename(plot_path)}"
    shown = {}
    for (name, material), m in study["feedback"].items():
        levels = int(m[m != NOT_REQUESTED].max()) + 1 if (m != NOT_REQUESTED).any() else 1
        picture = feedback_picture(m, max(levels, 2))
        shown[(name, material)] = (put(f"residency_{name}_{material}", picture), picture.shape[1], picture.shape[0])
    return {"plot": plot_path, "feedback": shown}


def residency_section(report: dict, pictures: dict) -> list[str]:
    """The study's HTML: the error-vs-budget plot, the feedback maps, and the table."""
    study, shown = report.get("residency") or {}, pictures.get("residency") or {}
    rows = study.get("rows") or []
    if not rows or not shown:
        return []
    step = study.get("pixel_step", 1)
    out = [
        "<section id='residency'><h2>Residency: error against the texture-memory budget</h2>"
        "<p>Each textured material's lookups rendered with only a budget's worth of its texture's 64 KB tiles "
        "resident: the packed mip tail, then the tiles the frame demands, coarse levels first and by demand within "
        "a level; every sample clamped to the finest level at which all it reads is resident (textureClamp with a "
        "residency retry). Budgets run from every demanded tile (right: the unconstrained render) down to the "
        "packed tails alone (left). Solid: RMSE over the textured pixels against the box truth; dashed: against "
        f"the unconstrained render{'' if step == 1 else f'; every {step}th row and column'} "
        "(docs/residency.md).</p>",
    ]
    if shown.get("plot"):
        plot = esc(shown["plot"])  # a link, as the report's pictures are: a click opens the file
        out.append(f"<div class='scroll'><a href='{plot}'><img src='{plot}' width='{PLOT_SIZE[0]}' "
                   f"height='{PLOT_SIZE[1]}' alt='error against the texture-memory budget'></a></div>")  # fmt: skip
    region = study.get("region", list(FEEDBACK_REGION))
    out.append(f"<p>MinMip feedback maps ({region[0]}x{region[1]}-texel regions of level 0): the most detailed "
               "level each region's reads request, viridis from level 0 (dark) to the coarsest read (yellow); "
               "grey: not requested.</p><div class='grid'>")  # fmt: skip
    for (name, material), (src, w, h) in shown["feedback"].items():
        out.append(figure(src, w, h, f"{name}: {material}"))
    out.append("</div>")
    keys = ("share", "budget_bytes", "resident_bytes", "clamped_share", "rmse", "rmse_unconstrained")
    out.append("<div class='scroll'><table><tr><th>filter</th>" + "".join(f"<th>{esc(k)}</th>" for k in keys)
               + "</tr>")  # fmt: skip
    for r in rows:
        out.append(f"<tr><td>{esc(r['filter'])}</td>" + "".join(f"<td class='num'>{num(r[k])}</td>" for k in keys)
                   + "</tr>")  # fmt: skip
    out.append("</table></div></section>")
    return out
