"""Run a filter comparison: render the scene with every configuration, time it, measure its error.

Stages: the geometry (one base render per LOD source, whose lookups are recorded), the ground
truth, one image per configuration (its warm-up: kernels compile here; SSIM and FLIP are scored on worker processes
meanwhile), then the timing rounds, which replay the recorded lookups with every configuration in
turn, alone on the machine.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import sampling
from sampling._console import collect_warnings
from sampling._launch import cpu_threads
from sampling._warp import cached_modules, wants_cuda
from sampling.cost import CacheModel
from sampling.report import metrics
from sampling.report import truth_cache as truth_cache_module
from sampling.report.configs import FilterConfig, studies_of
from sampling.report.cost import DEFAULT_MODEL, DEFAULT_ORDER, TrafficJob, frames_traffic
from sampling.report.lod_sources import lod_maps
from sampling.report.progress import WorkProgress
from sampling.report.ranking import RANK_WHAT, kind_times, lookup_kinds
from sampling.report.replay import LookupBatch, record_lookups, replay_frame, with_materials
from sampling.report.replay_timing import time_replays
from sampling.report.residency_study import residency_study, residency_study_cost
from sampling.report.stochastic import stochastic_study, study_cost
from sampling.report.truth import SceneTruth, TruthSettings, load_truth_kernels_soon, scene_truths
from sampling.report.workers import KernelWarmer, compile_up_front, scene_pickle

DEFAULT_REPEATS = 3
"""Timed replays per configuration (docs/performance.md: why three)."""
OVERHEAD_LOOKUPS = 16
"""Lookups per material in the tiny batch that measures a replay's fixed per-call cost."""
SCORE_WORKERS_MIN_PIXELS = 40_000
"""From this many pixels on, SSIM and FLIP run on worker processes beside the renders."""
# Estimates for the progress bar, seconds, measured on the 2-core development machine; each is
# replaced by what the run itself measures as soon as it has measured it.
_GEOMETRY_S_PER_PIXEL = 2e-6
_RENDER_S_PER_PIXEL = 4e-7
_SCORE_S_PER_PIXEL = 2e-6
_TRAFFIC_S_PER_PIXEL = 1e-6  # a configuration's traces and cache simulation on two cores (bench/cache_stage.py)
_TRUTH_S_PER_PIXEL = 1.0e-4  # an uncached truth of the default scene at 640x400 in about 25 s
_TRUTH_CACHED_S = 0.1
# With an empty Warp kernel cache the kernels compile on first use (about 45 s of one core for the
# default scene and every filter): a third in the first render, the rest about a second per
# filter, which a second process (KernelWarmer) shares from the other end of the list.
_COLD_CACHE_MODULES = 30
_COLD_GEOMETRY_S = 20.0
_COLD_CONFIG_S = 1.2


@dataclass
class ConfigRun:
    """One configuration's render and its numbers.

    Attributes:
        config: the configuration.
        image: linear RGB (H, W, 3).
        lod, texels, probes: per-pixel maps (H, W) from the render.
        numbers: the results.json entry (name, time_s, time_s_q1, ..., texels_per_pixel, rmse, ...).
        error_map: |image − truth| averaged over channels (H, W), display range.
        flip_map: the per-pixel FLIP error against the box truth (H, W).
    """

    config: FilterConfig
    image: np.ndarray
    lod: np.ndarray
    texels: np.ndarray
    probes: np.ndarray
    numbers: dict[str, Any]
    error_map: np.ndarray
    flip_map: np.ndarray | None = None


@dataclass
class Comparison:
    """Everything a report shows.

    Attributes:
        warnings: every distinct warning raised during the run, one line each, in order.
        command: the command line that ran it ("" when called as a library).
        lod_by_source: λ of the base render (H, W) per LOD source the configurations use, and
            ``exact`` always (the reference of the λ-difference maps).
        residency: the residency study's rows and feedback maps (``--study residency``; else empty).
    """

    scene_name: str
    settings: dict[str, Any]
    truth: SceneTruth
    truth_gaussian: SceneTruth | None
    runs: list[ConfigRun]
    skipped: dict[str, str]
    versions: dict[str, str]
    device: str
    base: Any = field(repr=False, default=None)
    warnings: list[str] = field(default_factory=list)
    command: str = ""
    lod_by_source: dict[str, np.ndarray] = field(repr=False, default_factory=dict)
    stochastic: dict[str, Any] = field(repr=False, default_factory=dict)
    residency: dict[str, Any] = field(repr=False, default_factory=dict)


def skipped_work(base) -> dict[str, str]:
    """What the scene did not need, from the base render: levels never read, maps never built."""
    from sampling.scene.materials import Textured

    notes: dict[str, str] = {}
    idle = base.texels == 0
    notes["pixels with no texture work"] = f"{int(idle.sum())} of {idle.size} read no texels (no filtered lookup)"
    for name, m in base.scene.materials.items():
        if name not in base.shaded:
            notes[f"material {name}"] = "not on screen: no lookups, nothing built"
        elif isinstance(m, Textured):
            notes[f"mip levels of {name}"] = _levels_note(m.texture.mipmaps())
    env = base.scene.environment
    if env is None:
        notes["environment"] = "none in this scene: no cube map and no irradiance map were built"
    else:
        from sampling.scene.environment_shading import lighting_for

        light = lighting_for(env)
        if light._environment is None:  # noqa: SLF001 - the sky is made on first use
            notes["environment cube map"] = "not built: no pixel looked it up"
        else:
            chain = light.environment.chains()[0]
            notes["environment cube map"] = f"6 x {light.environment.size}²; per face {_levels_note(chain)}"
        notes["irradiance map"] = (
            f"built ({light.irradiance_method}, 6 x {light.irradiance_size}²): diffuse pixels are on screen"
            if light.irradiance_built
            else "not built: no diffuse pixel on screen"
        )
    return notes


def _levels_note(chain) -> str:
    unread = f"; levels {chain.built}..{chain.num_levels - 1} were never read" if chain.built < chain.num_levels else ""
    return f"{chain.built} of {chain.num_levels} mip levels built{unread}"


def compare_with_spec(runs: list[ConfigRun]) -> None:
    """Give each profile run its RMSE against the exact (``spec``) run of the same filter fields."""
    for r in runs:
        if "profile" not in r.config.sampler:
            continue
        spec_fields = {k: v for k, v in r.config.sampler.items() if k != "profile"}
        spec = next(
            (s for s in runs if s.config.sampler == spec_fields and s.config.seamless == r.config.seamless), None
        )
        if spec is not None:
            r.numbers["spec_name"] = spec.config.name
            r.numbers["rmse_vs_spec"] = metrics.rmse(metrics.display_range(r.image), metrics.display_range(spec.image))
            r.numbers["texels_saved_vs_spec"] = spec.numbers["texels_per_pixel"] - r.numbers["texels_per_pixel"]


def versions() -> dict[str, str]:
    """Versions of texsim and what it runs on, for the report."""
    import warp as wp

    return {
        "texsim": sampling.__version__,
        "warp": wp.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def run_comparison(
    scene_ref,
    configs: list[FilterConfig],
    *,
    size: tuple[int, int] | None = None,
    repeats: int = DEFAULT_REPEATS,
    device: str = "cpu",
    truth_max_strata: int = TruthSettings.max_strata,
    truth_cache: bool = True,
    progress: WorkProgress | None = None,
    on_warning: Callable[[str], None] | None = None,
    command: str = "",
    clock: Callable[[], float] = time.perf_counter,
    cache_model: CacheModel = DEFAULT_MODEL,
    studies: Sequence[str] | None = None,
) -> Comparison:
    """Render ``scene_ref`` with every configuration and measure time and error against the truth.

    Args:
        scene_ref: a ``Scene``, an embedded scene name or a scene file.
        configs: the configurations, in report order.
        size: (width, height) of the images; the scene camera's resolution by default.
        repeats: timed replays of the scene's lookups per configuration, interleaved round-robin
            across configurations, after each configuration's first replay (its image, untimed).
        device: Warp device.
        truth_max_strata: cap of the truth's strata per axis over a pixel's square.
        truth_cache: read and write the on-disk truth cache (False: compute it, store nothing).
        progress: stages are planned on it, with estimated seconds, and reported as they run.
        on_warning: called once with each distinct warning's one-line text (None: Python's display).
        command: the command line, kept in the result for the report.
        clock: the wall clock, seconds (injected by tests); CPU time is read as well (``time_s``).
        cache_model: the texture-cache model of each filter's memory traffic (docs/cost.md).
        studies: the studies asked for (``configs.studies()`` names; ``settings.studies``); the spp
            sweep of the stochastic filters runs only under ``stochastic``. None: the studies the
            configurations amount to (:func:`~sampling.report.configs.studies_of`).
    """
    studies = studies_of(configs) if studies is None else tuple(studies)
    with collect_warnings(on_warning) as caught:
        cmp = _run(scene_ref, configs, size, repeats, device, truth_max_strata, truth_cache, progress or WorkProgress(),
                   clock, cache_model, "stochastic" in studies, "perceptual" in studies,
                   "residency" in studies)  # fmt: skip
    cmp.settings["studies"] = list(studies)
    cmp.warnings = list(caught)
    cmp.command = command
    return cmp


def _run(
    scene_ref, configs, size, repeats, device, truth_max_strata, truth_cache, work: WorkProgress, clock, cache_model,
    spp_study: bool, perceptual: bool, budget_study: bool = False,
) -> Comparison:
    from sampling.scene import render
    from sampling.scene.render import resolve_scene

    scene = resolve_scene(scene_ref)
    for caveat in scene.caveats:  # what the scene's files hold that texsim does not model: the report's caveats
        warnings.warn(caveat, UserWarning, stacklevel=2)
    if size is not None:
        scene = scene.with_resolution(*size)
    pixels = scene.camera.resolution[0] * scene.camera.resolution[1]
    pooled = perceptual and pixels >= SCORE_WORKERS_MIN_PIXELS and cpu_threads() > 1
    modules_before = cached_modules()
    cold = modules_before < _COLD_CACHE_MODULES
    # Kernels compile on one core: with a cold cache a second process compiles from the other end.
    # The scene is pickled before any render touches it; whether the cache is cold is known for
    # sure only once the geometry's own kernels have compiled or loaded.
    pickled = scene_pickle(scene) if cpu_threads() > 1 and len(configs) > 2 else None
    sources = len({"exact", *(c.derivatives for c in configs)})
    work.plan("geometry", 0.3 + sources * _GEOMETRY_S_PER_PIXEL * pixels + (_COLD_GEOMETRY_S if cold else 0.0))
    settings = TruthSettings(max_strata=truth_max_strata)
    hit = truth_cache and truth_cache_module.is_cached(scene, dataclasses.asdict(settings))
    work.plan("compile", _COLD_CONFIG_S * len(configs) / 2 if cold and pickled is not None else 0.0)
    work.plan("ground truth", _TRUTH_CACHED_S if hit else _TRUTH_S_PER_PIXEL * pixels)
    per_render = _RENDER_S_PER_PIXEL * pixels + (_SCORE_S_PER_PIXEL * pixels if perceptual and not pooled else 0.0)
    per_render += _COLD_CONFIG_S if cold else 0.0
    for config in configs:
        work.plan(f"render {config.name}", per_render)
    work.plan("scores", _SCORE_S_PER_PIXEL * pixels * len(configs) / 2 if pooled else 0.0)
    work.plan("stochastic", study_cost(configs, pixels) if spp_study else 0.0)
    work.plan("residency", residency_study_cost(pixels) if budget_study else 0.0)
    work.plan("memory traffic", _TRAFFIC_S_PER_PIXEL * pixels * len(configs))
    work.plan("timing", 0.0)
    with metrics.ScoreWorkers(2 if pooled else 0) as scorer:
        work.start("geometry")
        # The geometry's kernels compile on one core: the truth's on the other meanwhile.
        packed = load_truth_kernels_soon(scene, device) if cold and not hit else None
        base = render(scene, filter="bilinear", device=device)
        bases = {"exact": base}
        for src in dict.fromkeys(c.derivatives for c in configs):
            if src not in bases:  # the same rays, another source of derivatives: its own lookups
                bases[src] = render(scene, filter="bilinear", derivatives=src, device=device)
        batches = {src: record_lookups(b, device=device) for src, b in bases.items()}
        tiny = {src: record_lookups(b, device=device, limit=OVERHEAD_LOOKUPS) for src, b in bases.items()}
        encoded = {}  # the scene with its textures in a block format, once per format
        for c in configs:  # the same lookups over block-compressed textures, for the configurations that ask
            if c.lookups_key not in batches:
                if c.texel_format not in encoded:
                    encoded[c.texel_format] = base.scene.with_texel_format(c.texel_format)
                batches[c.lookups_key] = with_materials(batches[c.derivatives], encoded[c.texel_format])
                tiny[c.lookups_key] = with_materials(tiny[c.derivatives], encoded[c.texel_format])
        # Started before the truth: while this process compiles and runs the truth's kernel, the
        # filters' kernels compile on the other core (the geometry's are in the cache by now).
        # A stale cache (texsim's kernels changed since they were cached) compiled the geometry's.
        cold = cold or cached_modules() > modules_before
        warmer = KernelWarmer(pickled, configs, device) if cold and pickled is not None else None
        try:
            compile_stage_s = compile_up_front(warmer, configs, tiny, work) if warmer is not None else 0.0
            work.start("ground truth")
            t0 = time.perf_counter()
            truth, truth_g = scene_truths(base, settings, device=device, cache=truth_cache, progress=work.fraction,
                                          packed=packed)  # fmt: skip
            truth_s = time.perf_counter() - t0
            work.finish()
            runs = _render_configs(configs, batches, (truth, truth_g), scorer if perceptual else None, work, clock)
            work.plan("timing", repeats * sum(_replay_estimate(r, batches["exact"]) for r in runs))
            work.start("stochastic")
            study = (stochastic_study(configs, runs, batches["exact"], (truth, truth_g), fraction=work.fraction)
                     if spp_study else {})  # fmt: skip
            work.start("residency")
            budgets = (residency_study(batches["exact"], truth.reference.image, device=device, fraction=work.fraction)
                       if budget_study else {})  # fmt: skip
            work.start("scores")
            for r in runs if perceptual else ():
                ssim, flip_mean, r.flip_map = scorer.result(r.config.name)
                r.numbers["ssim"], r.numbers["flip"] = ssim, flip_mean
                work.fraction(scorer.done())
            work.start("memory traffic")
            traffic = frames_traffic([TrafficJob(batches[r.config.lookups_key], r.config.sampler, r.config.seamless,
                                                 (r.lod, r.texels)) for r in runs], base.image.shape[:2], cache_model,
                                     progress=work.fraction)  # fmt: skip
            for r, numbers in zip(runs, traffic, strict=True):
                r.numbers.update(numbers)
        finally:
            # Until here the worker compiles the texel traces' kernels too; the timing wants both cores.
            if warmer is not None:  # interrupted or failed: no waiting for its kernel to finish compiling
                warmer.stop(5.0 if sys.exc_info()[0] is None else 0.0)
    work.start("timing")
    # A CUDA lookup's work is not this process's CPU time: on a GPU both clocks are the wall clock.
    on_gpu = wants_cuda(device)
    cpu_clock = clock if on_gpu else time.process_time
    floor: dict[str, float] = {}  # the replay with a kernel that only reads its inputs: the time axis's floor
    timing = time_replays(configs, batches, tiny, repeats, clock, work, cpu_clock=cpu_clock, floor_out=floor)
    work.finish()
    load = _check_load()
    kinds = lookup_kinds(batches["exact"])
    for r, numbers in zip(runs, timing, strict=True):
        first_s = r.numbers.pop("_first_replay_s")
        numbers.update(kind_times(numbers.pop("_rounds_by_material", {}), kinds))
        r.numbers.update(numbers)
        r.numbers["compile_s"] = max(0.0, first_s - numbers["wall_s"])
    rank_key = "time_s_textured" if all("time_s_textured" in r.numbers for r in runs) else "time_s"
    compiled = {"modules": max(0, cached_modules() - modules_before), "compile_stage_s": compile_stage_s,
                "processes": 2 if warmer is not None else 1,
                "renders_s": sum(r.numbers["compile_s"] for r in runs)}  # fmt: skip
    compiled["seconds"] = compiled["compile_stage_s"] + compiled["renders_s"]
    compare_with_spec(runs)
    lookups = sum(b.lookups for b in batches["exact"])
    settings = {
        "width": int(base.image.shape[1]),
        "height": int(base.image.shape[0]),
        "repeats": repeats,
        "truth_seconds": truth_s,
        "compile_s": compiled["seconds"],
        "compile": {**compiled, "what": "modules: new entries in Warp's kernel cache over the run (both "
                    "processes); compile_stage_s: the filters' kernels compiled up front, this process from the "
                    "first configuration and a worker from the last; renders_s: what each configuration's first "
                    "replay took over its timed median (kernels loaded or compiled there)"},
        "truth_max_strata": truth_max_strata,
        "timing": {
            "what": "the scene's recorded texture lookups replayed, one batch per material, per configuration",
            "lookups": lookups,
            "lookups_by_material": {b.name: b.lookups for b in batches["exact"]},
            "floor_s": floor.get("floor_s"),
            "floor_s_q1": floor.get("floor_s_q1"),
            "floor_s_q3": floor.get("floor_s_q3"),
            "overhead_lookups_per_material": OVERHEAD_LOOKUPS,
            "order": "round-robin: every configuration once per round, after its untimed first replay (the image)",
            "clock": "time_s and wall_s: the wall clock (time.perf_counter), on a CUDA device"
            if on_gpu
            else "time_s: this process's CPU time over all threads (time.process_time), which competing "
            "processes do not lengthen; wall_s: the wall clock (time.perf_counter)",
            "time_kind": "wall-clock time" if on_gpu else "CPU time (all threads)",
            "threads": cpu_threads(),
            "ns_per_pixel": "(time_s - overhead_s) / lookups, in ns of CPU time",
            "load_average": load,
            "lookup_kinds": kinds,
            "rank_key": rank_key,
            "rank_what": RANK_WHAT[rank_key],
        },
        "cache_model": {
            **cache_model.as_dict(), "order": DEFAULT_ORDER, "caches": 1,
            "what": "every texture lookup's texel trace (textured, mirror, background and irradiance lookups) "
            "through an LRU set-associative cache, each texture or cube map through its own (docs/cost.md); "
            "where some lookups have no trace the figures are null, traffic_untraced names them and "
            "traffic_traced holds what the traced ones cost",
            "texture_compression": _compression(batches.values()),
        },
    }
    lod_what, lods = lod_maps(runs, bases)
    settings["lod_sources"] = {"sources": list(bases), "lambda": lod_what}
    return Comparison(scene.name, settings, truth, truth_g, runs, skipped_work(base), versions(), device, base,
                      lod_by_source=lods, stochastic=study, residency=budgets)  # fmt: skip


def _check_load() -> float | None:
    """The 1-minute load average after the timing; a warning when other processes competed for the cores."""
    try:
        load = os.getloadavg()[0]
    except OSError:  # pragma: no cover - not Unix
        return None
    cores = os.cpu_count() or 1
    if load > 1.5 * cores:
        warnings.warn(
            f"the timing ran with a load average of {load:.1f} on {cores} cores ({cpu_threads()} threads used): "
            "other processes competed for the CPU, so the wall-clock times (wall_s) are noisier than usual; "
            "time_s is CPU time, which they do not lengthen",
            RuntimeWarning,
            stacklevel=2,
        )
    return round(load, 2)


def _render_configs(configs, batches, truths, scorer, work: WorkProgress, clock) -> list[ConfigRun]:
    """Each configuration's image: its first replay of the recorded lookups, scored against the truths.

    ``batches`` maps each LOD source to its recorded lookups; a configuration replays its own source's.

    That replay is also the configuration's warm-up: it compiles (or loads from Warp's cache) every
    kernel the configuration uses; its time over the timed replays' median is ``compile_s``.
    """
    tv = metrics.display_range(truths[0].reference.image)
    tg = metrics.display_range(truths[1].reference.image)
    runs = []
    for k, config in enumerate(configs):
        work.start(f"render {config.name}")
        t0 = clock()
        frame = replay_frame(batches[config.lookups_key], config.sampler, config.seamless)
        first_s = clock() - t0
        image = frame.image.astype(np.float64)
        shown = metrics.display_range(image)
        if scorer is not None:  # SSIM and FLIP: the perceptual study
            scorer.submit(config.name, shown, tv)
        worked = frame.texels > 0
        numbers = {
            "name": config.name,
            "family": config.family,
            "description": config.description,
            "sampler": {
                k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in config.sampler.items()
            },
            "seamless": config.seamless,
            "derivatives": config.derivatives,
            "texel_format": config.texel_format,
            "texels_per_pixel": float(frame.texels[worked].mean()) if worked.any() else 0.0,
            "probes_per_pixel": float(frame.probes[worked].mean()) if worked.any() else 0.0,
            "rmse": metrics.rmse(shown, tv),
            "psnr": metrics.psnr(shown, tv),
            "rmse_gaussian": metrics.rmse(shown, tg),
            "_first_replay_s": first_s,
        }
        error_map = np.abs(shown - tv).mean(axis=-1)
        runs.append(ConfigRun(config, image, frame.lod, frame.texels, frame.probes, numbers, error_map))
        elapsed = work.finish()
        done = [work.finished(f"render {c.name}") for c in configs[: k + 1]]
        for c in configs[k + 1 :]:  # the renders still to come cost what these did, on average
            work.plan(f"render {c.name}", sum(done) / len(done) if done else elapsed)
    return runs


def _compression(batch_groups) -> dict[str, dict[str, Any]]:
    """Per textured material read through a block format, its texture's compression error (level 0).

    ``batch_groups``: the recorded lookups' batch lists (the scene's, and each block format a
    configuration stores the textures in).
    """
    out = {}
    for batches in batch_groups:
        for batch in batches:
            texture = getattr(batch.request.material, "texture", None)
            if batch.name not in out and getattr(texture, "texel_format", "rgba32f") != "rgba32f":
                err = texture.compression_error()
                out[batch.name] = {"texel_format": texture.texel_format, "rmse": err.rmse, "max_error": err.max_error,
                                   "psnr_db": err.psnr_db}  # fmt: skip
    return out


def _replay_estimate(run: ConfigRun, batches: list[LookupBatch]) -> float:
    """Seconds one replay of ``run``'s configuration should take (for the progress bar only)."""
    lookups = sum(b.lookups for b in batches)
    ns = 60.0 + 5.0 * run.numbers["texels_per_pixel"]
    return 0.003 + lookups * ns * 1e-9 * (3.0 if run.config.family == "ewa" else 1.0)
