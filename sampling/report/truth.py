"""The ground truth of a scene: every pixel's integral over its pixel filter, supersampled.

Sub-pixel rays go through the exact camera → surface mapping (``cast_rays_at``), and each sample
is shaded from level 0 with bilinear reconstruction (textures, and cube maps for mirrors); the
integration itself (strata, jitter, replicates, standard error, refinement) is
``sampling.reference.integrate``. Strata per axis follow the footprint: at least ``samples`` and at
least ``samples_per_texel`` per level-0 texel the pixel's support covers along that axis, capped at
``max_strata`` (pixels at the cap are counted, and their standard error is reported).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling.reference import Reference, integrate

# Level 0, bilinear: the reconstruction the truth integrates (no mip level, no anisotropy).
TRUTH_FILTER = {"min_filter": "linear", "mag_filter": "linear"}


@dataclass
class SceneTruth:
    """A scene's ground truth.

    Attributes:
        reference: the integrated image (H, W, 3), its standard error and strata (see ``Reference``).
        pixel_filter: "box" or "gaussian".
        capped: pixels whose strata were limited by ``max_strata``.
        samples_per_pixel: mean samples per pixel (all replicates).
    """

    reference: Reference
    pixel_filter: str
    capped: int
    samples_per_pixel: float


def footprint_strata(base, samples: int, samples_per_texel: float, support: float, max_strata: int):
    """Strata per axis (H, W, 2) from a base render's per-pixel uv derivatives and texture sizes."""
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
    n = np.maximum(samples, np.ceil(samples_per_texel * support * np.nan_to_num(ext)))
    capped = int(np.count_nonzero((n > max_strata).any(axis=1)))
    # Round up to quarter-octave steps: pixels sharing a count are integrated in one batch, and
    # a few dozen batches cost far less than one per distinct count.
    n = np.ceil(2.0 ** (np.ceil(np.log2(n) * 4.0) / 4.0))
    return np.minimum(n, max_strata).astype(np.int64).reshape(h, w, 2), capped


def scene_truth(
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
    """The ground truth of the scene ``base`` (a ``RenderResult``) was rendered from.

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

    scene = base.scene
    support = 1.0 if pixel_filter == "box" else 2.0
    strata, capped = footprint_strata(base, samples, samples_per_texel, support, max_strata)

    def radiance(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        rays = cast_rays_at(scene, np.stack([x, y], axis=-1), precision="float64", device=device)
        # float64 rays keep the exact mapping; float32 lookups err by ~1e-7, far below any filter error
        return render(scene, filter=TRUTH_FILTER, rays=rays, device=device).image.astype(np.float64)

    ref = integrate(radiance, strata, pixel_filter=pixel_filter, replicates=replicates, seed=seed)
    spp = float(np.mean(np.prod(ref.samples, axis=-1)) * replicates)
    return SceneTruth(ref, pixel_filter, capped, spp)
