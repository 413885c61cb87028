"""``sample_cube()``: cube-map lookups as GL 4.6 does them (Table 8.19, §8.14, ARB_seamless_cube_map).

Flow, as for ``sample()`` (sampling/lookup/): the arguments checked once → a plan (λbase per
direction from the explicit ``lod`` or the cube LOD pre-pass, only the mip levels some lookup
reaches, for all six faces; sampling/lookup/plancube.py) → one specialised kernel launch split over
the CPU cores → colours and SampleStats.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sampling.environment.cube_faces import CubeFaces
from sampling.lookup.floor import FLOOR, run_floor
from sampling.lookup.inputs import cube_inputs, result_kind
from sampling.lookup.outputs import SampleStats
from sampling.lookup.plan import run
from sampling.lookup.plancube import plan_cube
from sampling.lookup.stochastic import stochastic_options
from sampling.sampler import Filter, Sampler

if TYPE_CHECKING:
    from sampling.environment.cubemap import CubeMap

# The sampler the equirect conversions and shading hooks use when none is given: trilinear.
DEFAULT_CUBE_SAMPLER = Sampler(min_filter=Filter.LINEAR_MIPMAP_LINEAR, mag_filter=Filter.LINEAR)


def sample_cube(
    cube: CubeMap,
    sampler: Sampler | None,
    direction: np.ndarray,
    ddir_dx: np.ndarray | None = None,
    ddir_dy: np.ndarray | None = None,
    *,
    lod: float | np.ndarray | None = None,
    seamless: bool = True,
    stats: bool = False,
    precision: str = "float32",
    device: str | None = "cpu",
    seed: int | None = None,
    spp: int = 1,
    noise: str | np.ndarray = "white",
    pixel: np.ndarray | None = None,
) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Sample a cube map in ``direction`` as GL's textureGrad / textureLod on a samplerCube would.

    Args:
        cube: the cube map; mip levels are built lazily (all six faces), only up to those read.
        sampler: filters, LOD bias and clamps, anisotropy (``max_anisotropy`` > 1 with derivatives:
            the 2D path's GL / Vulkan / ellipse probe schemes on the face), ``min_filter="ewa"``
            (the 2D EWA on the direction's face, off-face texels read from the face they
            belong to; needs the derivatives; ``max_anisotropy`` clamps the eccentricity,
            ``ewa_max_texels`` bounds the texels per level), the cubic filters (``"cubic"``,
            ``"bspline"`` and their ``_mipmap_linear`` variants: 4x4 taps per level on the face;
            seamless, a tap up to two texels over an edge reads the unfolded neighbour face, one
            beyond a corner the mean of three texels, docs/filters.md). Wrap modes do not apply
            to cube maps: seamless filtering reads across edges, non-seamless clamps to the face
            edge. None: trilinear.
        direction: (..., 3), any length > 0, finite. The zero vector returns zeros (every channel)
            and reads no texel. NumPy, Warp or DLPack arrays, as ``sample``'s ``uv``: the results
            come back as the kind ``direction`` is.
            Or a :class:`sampling.PreparedLookup` from ``sampling.prepare_cube``, as for ``sample``.
        ddir_dx: (..., 3) ∂direction/∂x per pixel (e.g. the ray differential ∂R/∂x); the LOD is
            GL's ρ of S·∂(s, t), with ∂s = (|ma|·∂sc − sc·∂|ma|)/(2·ma²). Give both or neither.
        ddir_dy: (..., 3) ∂direction/∂y.
        lod: explicit λbase (textureLod), scalar or shape ``direction.shape[:-1]``; with neither
            lod nor derivatives, λbase = 0. Bias and clamps apply as in GL.
        seamless: ARB_seamless_cube_map filtering (GL 4.6 core's TEXTURE_CUBE_MAP_SEAMLESS);
            False reproduces pre-seamless hardware's seams.
        stats: also return a :class:`SampleStats` (λ, probes, texels read, levels read, and for
            EWA ``coarser``; 0 probes and texels for the zero vector).
        precision: ``"float32"`` (default) or ``"float64"`` kernel arithmetic.
        device: Warp device.
        seed: stochastic samplers (``Sampler(stochastic=...)``) only, as for :func:`sampling.sample`;
            a drawn texel off the direction's face reads the texel its centre falls in on the
            neighbouring face.
        spp: stochastic samplers only: one-texel estimates averaged per direction, 1 to 4096.
        noise: stochastic samplers only: ``"white"``, ``"blue"`` or a mask array, as for ``sample``.
        pixel: stochastic samplers only: integer (x, y) per direction, as for ``sample``.

    Returns:
        Colours (..., C) linear float32 (float64 with precision="float64"), and with ``stats``
        the pair ``(colours, stats)``.

    Raises:
        TypeError: wrong argument types.
        ValueError: wrong shapes, non-finite directions/derivatives/lod (naming the argument), both
            lod and derivatives, only one derivative, EWA without derivatives.
        NotImplementedError: ``min_filter="sat"`` (2D only).
    """
    if not isinstance(cube, CubeFaces):
        raise TypeError(f"cube: expected sampling.CubeMap, got {type(cube).__name__}")
    sampler = DEFAULT_CUBE_SAMPLER if sampler is None else sampler
    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    if sampler.min_filter == Filter.SAT:
        raise NotImplementedError("sampler: min_filter='sat' is not implemented for cube maps yet")
    if not isinstance(seamless, (bool, np.bool_)):
        raise TypeError(f"seamless: expected a bool, got {type(seamless).__name__}")
    kind = result_kind(direction)
    inputs = cube_inputs(direction, ddir_dx, ddir_dy, lod, stats, precision, device)
    options = stochastic_options(sampler, seed, spp, noise, pixel, inputs.shape)
    if FLOOR.enabled:
        return kind.wrap_result(run_floor(inputs, cube.channels))
    return kind.wrap_result(run(plan_cube(cube, sampler, inputs, bool(seamless), options), cube, inputs))
