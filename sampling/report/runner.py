"""Run a filter comparison: render the scene with every configuration, time it, measure its error."""

from __future__ import annotations

import platform
import statistics
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sampling.report import metrics
from sampling.report.configs import FilterConfig
from sampling.report.truth import SceneTruth, TruthSettings, scene_truths


@dataclass
class ConfigRun:
    """One configuration's render and its numbers.

    Attributes:
        config: the configuration.
        image: linear RGB (H, W, 3).
        lod, texels, probes: per-pixel maps (H, W) from the render.
        numbers: the results.json entry (name, time_s, compile_s, texels_per_pixel, rmse, ...).
        error_map: |image − truth| averaged over channels (H, W).
    """

    config: FilterConfig
    image: np.ndarray
    lod: np.ndarray
    texels: np.ndarray
    probes: np.ndarray
    numbers: dict[str, Any]
    error_map: np.ndarray


@dataclass
class Comparison:
    """Everything a report shows."""

    scene_name: str
    settings: dict[str, Any]
    truth: SceneTruth
    truth_gaussian: SceneTruth | None
    runs: list[ConfigRun]
    skipped: dict[str, str]
    versions: dict[str, str]
    device: str
    base: Any = field(repr=False, default=None)


def _texture_time(result) -> float:
    """Seconds the render spent in texture work: the shaders of materials and background."""
    return sum(v for k, v in result.timings.items() if k.startswith("shade:"))


def time_config(scene, config: FilterConfig, size, repeats: int, device) -> tuple[Any, float, float]:
    """(render, median texture seconds, compile-and-first-touch seconds) for one configuration."""
    from sampling.scene import render

    first = render(scene, filter=config.sampler, size=size, device=device, **_cube_kwargs(config))
    times = []
    last = first
    for _ in range(repeats):
        last = render(scene, filter=config.sampler, size=size, device=device, **_cube_kwargs(config))
        times.append(_texture_time(last))
    median = statistics.median(times)
    return last, median, max(0.0, _texture_time(first) - median)


def _cube_kwargs(config: FilterConfig) -> dict:
    import inspect

    from sampling.scene import render

    return {"seamless": config.seamless} if "seamless" in inspect.signature(render).parameters else {}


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
        from sampling.envshaders import lighting_for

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

    import sampling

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
    repeats: int = 3,
    device: str = "cpu",
    truth_max_strata: int = 96,
    progress: Callable[[str], None] | None = None,
) -> Comparison:
    """Render ``scene_ref`` with every configuration and measure time and error against the truth.

    Args:
        scene_ref: a ``Scene``, an embedded scene name or a scene file.
        configs: the configurations, in report order.
        size: (width, height) of the images; the scene camera's resolution by default.
        repeats: timed renders per configuration (median reported) after one warm-up render.
        device: Warp device.
        truth_max_strata: cap of the truth's strata per axis.
        progress: called with a short label before each step.
    """
    from sampling.scene import render
    from sampling.scene.render import resolve_scene

    say = progress or (lambda _label: None)
    scene = resolve_scene(scene_ref)
    if size is not None:
        scene = scene.with_resolution(*size)
    say("geometry")
    base = render(scene, filter="bilinear", device=device)
    say("ground truth")
    truth, truth_g = scene_truths(base, TruthSettings(max_strata=truth_max_strata), device=device)
    truth_s = truth.seconds
    mask = np.ones(base.rays.prim_id.shape, bool)
    runs = []
    for config in configs:
        say(config.name)
        result, t_med, t_compile = time_config(scene, config, None, repeats, device)
        image = result.image.astype(np.float64)
        shown = metrics.display_range(image)
        tv = metrics.display_range(truth.reference.image)
        flip_mean, _ = metrics.flip(shown, tv)
        worked = result.texels > 0
        numbers = {
            "name": config.name,
            "family": config.family,
            "description": config.description,
            "sampler": {
                k: (v if isinstance(v, (int, float, str, bool)) else str(v)) for k, v in config.sampler.items()
            },
            "seamless": config.seamless,
            "time_s": t_med,
            "compile_s": t_compile,
            "texels_per_pixel": float(result.texels[worked].mean()) if worked.any() else 0.0,
            "probes_per_pixel": float(result.probes[worked].mean()) if worked.any() else 0.0,
            "rmse": metrics.rmse(shown, tv, mask),
            "psnr": metrics.psnr(shown, tv, mask),
            "ssim": metrics.ssim(shown, tv),
            "flip": flip_mean,
            "rmse_gaussian": metrics.rmse(shown, metrics.display_range(truth_g.reference.image), mask),
        }
        runs.append(
            ConfigRun(
                config, image, result.lod, result.texels, result.probes, numbers, np.abs(shown - tv).mean(axis=-1)
            )
        )
    compare_with_spec(runs)
    settings = {
        "width": int(base.image.shape[1]),
        "height": int(base.image.shape[0]),
        "repeats": repeats,
        "truth_seconds": truth_s,
        "truth_max_strata": truth_max_strata,
    }
    return Comparison(scene.name, settings, truth, truth_g, runs, skipped_work(base), versions(), device, base)
