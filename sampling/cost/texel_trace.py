"""texel_trace(): every texel a 2D lookup reads, as a :class:`TexelTrace` (cube maps: texel_trace_cube.py).

The lookup runs once with stats (its λ and texel count per sample), an exclusive scan of the
counts gives each sample's first row, and the trace kernel of the lookup's kind (``traced_kind``;
kernels/trace.py, trace_cube.py, trace_ewa.py, trace_sat.py, trace_stochastic.py) writes the rows
from the same level choice, texel addressing and weights the lookup filtered with, most of them
from the lookup kernel's own arguments (``Plan.head``).
"""

from __future__ import annotations

import numpy as np

from sampling._buffers import output_array, to_warp
from sampling._launch import parallel_launch
from sampling.cost.trace import IndexedRows, TexelTrace
from sampling.filtering import sat_table_size
from sampling.kernels.types import SPEC_KNOBS, AnisoMode
from sampling.lookup.inputs import texture_inputs
from sampling.lookup.plan import mip_storage
from sampling.lookup.plan2d import plan_2d, uses_footprint_filter
from sampling.lookup.stochastic import stochastic_options
from sampling.sample import sample
from sampling.sampler import Filter, Sampler, Wrap
from sampling.texture import Texture

FOOTPRINT_KINDS = {Filter.EWA: "ewa", Filter.SAT: "sat"}
"""The footprint min_filters traced by a kernel of their own (the kind names the trace kernel)."""

SAT_ENTRY_BYTES = 32
"""Bytes of one summed-area-table entry as texsim stores it (RGBA float64, sampling/filtering.py)."""


def traced_kind(sampler: Sampler, has_derivatives: bool, cube: bool = False) -> str:
    """Which trace kernel follows the lookup ``sampler`` makes (``cube``: on a cube map); every lookup has one.

    ``"gl"`` (GL's filters and the cubic ones), ``"profile"`` (those under an implementation
    profile's knobs), ``"aniso"`` (anisotropic probes of any of them, under the knobs of a profile
    without a driver's filter; on cube maps a profile's take GL's exact path), ``"ewa"``,
    ``"driver_ewa"`` (a 2D profile's anisotropic filter, softpipe's or llvmpipe's EWA), ``"sat"``
    (its rows are summed-area-table entries) or ``"stochastic"`` (the texels the estimates drew).
    """
    if sampler.stochastic is not None:
        return "stochastic"
    # These filter every λ themselves (mag_filter unused); under a profile the lookup refuses them.
    if sampler.min_filter in FOOTPRINT_KINDS:
        return FOOTPRINT_KINDS[sampler.min_filter]
    footprint = uses_footprint_filter(sampler, has_derivatives)
    if not sampler.profile.is_spec and footprint and not cube and sampler.profile.aniso != AnisoMode.NONE:
        return "driver_ewa"  # a profile's anisotropic lookups (the lookup refuses those it has none for)
    if footprint:
        return "aniso"
    return "gl" if sampler.profile.is_spec else "profile"


class Rows:
    """A trace kernel's output record and the host arrays behind it, for ``capacity`` rows a sample.

    ``count`` starts as the capacity: the kernels that may write fewer rows write their count.
    """

    def __init__(self, capacity: np.ndarray, device):
        import warp as wp

        from sampling.kernels.trace import TraceOut

        self.starts = np.concatenate([[0], np.cumsum(capacity)]).astype(np.int64)
        if self.starts[-1] >= 2**31:
            raise ValueError(f"the trace would have {self.starts[-1]} rows; at most 2^31 − 1 are supported")
        total = int(self.starts[-1])
        self.device = device
        self.host = {name: output_array((total,), np.float32 if name == "weight" else np.int32)
                     for name in ("level", "x", "y", "face", "weight")}  # fmt: skip
        self.host["count"] = np.asarray(capacity, np.int32)
        self.record = TraceOut()
        self.record.start = to_warp(self.starts[:-1].astype(np.int32), wp.int32, device)
        for name, arr in self.host.items():
            setattr(self.record, name, to_warp(arr, wp.float32 if name == "weight" else wp.int32, device))

    def launch(self, kernel, head: list, level_sizes, **fields) -> IndexedRows:
        """Run ``kernel(*head, rows, start)`` over the samples: the rows each sample counted, where it wrote them."""
        import warp as wp

        num_samples = self.host["count"].size
        # Rows per sample vary (anisotropic footprints at grazing angles): the threads split the rows evenly.
        parallel_launch(kernel, num_samples, [*head, self.record], self.device, work=np.diff(self.starts) + 1)
        host = self.host
        if not wp.get_device(self.device).is_cpu:  # copy the results back from a CUDA device
            host = {name: getattr(self.record, name).numpy() for name in self.host}
        return IndexedRows(**{name: host[name] for name in ("level", "x", "y", "face", "weight", "count")},
                           start=self.starts[:-1].astype(np.int32), level_sizes=level_sizes, **fields)  # fmt: skip


def texel_trace(texture: Texture, sampler: Sampler, uv: np.ndarray, duv_dx: np.ndarray | None = None,
                duv_dy: np.ndarray | None = None, *, lod: float | np.ndarray | None = None,
                device: str | None = "cpu", seed: int | None = None, spp: int = 1, noise: str | np.ndarray = "white",
                pixel: np.ndarray | None = None) -> TexelTrace:  # fmt: skip
    """The texels ``sample(texture, sampler, uv, duv_dx, duv_dy, lod=lod)`` reads, one row each.

    Samples are the flattened ``uv`` grid (row-major), rows in the order the filter reads them;
    Σ weight · texel over a sample's rows is its ``sample()`` colour (the border colour for rows
    outside their level under CLAMP_TO_BORDER). Arguments as :func:`sampling.sample`; a stochastic
    sampler's rows are the texels its estimates drew for ``seed``, ``spp``, ``noise`` and ``pixel``,
    each weighted 1/spp (times 1 − f and f where two levels blend).
    """
    rows = texel_rows(texture, sampler, uv, duv_dx, duv_dy, lod=lod, device=device, seed=seed, spp=spp, noise=noise,
                      pixel=pixel)  # fmt: skip
    return rows.trace()


def texel_rows(texture: Texture, sampler: Sampler, uv: np.ndarray, duv_dx: np.ndarray | None = None,
               duv_dy: np.ndarray | None = None, *, lod: float | np.ndarray | None = None,
               device: str | None = "cpu", seed: int | None = None, spp: int = 1, noise: str | np.ndarray = "white",
               pixel: np.ndarray | None = None, lookup_stats: tuple[np.ndarray, np.ndarray] | None = None,
               ) -> IndexedRows:  # fmt: skip
    """:func:`texel_trace`'s rows as the trace kernel wrote them, per sample (not compacted).

    The arguments are :func:`texel_trace`'s, and ``lookup_stats``: ``(lod, texels)``, the λ and
    texel count per sample (``SampleStats.lod`` and ``.texels``, of ``uv.shape[:-1]``'s size) that
    this very lookup reported when it ran on ``texture`` (same arguments, float32); the lookup is
    then not run again. Counts that are not the lookup's own make the kernel write other rows than
    the lookup reads.
    """
    import warp as wp

    from sampling.kernels.trace import aniso_trace_kernel, filter_codes, trace_kernel
    from sampling.kernels.trace_ewa import driver_ewa_trace_kernel, ewa_trace_kernel
    from sampling.kernels.trace_sat import sat_trace_kernel
    from sampling.kernels.trace_stochastic import stochastic_trace_kernel

    if not isinstance(sampler, Sampler):
        raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
    kind = traced_kind(sampler, duv_dx is not None or duv_dy is not None)
    if lookup_stats is None:
        stats = sample(texture, sampler, uv, duv_dx, duv_dy, lod=lod, stats=True, device=device, seed=seed, spp=spp,
                       noise=noise, pixel=pixel)[1]  # fmt: skip
        lookup_stats = (stats.lod, stats.texels)
    # The lookup's own plan: its levels (built by the lookup that ran) and its arguments.
    inputs = texture_inputs(texture, uv, duv_dx, duv_dy, lod, True, "float32", device)
    lam, texels = flat_stats(lookup_stats, inputs.n)
    options = stochastic_options(sampler, seed, spp, noise, pixel, inputs.shape)
    plan = plan_2d(texture, sampler, inputs, options)
    chain = texture.mipmaps()
    head = plan.head(mip_storage(chain.storage(max(plan.levels, 1), "float32", device), inputs))
    s, wraps = sampler, (sampler.wrap_u, sampler.wrap_v)
    filters = (s.min_filter, s.mag_filter)
    if kind in ("gl", "profile"):  # λ from the lookup's stats; a profile's knobs and pre-pass levels from its plan
        knobs, level_in = SPEC_KNOBS, to_warp(np.zeros(1, np.int32), wp.int32, device)
        if kind == "profile":
            knobs, level_in = plan.kernel.knobs, head[5]  # sample_kernel(tex, params, uv, lod_base, stride, level_in)
        kernel = trace_kernel(*wraps, "float32", knobs)
        head = [head[0], to_warp(inputs.coords, wp.vec2f, device), to_warp(lam, wp.float32, device), level_in,
                wp.vec3i(*filter_codes(*filters))]  # fmt: skip
    elif kind == "aniso":  # the other traces take the lookup kernel's own arguments
        kernel = aniso_trace_kernel(*filters, *wraps, "float32", plan.kernel.knobs)
        head = [*head, int(s.anisotropy)]
    elif kind == "driver_ewa":
        kernel = driver_ewa_trace_kernel(*wraps, s.profile.aniso.value)
    elif kind == "sat":
        kernel = sat_trace_kernel(*wraps, "float32")
    elif kind == "ewa":
        kernel = ewa_trace_kernel(*wraps, "float32")
    else:
        kernel = stochastic_trace_kernel(s.stochastic, s.min_filter, *wraps, "float32", s.stochastic_lod,
                                         options.mask is not None)  # fmt: skip
    counts = texels  # a 2D lookup's rows are its texel reads
    level_sizes, entry_bytes = tuple(chain.sizes), 0
    if kind == "sat":  # and under CLAMP_TO_BORDER one border row per box corner (its kernel counts its rows)
        counts = counts + 4 if Wrap.CLAMP_TO_BORDER in wraps else counts
        level_sizes, entry_bytes = (sat_table_size(texture, *wraps),), SAT_ENTRY_BYTES
    return Rows(counts, device).launch(kernel, head, level_sizes, faces=1, sat_entry_bytes=entry_bytes,
                                       grid_shape=tuple(inputs.shape))  # fmt: skip


def flat_stats(lookup_stats: tuple[np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """A lookup's ``(λ, texels)`` as flat contiguous float32 and int64, checked to hold ``n`` samples each."""
    lam, texels = (np.ravel(a) for a in lookup_stats)
    if lam.size != n or texels.size != n:
        raise ValueError(f"lookup_stats: expected λ and texel counts of {n} samples, got {lam.size} and {texels.size}")
    return np.ascontiguousarray(lam, dtype=np.float32), texels.astype(np.int64)
