"""Write a comparison to a folder: PNGs, results.json, index.html and the time-vs-error plot.

A comparison made without its command line (a library call) gets one rebuilt from its settings,
and the page says it was rebuilt.
"""

from __future__ import annotations

import json
import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from sampling._files import atomic_write_text
from sampling._launch import cpu_threads
from sampling.report import images, plots
from sampling.report.cost import model_label
from sampling.report.crops import choose_crops, crop_zoom
from sampling.report.describe import describe_scene, zone_plate_material
from sampling.report.html import write_index
from sampling.report.images import Scale
from sampling.report.lod_sources import lod_source_pictures, lod_source_stats
from sampling.report.machine import machine_info
from sampling.report.pareto import cheapest_within, front_of_rows
from sampling.report.residency_study import STUDY_PLOT as RESIDENCY_PLOT
from sampling.report.residency_study import study_pictures as residency_pictures
from sampling.report.runner import Comparison
from sampling.report.stochastic import STUDY_PLOT, study_pictures

# "Within X % of the best error": the summary's cheapest good-enough filter.
GOOD_ENOUGH = 0.10
# Decades the |error| maps span below their top.
ERROR_DECADES = 4
SIGNED_PERCENTILE = 90
PLOTS = (
    ("time_vs_error.svg", "rmse", "against the box truth"),
    ("time_vs_error_gaussian.svg", "rmse_gaussian", "against the Gaussian truth (EWA's own weight)"),
)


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


def _decade_above(x: float) -> float:
    return 10.0 ** math.ceil(math.log10(max(x, 1e-12)))


def _two_digits(x: float) -> float:
    return float(f"{max(x, 1e-12):.2g}")


def display32(image: np.ndarray) -> np.ndarray:
    """:func:`metrics.display_range` in float32: what the pictures and the crop choice need, at half the cost."""
    return np.clip(np.asarray(image, np.float32), 0.0, 1.0)


@dataclass
class Shown:
    """One filter's image as the report shows it, and the statistics its maps' shared scales come from.

    Attributes:
        image: display range, float32 (H, W, 3).
        rgb8: the image in 8-bit sRGB (H, W, 3), as its PNG and crops show it.
        signed: filter − box truth, mean of R, G, B, display range, float32 (H, W).
        signed_p: the 90th percentile of |signed|.
        error_top: the 99.9th percentile of the |error| map.
    """

    image: np.ndarray
    rgb8: np.ndarray
    signed: np.ndarray
    signed_p: float
    error_top: float


def shown_of(r, truth_mean: np.ndarray) -> Shown:
    """``r``'s :class:`Shown` (``truth_mean``: the box truth's display-range channel mean, float32 (H, W))."""
    image = display32(r.image)
    signed = image[..., 0] + image[..., 1]  # the channels' mean, a third faster than .mean(axis=-1)
    signed += image[..., 2]
    signed /= 3.0
    signed -= truth_mean
    return Shown(image, images.to_srgb8(image), signed, float(np.percentile(np.abs(signed), SIGNED_PERCENTILE)),
                 float(np.percentile(np.asarray(r.error_map, np.float32), 99.9)))  # fmt: skip


def lod_range(runs) -> tuple[float, float]:
    """The 0.5th and 99.5th percentiles of every run's finite λ together (the λ maps' shared scale)."""
    lods = np.concatenate([r.lod[np.isfinite(r.lod)] for r in runs] + [np.zeros(1, np.float32)])
    lo, hi = np.percentile(lods, [0.5, 99.5])
    return float(lo), float(hi)


def map_scales(cmp: Comparison, shown: list[Shown], lods: tuple[float, float] | None = None) -> dict[str, Scale]:
    """The shared colour scales of every filter's maps (one scale per kind of map, stated on the page).

    ``lods``: :func:`lod_range` of the runs, when already known.
    """
    runs = cmp.runs
    top = _decade_above(max(s.error_top for s in shown))
    # Below the truth's own noise a difference means nothing: that is where the scale starts.
    hit = cmp.base.rays.prim_id >= 0
    stderr = cmp.truth.reference.stderr
    noise = float(np.median(stderr[hit] if hit.any() else stderr))
    lo = min(max(noise, top * 10.0**-ERROR_DECADES), top * 0.1)
    # The median filter's 90th percentile of |difference|: a higher one is set by the few pixels on
    # texture edges and leaves the broad bias (blur, darkening toward the horizon) too pale to see.
    half = _two_digits(float(np.median([s.signed_p for s in shown])))
    # the horizon's few pixels reach λ ~ 20; the 0.5..99.5 % range leaves the ground's levels readable
    lod_lo, lod_hi = lods or lod_range(runs)
    max_texels = max(int(r.texels.max()) for r in runs)
    return {
        "error": Scale("inferno", lo, top, True, "|filter − box truth|, mean of R, G, B (linear, display range)"),
        "signed": Scale("RdBu_r", -half, half, False, "filter − box truth, mean of R, G, B (red: brighter)"),
        "lod": Scale("viridis", lod_lo, max(lod_hi, lod_lo + 1.0), False, "λ, mip level of detail"),
        "texels": Scale("magma", 1.0, float(max(max_texels, 10)), True, "texels read per pixel"),
        "probes": Scale("cividis", 0.0, float(max(max(int(r.probes.max()) for r in runs), 1)), False, "probes/pixel"),
    }


def truth_details(cmp: Comparison) -> dict:
    """The truth's numbers for results.json: samples, time, rate, target, cache, early stops."""
    t, ref = cmp.truth, cmp.truth.reference
    hit = cmp.base.rays.prim_id >= 0
    out = {
        "pixel_filter": t.pixel_filter,
        "samples": t.samples,
        "samples_per_pixel": round(t.samples / ref.stderr.size, 1),
        "seconds": t.seconds,
        "samples_per_second": t.samples / t.seconds if t.seconds else None,
        "stderr_target": t.stderr_target,
        "stderr_max": float(ref.stderr.max()),
        "stderr_mean": float(ref.stderr.mean()),
        "stderr_median": float(np.median(ref.stderr[hit] if hit.any() else ref.stderr)),
        "pixels_at_strata_cap": t.capped,
        "early_share": t.early_share,
        "samples_cap": t.samples_cap,
        "cached": t.cached,
        "one_pass": t.one_pass,
    }
    g = cmp.truth_gaussian
    if g is not None:
        out["gaussian"] = {
            "stderr_max": float(g.reference.stderr.max()),
            "stderr_mean": float(g.reference.stderr.mean()),
            "early_share": g.early_share,
            "cached": g.cached,
        }
        if not t.one_pass:  # one pass: the box truth's samples are the Gaussian's too
            out["gaussian"].update(samples=g.samples, seconds=g.seconds, samples_cap=g.samples_cap)
        out["gaussian_stderr_max"] = out["gaussian"]["stderr_max"]
    return out


def skipped_with_truth(cmp: Comparison, truth: dict) -> dict[str, str]:
    """The scene's skipped work, plus the truth samples adaptive refinement saved against the cap."""
    notes = dict(cmp.skipped)
    for label, t in (("box", truth), ("Gaussian", truth.get("gaussian"))):
        if t and t.get("samples_cap"):
            saved = t["samples_cap"] - t["samples"]
            notes[f"truth samples ({label})"] = (
                f"{saved:,} of {t['samples_cap']:,} sub-samples not taken ({100.0 * saved / t['samples_cap']:.0f} %): "
                f"pixels stopped once their standard error met the target, {t['samples']:,} taken"
            )
    return notes


def command_line(cmp: Comparison) -> tuple[str, bool]:
    """The command that ran (``cmp.command``) or one rebuilt from the settings; True if rebuilt."""
    if cmp.command:
        return cmp.command, False
    from sampling.report.configs import available_configs

    s = cmp.settings
    names = [r.config.name for r in cmp.runs]
    filters = "all" if names == [c.name for c in available_configs()] else ",".join(names)
    parts = ["texsim", "compare", "--scene", cmp.scene_name, "--size", f"{s['width']}x{s['height']}"]
    parts += ["--filters", filters, "--repeats", str(s["repeats"]), "--device", cmp.device]
    parts += ["--truth-strata", str(s["truth_max_strata"])]
    if s.get("studies"):
        parts += ["--study", ",".join(s["studies"])]
    return " ".join(parts), True


def _summary_pick(rows: list[dict], key: str, time_key: str = "time_s") -> dict | None:
    i = cheapest_within(rows, key, GOOD_ENOUGH, time_key)
    if i is None:
        return None
    best = min((r for r in rows if r.get(key) is not None), key=lambda r: r[key])
    return {"name": rows[i]["name"], "best": best["name"], "tolerance": GOOD_ENOUGH}


def filter_maps(r, shown: Shown, scales: dict[str, Scale]) -> dict[str, images.Paletted]:
    """One filter's maps on the shared scales (paletted), by kind."""
    worked = r.texels > 0
    return {
        "error": images.colour_index(r.error_map, scales["error"]),
        "signed": images.colour_index(shown.signed, scales["signed"]),
        "lod": images.colour_index(r.lod, scales["lod"], mask=np.isfinite(r.lod)),
        "texels": images.colour_index(r.texels, scales["texels"], mask=worked),
        "probes": images.colour_index(r.probes, scales["probes"], mask=worked),
    }


def write_report(cmp: Comparison, out_dir: str) -> dict:
    """Write the report into ``out_dir`` (created if needed); return the results.json content."""
    img_dir = os.path.join(out_dir, "images")
    os.makedirs(img_dir, exist_ok=True)
    jobs: list[tuple[str, np.ndarray | images.Paletted]] = []

    def put(name: str, picture: np.ndarray | images.Paletted) -> str:
        jobs.append((os.path.join(img_dir, f"{name}.png"), picture))
        return f"images/{name}.png"

    rows = [r.numbers for r in cmp.runs]
    time_kind = cmp.settings["timing"]["time_kind"]
    rank = cmp.settings["timing"].get("rank_key", "time_s")
    fronts = {key: front_of_rows(rows, key, rank) for key in ("rmse", "rmse_gaussian")}

    # (file, its SVG, caption) per plot: drawn in milliseconds, shown inline and written beside the page
    drawn = [(name, plots.time_error_plot(os.path.join(out_dir, name), rows, key, fronts[key], time_kind, rank), title)
             for name, key, title in PLOTS if any(r.get(key) is not None for r in rows)]  # fmt: skip
    if any(r.get("dram_bytes_per_pixel") for r in rows):
        model = model_label(cmp.settings["cache_model"])
        drawn.append(("traffic_vs_error.svg", plots.traffic_error_plot(os.path.join(out_dir, "traffic_vs_error.svg"),
                      rows, model), f"memory traffic against the box truth ({model})"))  # fmt: skip

    truth = cmp.truth.reference
    truth8 = images.to_srgb8(truth.image)
    truth_mean = display32(truth.image).mean(axis=-1)

    def png(name: str, picture: np.ndarray | images.Paletted) -> str:
        # not file by file atomically: the folder is a staging folder, put in place whole or removed
        images.write_png(os.path.join(img_dir, f"{name}.png"), picture, atomic=False)
        return f"images/{name}.png"

    def first_pass(r) -> tuple[Shown, str]:
        # what the shared scales and the crops need, and the image's own PNG meanwhile
        shown = shown_of(r, truth_mean)
        return shown, png(r.config.name, shown.rgb8)

    def maps_pass(r, shown: Shown) -> dict[str, str]:
        return {kind: png(f"{r.config.name}_{kind}", m) for kind, m in filter_maps(r, shown, scales).items()}

    def crops_pass(r, shown: Shown) -> list[str]:
        return [png(f"{r.config.name}_crop{k}", images.zoom(shown.rgb8, c.box, crop_scale))
                for k, c in enumerate(crops)]  # fmt: skip

    # One pool for all the pixel work (NumPy's array operations and zlib release the GIL), kept
    # busy: each filter's first pass; once the scales are known its maps, while the crops are
    # chosen; then its crops.
    pool = ThreadPoolExecutor(max_workers=cpu_threads(), thread_name_prefix="texsim-report")
    try:
        firsts = [pool.submit(first_pass, r) for r in cmp.runs]
        lods = pool.submit(lod_range, cmp.runs)
        pictures: dict = {"truth": put("truth", truth8)}
        stderr_top = _decade_above(float(np.percentile(truth.stderr, 99.9)))
        stderr_scale = Scale("viridis", stderr_top * 1e-3, stderr_top, True, "standard error of the truth (linear)")
        pictures["truth_stderr"] = put("truth_stderr", images.colour_index(truth.stderr, stderr_scale))
        samples_map = cmp.truth.samples_map
        if samples_map is not None:
            samples_scale = Scale("magma", 1.0, float(max(int(np.max(samples_map)), 10)), True, "sub-samples/pixel")
            pictures["truth_samples"] = put("truth_samples", images.colour_index(samples_map, samples_scale))
        if cmp.truth_gaussian is not None:
            pictures["truth_gaussian"] = put("truth_gaussian", images.to_srgb8(cmp.truth_gaussian.reference.image))
        written = [pool.submit(images.write_png, path, picture, False) for path, picture in jobs]
        jobs.clear()

        shown = [f.result()[0] for f in firsts]
        scene = cmp.base.scene
        zone = zone_plate_material(scene)
        zone_id = scene.material_names.index(zone) if zone is not None else None
        chosen = pool.submit(choose_crops, [s.image for s in shown], cmp.base.rays.material_id, zone_id,
                             material_names=scene.material_names)  # fmt: skip
        scales = map_scales(cmp, shown, lods.result())
        maps = [pool.submit(maps_pass, r, s) for r, s in zip(cmp.runs, shown, strict=True)]
        crops = chosen.result()
        crop_scale = crop_zoom(crops[0].x1 - crops[0].x0) if crops else 1
        zoomed = [pool.submit(crops_pass, r, s) for r, s in zip(cmp.runs, shown, strict=True)]

        scales["stderr"] = stderr_scale
        if samples_map is not None:
            scales["samples"] = samples_scale
        pictures["scales"] = scales
        pictures["truth_outlined"] = put("truth_crops_outlined", images.outline(truth8, [c.box for c in crops]))
        pictures["truth_crops"] = [
            put(f"truth_crop{k}", images.zoom(truth8, c.box, crop_scale)) for k, c in enumerate(crops)
        ]
        pictures["lod_sources"] = lod_source_pictures(cmp, put)
        pictures["stochastic"] = study_pictures(cmp.stochastic, put, os.path.join(img_dir, STUDY_PLOT))
        pictures["residency"] = residency_pictures(cmp.residency, put, os.path.join(img_dir, RESIDENCY_PLOT))
        written += [pool.submit(images.write_png, path, picture, False) for path, picture in jobs]
        for f in written:
            f.result()
        for r, first, m, z in zip(cmp.runs, firsts, maps, zoomed, strict=True):
            pictures[r.config.name] = {"image": first.result()[1], **m.result(), "crops": z.result()}
    finally:
        pool.shutdown(cancel_futures=True)
    pictures["plots"] = drawn
    truth_info = truth_details(cmp)
    command, rebuilt = command_line(cmp)
    report = {
        "schema": "texsim-compare/1",
        "scene": cmp.scene_name,
        "device": cmp.device,
        "versions": cmp.versions,
        "machine": machine_info(cmp.device, cmp.versions),
        "command": command,
        "command_rebuilt": rebuilt,
        "settings": cmp.settings,
        "scene_description": describe_scene(scene),
        "truth": truth_info,
        "warnings": cmp.warnings,
        "skipped": skipped_with_truth(cmp, truth_info),
        "crops": [
            {"label": c.label, "x0": c.x0, "y0": c.y0, "x1": c.x1, "y1": c.y1, "zoom": crop_scale} for c in crops
        ],
        "error_scales": {
            k: {"vmin": s.vmin, "vmax": s.vmax, "log": s.log, "label": s.label} for k, s in scales.items()
        },
        "pareto_front": [rows[i]["name"] for i in fronts["rmse"]],
        "pareto_front_gaussian": [rows[i]["name"] for i in fronts["rmse_gaussian"]],
        "good_enough": {"box": _summary_pick(rows, "rmse", rank),
                        "gaussian": _summary_pick(rows, "rmse_gaussian", rank)},  # fmt: skip
        "results": rows,
        "lod_sources": lod_source_stats(cmp),
        "stochastic": {k: v for k, v in cmp.stochastic.items() if k != "images"},
        "residency": {k: v for k, v in cmp.residency.items() if k != "feedback"},
    }
    report = _json_safe(report)
    atomic_write_text(os.path.join(out_dir, "results.json"), json.dumps(report, indent=2))
    pictures["crop_list"] = crops
    pictures["crop_scale"] = crop_scale
    write_index(os.path.join(out_dir, "index.html"), report, pictures)
    return report
