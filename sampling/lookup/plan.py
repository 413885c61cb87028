"""A lookup plan: which kernel, which levels, which outputs; and the one function that runs any plan."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sampling.lookup.inputs import LookupInputs
from sampling.lookup.outputs import SampleStats, give_back, reused_outputs


@dataclass
class Plan:
    """One kernel launch over every sample of a lookup.

    Attributes:
        kernel: the specialised lookup kernel, ``kernel(*head(tex), out, start)`` (kernels/args.py).
        stats: the stats the kernel writes (names of :class:`SampleStats` fields).
        levels: mip levels to build before the launch (0: the kernel reads no texel storage).
        head: the kernel's arguments before the outputs, given the ``MipStorage`` record of the built
            levels (None for 0 levels).
        need: textureGrad in one pass: a one-int32 Warp array the kernel raises to the last level a
            sample needs; missing levels are built and the launch repeats (None: one launch).
        probes: probes per sample where the kernel writes none: N int32, or one count for every
            sample (None: the kernel writes them).
    """

    kernel: object
    stats: tuple[str, ...]
    levels: int
    head: Callable[[object], list]
    need: object = None
    probes: np.ndarray | int | None = None


def mip_storage(storage, inputs: LookupInputs):
    """The kernels' ``MipStorage`` record of a packed ``TexelStorage``."""
    from sampling.kernels.args import lookup_args

    record = lookup_args(inputs.precision.warp).MipStorage()
    record.texels, record.levels, record.q = storage.texels, storage.levels, storage.num_levels - 1
    return record


def sampler_params(inputs: LookupInputs, sampler, size: tuple[float, float], bias: float, *,
                   min_lod: float | None = None, max_anisotropy: float | None = None, last_level: int = 0):  # fmt: skip
    """The kernels' ``SamplerParams`` record of one call (``bias`` already clamped as the plan wants)."""
    import warp as wp

    from sampling.kernels.args import lookup_args

    F = inputs.precision.warp
    V4 = wp.types.vector(4, F)
    record = lookup_args(F).SamplerParams()
    min_lod = sampler.min_lod if min_lod is None else min_lod
    max_anisotropy = sampler.max_anisotropy if max_anisotropy is None else max_anisotropy
    record.lod = V4(bias, min_lod, sampler.max_lod, max_anisotropy)
    record.border = V4(*sampler.border_color)
    record.size = wp.types.vector(2, F)(*size)
    record.last_level = last_level
    record.max_texels = sampler.ewa_max_texels
    return record


def run(plan: Plan, source, inputs: LookupInputs) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Build the planned levels of ``source`` (a MipChain or CubeMap), launch, and shape the results."""
    n, device, precision = inputs.n, inputs.device, inputs.precision.value
    outputs = reused_outputs(inputs, plan.stats)
    levels = plan.levels
    while True:
        storage = source.storage(levels, precision, device) if levels else None
        outputs.launch(plan.kernel, n, plan.head(mip_storage(storage, inputs) if storage else None), device)
        if plan.need is None:
            break
        needed = int(plan.need.numpy()[0]) + 1
        if needed <= storage.num_levels:
            break
        levels = needed
    colours = outputs.colours(source.channels, inputs.shape)
    stats = outputs.sample_stats(inputs.shape, plan.probes) if inputs.stats else None
    give_back(inputs, outputs)
    return colours if stats is None else (colours, stats)


def per_quad_lod(prof, inp: LookupInputs, stacklevel: int = 5) -> bool:
    """True when ``prof.per_quad_lod`` applies: the samples are a (..., H, W) grid of 2x2 quads.

    Warns (``stacklevel`` frames up: the caller of ``sample()``) when the profile asks for it on a
    flat list of samples.
    """
    if not prof.per_quad_lod:
        return False
    if len(inp.shape) < 2:
        # A flat list of samples (e.g. a scene's visible pixels) has no 2x2 quads; scenes get the
        # quad's λ by rendering with derivatives="coarse" (one derivative pair per quad).
        warnings.warn("per_quad_lod: uv is not a (..., H, W, 2) grid, so λ stays per sample",
                      RuntimeWarning, stacklevel=stacklevel)
        return False
    return True
