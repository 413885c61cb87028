"""The ground truth of a scene: every pixel's integral over its pixel filter, supersampled.

:func:`scene_truths` is what reports use: one fused Warp kernel (``sampling.kernels.truth``) traces,
shades and accumulates every sub-sample of a pixel on the device, for the box and the Gaussian
pixel filter at once, refining each pixel until its standard error reaches a target or its strata
reach the cap, and the result is cached on disk (``sampling.report.truth_cache``). Each sample is the
exact camera ray, level 0 of the texture reconstructed bilinearly, the environment's level 0 for
mirrors and the background, the irradiance map for diffuse surfaces: nothing a judged filter uses.

:func:`integrated_truth` is the slow independent path: the renderer's own shaders on rays cast
through sub-pixel points, integrated by ``sampling.reference.integrate`` (NumPy strata, replicates).
The tests check that the two agree within their standard errors; scenes with shaders the fused
kernel does not know (a registered custom shader) use it too.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass

import numpy as np

from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import cpu_threads, ensure_loaded, parallel_launch
from sampling.reference import Reference, integrate

# Level 0, bilinear: the reconstruction the truth integrates (no mip level, no anisotropy).
TRUTH_FILTER = {"min_filter": "linear", "mag_filter": "linear"}
DISPLAY_STEP = 1.0 / 255.0
GAUSSIAN_ROUNDS = 7
"""Most resamplings of a 3x3 neighbourhood for a Gaussian that misses its target (each doubles n)."""


@dataclass(frozen=True)
class TruthSettings:
    """How the fused truth samples (every field is part of the cache key).

    Attributes:
        min_strata: strata per axis over a pixel's square at the first round (>= 4).
        samples_per_texel: at least this many first-round strata per level-0 texel of the pixel's
            footprint along each screen axis (from the base render's derivatives).
        max_strata: cap of strata per axis over a pixel's square (the Gaussian uses its neighbours' too).
        stderr_target: a pixel stops refining once the standard error of both truths, on
            display-range values, is at most this (default: a quarter of an 8-bit step).
        seed: RNG seed of the jitter.
    """

    min_strata: int = 8
    samples_per_texel: float = 0.0
    max_strata: int = 64
    stderr_target: float = DISPLAY_STEP / 4.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.min_strata, int) and 4 <= self.min_strata <= self.max_strata):
            raise ValueError(f"min_strata: expected an integer in [4, max_strata], got {self.min_strata!r}")
        if not (isinstance(self.max_strata, int) and self.max_strata >= 4):
            raise ValueError(f"max_strata: expected an integer >= 4, got {self.max_strata!r}")
        if not (self.stderr_target > 0 and math.isfinite(self.stderr_target)):
            raise ValueError(f"stderr_target: expected a finite number > 0, got {self.stderr_target!r}")
        if not (self.samples_per_texel >= 0 and math.isfinite(self.samples_per_texel)):
            raise ValueError(f"samples_per_texel: expected a finite number >= 0, got {self.samples_per_texel!r}")


@dataclass
class SceneTruth:
    """A scene's ground truth for one pixel filter.

    Attributes:
        reference: the integrated image (H, W, 3), its standard error, strata and convergence.
        pixel_filter: "box" or "gaussian".
        capped: pixels that reached the strata cap without reaching the error target.
        samples_per_pixel: mean sub-samples per pixel.
        samples_map: (H, W) sub-samples each pixel used (all rounds; shared by both truths of one pass).
        samples: total sub-samples.
        samples_cap: sub-samples a fixed-strata truth at the cap would trace, so
            ``samples_cap - samples`` is what adaptive refinement saved.
        seconds: compute seconds (of the pass that made it, when it came from the cache).
        stderr_target: the target the refinement used (None: no target, fixed strata).
        early_share: share of pixels that stopped before the cap.
        cached: it was read from the truth cache.
        one_pass: box and Gaussian truths came from the same samples.
    """

    reference: Reference
    pixel_filter: str
    capped: int
    samples_per_pixel: float
    samples_map: np.ndarray | None = None
    samples: int = 0
    samples_cap: int = 0
    seconds: float = 0.0
    stderr_target: float | None = None
    early_share: float = 0.0
    cached: bool = False
    one_pass: bool = False


def footprint_extent(base) -> np.ndarray:
    """(H, W, 2) length in level-0 texels of one pixel step along x and y, from the base render."""
    from sampling.scene.materials import Textured

    rays = base.rays
    h, w = rays.prim_id.shape
    ext = np.zeros((h * w, 2))
    mat = rays.material_id.reshape(-1)
    dx = rays.duv_dx.reshape(-1, 2).astype(np.float64)
    dy = rays.duv_dy.reshape(-1, 2).astype(np.float64)
    for k, name in enumerate(base.scene.material_names):
        m = base.scene.materials[name]
        if not isinstance(m, Textured):
            continue
        sel = mat == k
        size = np.array([m.texture.width, m.texture.height], np.float64)
        ext[sel, 0] = np.linalg.norm(dx[sel] * size, axis=1)
        ext[sel, 1] = np.linalg.norm(dy[sel] * size, axis=1)
    return np.nan_to_num(ext, nan=0.0, posinf=0.0).reshape(h, w, 2)


def start_strata(base, settings: TruthSettings) -> np.ndarray:
    """(H*W,) first-round strata per axis over each pixel's square: a multiple of 4, at most the cap."""
    ext = footprint_extent(base).reshape(-1, 2).max(axis=1)
    n = np.maximum(settings.min_strata, np.ceil(settings.samples_per_texel * np.minimum(ext, 1e9)))
    return np.minimum(4 * np.ceil(n / 4), cap_strata(settings)).astype(np.int64)


def cap_strata(settings: TruthSettings) -> int:
    """The strata cap per axis over a pixel's square, a multiple of 4.

    Multiples of 4 keep every pair of strata on one side of the square's middle, so a pair reaches
    the Gaussian supports of 2 x 2 neighbours only.
    """
    return int(4 * math.ceil(settings.max_strata / 4))


def scene_truths(
    base,
    settings: TruthSettings | None = None,
    *,
    device: str | None = "cpu",
    cache: bool = True,
    progress: Callable[[float], None] | None = None,
    packed=None,
) -> tuple[SceneTruth, SceneTruth]:
    """The box and the Gaussian ground truth of the scene ``base`` (a ``RenderResult``) shows.

    Args:
        base: a render of the scene at the report's resolution (its derivatives set each pixel's
            first-round strata; its ``shaded`` says which maps the scene needs).
        settings: sampling settings (:class:`TruthSettings` defaults).
        device: Warp device.
        cache: read and write the on-disk truth cache (``sampling.report.truth_cache``).
        progress: called with the fraction of the work done, in [0, 1].
        packed: ``base.scene`` already packed for the fused kernel (what :func:`load_truth_kernels_soon`
            returned), or None to pack it here.

    Returns:
        (box truth, Gaussian truth), from one pass of the fused kernel.
    """
    from sampling.report import truth_cache
    from sampling.report.truth_scene import fused_inputs

    settings = settings or TruthSettings()
    say = progress or (lambda _f: None)
    key = truth_cache.truth_key(base.scene, asdict(settings)) if cache else None
    if key is not None:
        hit = truth_cache.load(key, SceneTruth)
        if hit is not None:
            say(1.0)
            return hit
    packed = packed if packed is not None else fused_inputs(base.scene, device)
    if packed is None:  # a shader the fused kernel does not model
        truths = _integrated_pair(base, settings, device, say)
    else:
        truths = _run_fused(base, packed, settings, device, say)
    if key is not None:
        truth_cache.store(key, truths)
    return truths


def load_truth_kernels_soon(scene, device: str | None = "cpu"):
    """Pack ``scene`` for the fused truth and start compiling (or loading) its kernels on a compile thread.

    For a caller that computes the truth later and has work for one core meanwhile: on a cold
    kernel cache the truth's kernel is about 5 s of a core to build, which ``scene_truths`` would
    otherwise wait for. Packing the scene builds what its render builds too (the environment's
    maps, cached on it). Returns the packed inputs, for ``scene_truths(packed=...)`` (None: a
    shader the fused kernel does not model).
    """
    from sampling.kernels.truth import truth_gauss_kernel
    from sampling.report.truth_scene import fused_inputs

    packed = fused_inputs(scene, device)
    if packed is not None:
        import warp as wp

        dev = wp.get_device(device)
        ensure_loaded(packed.kernel, dev, wait=False)
        ensure_loaded(truth_gauss_kernel(), dev, wait=False)
    return packed


def _run_fused(base, packed, settings: TruthSettings, device, say) -> tuple[SceneTruth, SceneTruth]:
    import warp as wp

    from sampling.kernels.truth import truth_gauss_kernel

    t0 = time.perf_counter()
    h, w = base.rays.prim_id.shape
    vw, vh = w + 2, h + 2  # the image and a ring of one pixel: the border pixels' Gaussian supports
    n_pix, n_pad = h * w, vw * vh
    dev = wp.get_device(device)
    n_cap = cap_strata(settings)
    n_start = np.pad(start_strata(base, settings).reshape(h, w), 1, mode="edge").reshape(-1).astype(np.int32)
    pad = {
        "box": output_array((n_pad, 3), np.float64), "box_se": output_array((n_pad,), np.float64),
        "strata": output_array((n_pad,), np.int32), "traced": np.zeros(n_pad, np.int32),
        "converged": output_array((n_pad,), np.int32),
    }  # fmt: skip
    slots = {k: np.zeros((9 * n_pad, 3) if k in ("g_wf", "g_wc", "g_a2", "g_ab") else 9 * n_pad, np.float64)
             for k in ("g_wf", "g_w", "g_wc", "g_a2", "g_ab", "g_b2")}  # fmt: skip
    real = {"gauss": output_array((n_pix, 3), np.float64), "gauss_se": output_array((n_pix,), np.float64)}

    def warp_of(arr: np.ndarray):
        dtype = wp.vec3d if arr.ndim == 2 else (wp.float64 if arr.dtype == np.float64 else wp.int32)
        return to_warp(arr, dtype, dev)

    w_pad = {k: warp_of(v) for k, v in pad.items()}
    w_slots = {k: warp_of(v) for k, v in slots.items()}
    w_real = {k: warp_of(v) for k, v in real.items()}
    w_start = warp_of(n_start)
    threads = cpu_threads()
    rng = np.random.default_rng(settings.seed)

    def sample(pixels: np.ndarray, seed: int, span: tuple[float, float]) -> None:
        """The box kernel over ``pixels`` (padded indices), in shuffled batches over the CPU threads."""
        # Shuffled: the costly pixels (grazing, at the cap) cluster on screen, and a shuffled order
        # spreads them over the batches, so threads finish together and batches done track work done.
        order = to_warp(rng.permutation(pixels).astype(np.int32), wp.int32, dev)
        inputs = [*packed.inputs, order, vw, w_start, n_cap, float(settings.stderr_target), seed,
                  *w_pad.values(), *w_slots.values()]  # fmt: skip
        n = len(pixels)
        batches = 1 if dev.is_cuda else max(1, min(n, 32 * threads))
        bounds = [n * k // batches for k in range(batches + 1)]

        ensure_loaded(packed.kernel, dev)

        def run(k: int) -> None:
            wp.launch(packed.kernel, dim=bounds[k + 1] - bounds[k], inputs=[*inputs, bounds[k]], device=dev)

        with ThreadPoolExecutor(max_workers=threads, thread_name_prefix="texsim-truth") as pool:
            futures = [pool.submit(run, k) for k in range(batches) if bounds[k + 1] > bounds[k]]
            for done, future in enumerate(as_completed(futures), 1):
                future.result()
                say(span[0] + (span[1] - span[0]) * done / len(futures))
        for k in pad:
            from_warp(w_pad[k], pad[k])

    def combine() -> None:
        inputs = [vw, w, n_pix, w_pad["strata"], *w_slots.values(), *w_real.values()]
        parallel_launch(truth_gauss_kernel(), n_pix, inputs, dev)
        for k in real:
            from_warp(w_real[k], real[k])

    sample(np.arange(n_pad), settings.seed, (0.0, 0.9))
    combine()
    # Gaussian refinement: a pixel whose Gaussian misses the target gets its 3x3 neighbourhood
    # (whose samples it weights) resampled with twice the strata, until it converges or hits the cap.
    strata = pad["strata"].reshape(vh, vw)  # a view: each sample() reads the strata back into it
    for round_ in range(1, GAUSSIAN_ROUNDS + 1):
        bad = (real["gauss_se"] > settings.stderr_target).reshape(h, w)
        grow = np.zeros((vh, vw), bool)
        for dy in range(3):
            for dx in range(3):
                grow[dy : dy + h, dx : dx + w] |= bad
        grow &= strata < n_cap
        if not grow.any():
            break
        n_start.reshape(vh, vw)[grow] = np.minimum(2 * strata[grow], n_cap)
        if dev.is_cuda:
            w_start.assign(n_start)
        span = (0.9 + 0.1 * (round_ - 1) / GAUSSIAN_ROUNDS, 0.9 + 0.1 * round_ / GAUSSIAN_ROUNDS)
        sample(np.flatnonzero(grow.reshape(-1)), settings.seed + 7919 * round_, span)
        combine()
    say(1.0)
    seconds = time.perf_counter() - t0

    inner = (slice(1, h + 1), slice(1, w + 1))
    traced = pad["traced"].reshape(vh, vw)
    box_ok = pad["converged"].reshape(vh, vw)[inner].astype(bool)
    gauss_ok = (real["gauss_se"] <= settings.stderr_target).reshape(h, w)
    strata_kept = np.repeat(strata[inner][..., None], 2, axis=-1)
    common = {
        "samples_per_pixel": float(traced[inner].mean()),
        "samples_map": traced[inner].copy(),
        "samples": int(traced.sum()),
        "samples_cap": int(n_cap * n_cap * n_pad),
        "seconds": seconds,
        "stderr_target": float(settings.stderr_target),
        "one_pass": True,
    }
    box = Reference(
        pad["box"].reshape(vh, vw, 3)[inner].copy(), pad["box_se"].reshape(vh, vw)[inner].copy(), strata_kept, box_ok
    )
    gauss = Reference(real["gauss"].reshape(h, w, 3), real["gauss_se"].reshape(h, w), strata_kept.copy(), gauss_ok)
    return (
        SceneTruth(box, "box", capped=int((~box_ok).sum()), early_share=float(box_ok.mean()), **common),
        SceneTruth(gauss, "gaussian", capped=int((~gauss_ok).sum()), early_share=float(gauss_ok.mean()), **common),
    )


def _integrated_pair(base, settings: TruthSettings, device, say) -> tuple[SceneTruth, SceneTruth]:
    say(0.0)
    box = integrated_truth(base, pixel_filter="box", max_strata=settings.max_strata, device=device)
    say(0.5)
    gauss = integrated_truth(base, pixel_filter="gaussian", max_strata=settings.max_strata // 2, device=device)
    say(1.0)
    return box, gauss


def footprint_strata(base, samples: int, samples_per_texel: float, support: float, max_strata: int):
    """Strata per axis (H, W, 2) for :func:`integrated_truth`, and the count of pixels at the cap."""
    ext = footprint_extent(base).reshape(-1, 2)
    h, w = base.rays.prim_id.shape
    n = np.maximum(samples, np.ceil(samples_per_texel * support * ext))
    capped = int(np.count_nonzero((n > max_strata).any(axis=1)))
    # Round up to quarter-octave steps: pixels sharing a count are integrated in one batch, and
    # a few dozen batches cost far less than one per distinct count.
    n = np.ceil(2.0 ** (np.ceil(np.log2(n) * 4.0) / 4.0))
    return np.minimum(n, max_strata).astype(np.int64).reshape(h, w, 2), capped


def integrated_truth(
    base,
    *,
    pixel_filter: str = "box",
    samples: int = 16,
    samples_per_texel: float = 2.0,
    max_strata: int = 96,
    replicates: int = 2,
    device: str | None = "cpu",
    seed: int = 0,
) -> SceneTruth:
    """The slow independent truth: the renderer's shaders on sub-pixel rays, through ``integrate``.

    Args:
        base: a render of the scene at the report's resolution (its derivatives size the strata).
        pixel_filter: "box" (the pixel's square) or "gaussian" (radius 1, as EWA's weight).
        samples: minimum strata per axis (>= 16).
        samples_per_texel: minimum strata per level-0 texel of footprint along each axis.
        max_strata: cap of strata per axis (bounds the work at grazing angles).
        replicates: independent jitterings for the standard error (>= 2).
        device: Warp device for the ray casts and lookups.
        seed: RNG seed.
    """
    from sampling.scene import cast_rays_at, render

    t0 = time.perf_counter()
    scene = base.scene
    support = 1.0 if pixel_filter == "box" else 2.0
    strata, capped = footprint_strata(base, samples, samples_per_texel, support, max_strata)

    def radiance(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        rays = cast_rays_at(scene, np.stack([x, y], axis=-1), precision="float64", device=device)
        # float64 rays keep the exact mapping; float32 lookups err by ~1e-7, far below any filter error
        return render(scene, filter=TRUTH_FILTER, rays=rays, device=device).image.astype(np.float64)

    ref = integrate(radiance, strata, pixel_filter=pixel_filter, replicates=replicates, seed=seed)
    per_pixel = np.prod(ref.samples, axis=-1) * replicates
    return SceneTruth(
        ref, pixel_filter, capped, float(per_pixel.mean()), samples_map=per_pixel, samples=int(per_pixel.sum()),
        samples_cap=int(per_pixel.sum()), seconds=time.perf_counter() - t0,
    )  # fmt: skip
