"""Write a comparison to a folder: PNGs, results.json, index.html and the time-vs-error plot."""

from __future__ import annotations

import json
import math
import os

import numpy as np

from sampling._files import atomic_write_text
from sampling.report import images, plots
from sampling.report.html import write_index
from sampling.report.runner import Comparison

CROP_SCALE = 4


def _json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    return v


def crop_boxes(base) -> list[tuple[tuple[int, int, int, int], str]]:
    """Zoom regions: the horizon band (the highest rows with texture work) and a sphere silhouette."""
    hit = base.rays.prim_id >= 0
    h, w = hit.shape
    cw, ch = max(8, w // 4), max(8, h // 6)
    boxes = []
    rows = np.flatnonzero(hit.any(axis=1))
    if rows.size:
        y0 = int(min(max(rows[0] - ch // 4, 0), h - ch))
        x0 = (w - cw) // 2
        boxes.append(((x0, y0, x0 + cw, y0 + ch), "horizon"))
    from sampling.scene.primitives import Sphere

    for k, prim in enumerate(base.scene.primitives):
        if isinstance(prim, Sphere):
            ys, xs = np.nonzero(base.rays.prim_id == k)
            if xs.size:
                x1 = int(min(xs.max() + cw // 4, w))
                x0 = max(0, x1 - cw)
                yc = int(np.median(ys))
                y0 = int(min(max(yc - ch // 2, 0), h - ch))
                boxes.append(((x0, y0, x0 + cw, y0 + ch), f"silhouette of sphere {k}"))
                break
    return boxes


def write_report(cmp: Comparison, out_dir: str) -> dict:
    """Write the report into ``out_dir`` (created if needed); return the results.json content."""
    os.makedirs(out_dir, exist_ok=True)
    img_dir = os.path.join(out_dir, "images")
    os.makedirs(img_dir, exist_ok=True)
    rel = lambda name: f"images/{name}.png"  # noqa: E731
    put = lambda name, rgb8: images.write_png(os.path.join(out_dir, rel(name)), rgb8)  # noqa: E731

    truth = cmp.truth.reference
    pictures: dict = {"truth": rel("truth"), "truth_stderr": rel("truth_stderr"), "plot": "time_vs_error.png"}
    put("truth", images.to_srgb8(truth.image))
    # scaled to the 99th percentile: a few HDR pixels (the sun) would otherwise leave the map black
    top = max(float(np.percentile(truth.stderr, 99)), 1e-6)
    put("truth_stderr", images.false_colour(truth.stderr, 0.0, top, "viridis"))
    if cmp.truth_gaussian is not None:
        pictures["truth_gaussian"] = rel("truth_gaussian")
        put("truth_gaussian", images.to_srgb8(cmp.truth_gaussian.reference.image))

    max_err = max(float(r.error_map.max()) for r in cmp.runs) or 1e-6
    lods = np.concatenate([r.lod[np.isfinite(r.lod)] for r in cmp.runs] + [np.zeros(1)])
    lod_lo, lod_hi = float(lods.min()), float(lods.max())
    max_texels = max(int(r.texels.max()) for r in cmp.runs) or 1
    max_probes = max(int(r.probes.max()) for r in cmp.runs) or 1
    boxes = crop_boxes(cmp.base)
    for r in cmp.runs:
        name = r.config.name
        rgb = images.to_srgb8(r.image)
        worked = r.texels > 0
        pics = {
            "image": rel(name),
            "error": rel(f"{name}_error"),
            "lod": rel(f"{name}_lod"),
            "texels": rel(f"{name}_texels"),
            "probes": rel(f"{name}_probes"),
            "crops": [],
        }
        put(name, rgb)
        put(f"{name}_error", images.false_colour(r.error_map, 0.0, max_err, "inferno"))
        put(f"{name}_lod", images.false_colour(r.lod, lod_lo, lod_hi, "viridis", mask=np.isfinite(r.lod)))
        # log scale: texel counts span 1 (nearest) to thousands (EWA at the horizon)
        put(
            f"{name}_texels",
            images.false_colour(np.log2(1.0 + r.texels), 0, np.log2(1.0 + max_texels), "magma", mask=worked),
        )
        put(f"{name}_probes", images.false_colour(r.probes, 0, max_probes, "cividis", mask=worked))
        for k, (box, label) in enumerate(boxes):
            put(f"{name}_crop{k}", images.zoom(rgb, box, CROP_SCALE))
            pics["crops"].append((rel(f"{name}_crop{k}"), f"{label}, {CROP_SCALE}x"))
        pictures[name] = pics
    pictures["truth_crops"] = []
    for k, (box, label) in enumerate(boxes):
        put(f"truth_crop{k}", images.zoom(images.to_srgb8(truth.image), box, CROP_SCALE))
        pictures["truth_crops"].append((rel(f"truth_crop{k}"), f"truth: {label}, {CROP_SCALE}x"))

    rows = [r.numbers for r in cmp.runs]
    front = plots.pareto_front([r["time_s"] for r in rows], [r["rmse"] for r in rows])
    plots.time_error_plot(os.path.join(out_dir, "time_vs_error.png"), rows)
    report = {
        "schema": "texsim-compare/1",
        "scene": cmp.scene_name,
        "device": cmp.device,
        "versions": cmp.versions,
        "settings": cmp.settings,
        "truth": {
            "pixel_filter": cmp.truth.pixel_filter,
            "samples_per_pixel": round(cmp.truth.samples_per_pixel, 1),
            "stderr_max": float(truth.stderr.max()),
            "stderr_mean": float(truth.stderr.mean()),
            "pixels_at_strata_cap": cmp.truth.capped,
            "gaussian_stderr_max": float(cmp.truth_gaussian.reference.stderr.max()) if cmp.truth_gaussian else None,
        },
        "skipped": cmp.skipped,
        "pareto_front": [rows[i]["name"] for i in front],
        "results": rows,
    }
    report = _json_safe(report)
    atomic_write_text(os.path.join(out_dir, "results.json"), json.dumps(report, indent=2))
    write_index(os.path.join(out_dir, "index.html"), report, pictures)
    return report
