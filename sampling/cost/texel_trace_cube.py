"""texel_trace_cube(): every texel a cube-map lookup reads, as a :class:`TexelTrace` (``face`` set).

As :func:`~sampling.cost.texel_trace.texel_trace`: the lookup runs once with stats, and the trace
kernel (kernels/trace_cube.py) writes the rows from the lookup's own level choice and texel sites.
"""

from __future__ import annotations

import numpy as np

from sampling._buffers import to_warp
from sampling.cost.texel_trace import Rows, flat_stats, traced_kind
from sampling.cost.trace import IndexedRows, TexelTrace
from sampling.environment.cube_faces import CubeFaces
from sampling.lookup.inputs import cube_inputs
from sampling.lookup.plan import mip_storage
from sampling.lookup.plancube import plan_cube
from sampling.lookup.stochastic import stochastic_options
from sampling.sample_cube import sample_cube
from sampling.sampler import Sampler


def texel_trace_cube(cube: CubeFaces, sampler: Sampler, direction: np.ndarray, ddir_dx: np.ndarray | None = None,
                     ddir_dy: np.ndarray | None = None, *, lod: float | np.ndarray | None = None, seamless: bool = True,
                     device: str | None = "cpu", seed: int | None = None, spp: int = 1,
                     noise: str | np.ndarray = "white", pixel: np.ndarray | None = None) -> TexelTrace:  # fmt: skip
    """The texels ``sample_cube(cube, sampler, direction, ...)`` reads, one row each (``face`` set).

    GL's six filters and the cubic ones (under a profile: with its corner and face-tie knobs, λ
    from its LOD knobs), anisotropic probes of them, EWA and stochastic lookups (as in
    :func:`~sampling.cost.texel_trace.texel_trace`), seamless or not (a seamless corner's three
    texels each take a third of the tap; an EWA grid texel off the face reads its re-projected
    texel). Samples are the flattened directions; the zero direction reads nothing (no rows).
    Arguments as :func:`sampling.sample_cube`.
    """
    rows = texel_rows_cube(cube, sampler, direction, ddir_dx, ddir_dy, lod=lod, seamless=seamless, device=device,
                           seed=seed, spp=spp, noise=noise, pixel=pixel)  # fmt: skip
    return rows.trace()


def texel_rows_cube(cube: CubeFaces, sampler: Sampler, direction: np.ndarray, ddir_dx: np.ndarray | None = None,
                    ddir_dy: np.ndarray | None = None, *, lod: float | np.ndarray | None = None, seamless: bool = True,
                    device: str | None = "cpu", seed: int | None = None, spp: int = 1,
                    noise: str | np.ndarray = "white", pixel: np.ndarray | None = None,
                    lookup_stats: tuple[np.ndarray, np.ndarray] | None = None) -> IndexedRows:  # fmt: skip
    """:func:`texel_trace_cube`'s rows as the trace kernel wrote them, per sample (not compacted).

    ``lookup_stats``: ``(lod, texels)`` that this very ``sample_cube`` lookup reported, as
    :func:`~sampling.cost.texel_trace.texel_rows` takes them; the others as :func:`texel_trace_cube`.
    """
    import warp as wp

    from sampling.kernels.trace import filter_codes
    from sampling.kernels.trace_cube import cube_aniso_trace_kernel, cube_trace_kernel
    from sampling.kernels.trace_ewa import cube_ewa_trace_kernel
    from sampling.kernels.trace_stochastic import stochastic_cube_trace_kernel

    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    kind = traced_kind(sampler, ddir_dx is not None or ddir_dy is not None, cube=True)
    if lookup_stats is None:
        stats = sample_cube(cube, sampler, direction, ddir_dx, ddir_dy, lod=lod, seamless=seamless, stats=True,
                            device=device, seed=seed, spp=spp, noise=noise, pixel=pixel)[1]  # fmt: skip
        lookup_stats = (stats.lod, stats.texels)
    inputs = cube_inputs(direction, ddir_dx, ddir_dy, lod, True, "float32", device)
    lam, texels = flat_stats(lookup_stats, inputs.n)
    options = stochastic_options(sampler, seed, spp, noise, pixel, inputs.shape)
    s, seamless = sampler, bool(seamless)
    plan = plan_cube(cube, s, inputs, seamless, options)
    head = plan.head(mip_storage(cube.storage(max(plan.levels, 1), "float32", device), inputs))
    if kind in ("gl", "profile"):  # a profile's cube lookups take only its corner and face-tie knobs
        kernel = cube_trace_kernel(seamless, "float32", s.profile.cube_corner, s.profile.cube_face_ties)
        head = [head[0], to_warp(inputs.coords, wp.vec3f, device), to_warp(lam, wp.float32, device),
                wp.vec3i(*filter_codes(s.min_filter, s.mag_filter))]  # fmt: skip
    elif kind == "aniso":  # the other traces take the lookup kernel's own arguments
        kernel = cube_aniso_trace_kernel(s.min_filter, s.mag_filter, seamless, "float32")
        head = [*head, int(s.anisotropy)]
    elif kind == "ewa":
        kernel = cube_ewa_trace_kernel(seamless, "float32")
    else:
        kernel = stochastic_cube_trace_kernel(s.stochastic, s.min_filter, seamless, "float32", s.stochastic_lod,
                                              options.mask is not None)  # fmt: skip
    # GL's filters and probes: a seamless corner tap reads 3 texels where the lookup counts one.
    per_read = 3 if kind in ("gl", "profile", "aniso") else 1
    return Rows(per_read * texels, device).launch(kernel, head, tuple(cube.chains()[0].sizes), faces=6,
                                                  grid_shape=tuple(inputs.shape))  # fmt: skip
