"""Environment lighting for scenes: mirror pixels by reflection mapping, diffuse pixels by an irradiance map.

Hooks for the scene renderer: it computes, per pixel, the world-space reflected direction R
and its ray differentials ∂R/∂x, ∂R/∂y (Igehy 1999), or the world-space normal, and calls
:meth:`EnvironmentLighting.shade_mirror` / :meth:`EnvironmentLighting.shade_diffuse` only for the
pixels of those materials. The irradiance map is built the first time a diffuse pixel is shaded,
never when no diffuse material is on screen.
"""

from __future__ import annotations

import time

import numpy as np

from sampling._channels import times_channels
from sampling.environment.cube_faces import check_directions
from sampling.environment.cubemap import CubeMap
from sampling.environment.irradiance import METHODS, irradiance_map
from sampling.environment.sky import default_environment
from sampling.lookup.prepared import PreparedLookup
from sampling.sample_cube import DEFAULT_CUBE_SAMPLER, sample_cube
from sampling.sampler import Sampler

# E(n) is smooth: bilinear on level 0 of the irradiance map, seamless, is all a diffuse lookup needs.
IRRADIANCE_SAMPLER = Sampler(min_filter="linear", mag_filter="linear")


def reflect_eye_space(position_eye: np.ndarray, normal_eye: np.ndarray, view_inverse: np.ndarray) -> np.ndarray:
    """World-space reflection direction as the classic GLSL shader computes it.

    I = normalize(position_eye) (the eye is at the origin), R = reflect(I, N) = I − 2(N·I)N with the
    unit eye-space normal N, world direction = mat3(inverse(V))·R.

    Args:
        position_eye: (..., 3) eye-space surface positions.
        normal_eye: (..., 3) eye-space normals (normalised here).
        view_inverse: (4, 4) or (3, 3) inverse view matrix; only its upper 3x3 is used.
    """
    p = check_directions(position_eye, "position_eye")
    n = check_directions(normal_eye, "normal_eye")
    m = np.asarray(view_inverse, np.float64)
    if m.shape not in ((4, 4), (3, 3)) or not np.isfinite(m).all():
        raise ValueError(f"view_inverse: expected a finite (4, 4) or (3, 3) matrix, got shape {m.shape}")
    i = p / np.linalg.norm(p, axis=-1, keepdims=True)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    r = i - 2.0 * np.sum(n * i, -1, keepdims=True) * n
    return r @ m[:3, :3].T


class EnvironmentLighting:
    """An environment cube map and its lazily built irradiance map, with per-pixel shading hooks.

    Args:
        environment: the radiance cube map; None uses the embedded sky (``default_environment``).
        sampler: the mirror lookups' sampler (default trilinear).
        irradiance_size: face size of the irradiance map.
        irradiance_method: ``"sh"`` (default, fast) or ``"brute"``.
        seamless: seamless cube filtering for every lookup.

    Attributes:
        timings: seconds spent, keys ``"irradiance_build"``, ``"mirror_shade"``, ``"diffuse_shade"``
            (accumulated over calls).
    """

    def __init__(
        self,
        environment: CubeMap | None = None,
        *,
        sampler: Sampler | None = None,
        irradiance_size: int = 16,
        irradiance_method: str = "sh",
        seamless: bool = True,
    ):

        if environment is not None and not isinstance(environment, CubeMap):
            raise TypeError(f"environment: expected sampling.CubeMap, got {type(environment).__name__}")
        if irradiance_method not in METHODS:
            raise ValueError(f"irradiance_method: expected one of {METHODS}, got {irradiance_method!r}")
        self._environment = environment
        self.sampler = DEFAULT_CUBE_SAMPLER if sampler is None else sampler
        self.irradiance_size = irradiance_size
        self.irradiance_method = irradiance_method
        self.seamless = seamless
        self._irradiance: CubeMap | None = None
        self.timings = {"irradiance_build": 0.0, "mirror_shade": 0.0, "diffuse_shade": 0.0}

    @property
    def environment(self) -> CubeMap:
        """The radiance cube map (the embedded sky is made on first use)."""
        if self._environment is None:
            self._environment = default_environment()
        return self._environment

    @property
    def irradiance_built(self) -> bool:
        """Whether the irradiance map exists yet."""
        return self._irradiance is not None

    @property
    def irradiance(self) -> CubeMap:
        """The irradiance map E(n), built (and timed) on first access."""
        if self._irradiance is None:
            t0 = time.perf_counter()
            self._irradiance = irradiance_map(self.environment, self.irradiance_size, self.irradiance_method)
            self.timings["irradiance_build"] += time.perf_counter() - t0
        return self._irradiance

    def shade_mirror(
        self, reflected: np.ndarray, dR_dx: np.ndarray | None = None, dR_dy: np.ndarray | None = None
    ) -> np.ndarray:
        """Radiance (..., C) seen in a perfect mirror: the environment at R, LOD from ∂R/∂x, ∂R/∂y.

        Args:
            reflected: (..., 3) world-space reflected directions R (any length > 0).
            dR_dx: (..., 3) ∂R/∂x per pixel (ray differentials), or None for level 0.
            dR_dy: (..., 3) ∂R/∂y.
        """
        t0 = time.perf_counter()
        out = sample_cube(self.environment, self.sampler, reflected, dR_dx, dR_dy, seamless=self.seamless)
        self.timings["mirror_shade"] += time.perf_counter() - t0
        return out

    def shade_diffuse(self, normals: np.ndarray, albedo: np.ndarray | tuple) -> np.ndarray:
        """Outgoing radiance (..., 3) of a Lambertian surface: E(n)·albedo/π.

        Args:
            normals: (..., 3) world-space normals (any length > 0), or the same prepared once with
                ``sampling.prepare_cube(normals)`` (float32, the CPU: the irradiance lookup's) for
                repeated shading of the same pixels.
            albedo: (..., 3) or (3,) diffuse reflectance in linear RGB.
        """
        n = normals if isinstance(normals, PreparedLookup) else check_directions(normals, "normals")
        a = np.asarray(albedo, np.float64)
        if a.shape[-1:] != (3,) or not np.isfinite(a).all():
            raise ValueError(f"albedo: expected finite values of shape (3,) or (..., 3), got {a.shape}")
        irradiance = self.irradiance  # built here, the first time a diffuse pixel needs it
        t0 = time.perf_counter()
        e = sample_cube(irradiance, IRRADIANCE_SAMPLER, n, seamless=self.seamless)
        rgb = np.broadcast_to(e[..., :1], e.shape[:-1] + (3,)) if e.shape[-1] < 3 else e[..., :3]
        out = (times_channels(rgb, a) / np.pi).astype(np.float32)
        self.timings["diffuse_shade"] += time.perf_counter() - t0
        return out

    def background(self, directions: np.ndarray, dd_dx=None, dd_dy=None) -> np.ndarray:
        """The environment seen directly (pixels that hit nothing), as :meth:`shade_mirror` without timing."""
        return sample_cube(self.environment, self.sampler, directions, dd_dx, dd_dy, seamless=self.seamless)
