"""What a lookup kernel writes: colours and named per-sample stats, and the :class:`SampleStats` built from them."""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from sampling._buffers import POISON, from_warp, output_array, poison, to_warp
from sampling._launch import parallel_launch
from sampling.kernels.types import STAT_NAMES, Precision


@dataclass
class SampleStats:
    """Per-sample cost and LOD of a lookup; every array has the shape of ``uv`` without its last axis.

    Attributes:
        lod: λ after bias and clamps (float32).
        probes: filter probes taken (1 for the GL filters; the anisotropic probe count N).
        texels: texel reads (1 per NEAREST probe and level, 4 per LINEAR).
        levels: mip levels read (1 or 2).
        coarser: EWA only: levels by which the texel bound pushed the lookup coarser (else None).
    """

    lod: np.ndarray
    probes: np.ndarray
    texels: np.ndarray
    levels: np.ndarray
    coarser: np.ndarray | None = None


class LookupOutputs:
    """Colours (N vec4) and the per-sample stats a kernel writes, on the host and as the kernels' record.

    Args:
        n: number of samples.
        precision: the colour and λ type.
        device: Warp device.
        stats: the stats the kernel writes, names from :data:`STAT_NAMES`.
        with_stats: allocate full stats buffers (else length-1 buffers the kernel does not write).
        reused: the buffers may serve more than one lookup (:func:`reused_outputs`): a poisoned run
            re-poisons them before each launch.
    """

    def __init__(self, n: int, precision: Precision, device, stats: tuple[str, ...], with_stats: bool,
                 reused: bool = False):  # fmt: skip
        import warp as wp

        from sampling.kernels.args import lookup_args

        precision = Precision(precision)
        F, dtype = precision.warp, precision.numpy
        self.names = stats
        self.reused = reused
        self.with_stats = with_stats
        self.colour = output_array((n, 4), dtype)
        m = n if with_stats else 1
        self.stats = {s: output_array((m if s in stats else 1,), dtype if s == "lod" else np.int32)
                      for s in STAT_NAMES}  # fmt: skip
        self._host = [self.colour, *self.stats.values()]
        self._warp = [to_warp(self.colour, wp.types.vector(4, F), device)]
        self._warp += [to_warp(a, F if s == "lod" else wp.int32, device) for s, a in self.stats.items()]
        self.record = lookup_args(F).LookupOutputs()
        self.record.color = self._warp[0]
        for name, warr in zip(STAT_NAMES, self._warp[1:], strict=True):
            setattr(self.record, name, warr)
        self._own_refs = self._refs()

    def _refs(self) -> list[int]:
        return [sys.getrefcount(host) for host in self._host]

    def idle(self) -> bool:
        """True when nothing outside this record refers to its host buffers (no results handed out live on)."""
        return self._refs() == self._own_refs

    def launch(self, kernel, n: int, head: list, device) -> None:
        """Launch ``kernel`` on ``head``, then this record; bring the results to the host."""
        if n == 0:
            return
        if self.reused and POISON.enabled:
            for warr, host in zip(self._warp, self._host, strict=True):
                poison(host, warr)
        parallel_launch(kernel, n, [*head, self.record], device)
        for warr, host in zip(self._warp, self._host, strict=True):
            from_warp(warr, host)

    def colours(self, channels: int, shape: tuple) -> np.ndarray:
        """The colours as (*shape, channels)."""
        return self.colour[:, :channels].reshape(shape + (channels,))

    def sample_stats(self, shape: tuple, probes: np.ndarray | int | None) -> SampleStats:
        """The :class:`SampleStats`; ``probes`` (N int32, or one count for all) where the kernel writes none."""
        if isinstance(probes, int):
            probes = np.full(shape, probes, np.int32)
        st = {s: self.stats[s].reshape(shape) for s in self.names}
        return SampleStats(
            lod=st["lod"].astype(np.float32),
            probes=st["probes"] if "probes" in st else probes.reshape(shape),
            texels=st["texels"],
            levels=st["levels"],
            coarser=st.get("coarser"),
        )


def reused_outputs(inputs, stats: tuple[str, ...]) -> LookupOutputs:
    """The output buffers of a lookup over ``inputs`` writing ``stats``: kept for prepared inputs.

    A prepared lookup (``inputs.outputs_cache`` not None) keeps its buffers, their Warp arrays and
    the kernels' output record per stats choice, and the next lookup writes into them again when
    the results handed out last time are gone (no array refers to the buffers any more: a replay
    that shades and drops them); while a caller still holds them, that lookup gets new buffers, so
    results handed out never change. A lookup that is not repeated gets its own. A buffer set is
    taken out of the cache while a lookup uses it, so concurrent lookups never share one.
    """
    cache = inputs.outputs_cache
    if cache is None:
        return LookupOutputs(inputs.n, inputs.precision, inputs.device, stats, inputs.stats)
    outputs = cache.pop((stats, inputs.stats), None)
    if outputs is None or not outputs.idle():
        outputs = LookupOutputs(inputs.n, inputs.precision, inputs.device, stats, inputs.stats, reused=True)
    return outputs


def give_back(inputs, outputs: LookupOutputs) -> None:
    """Return ``outputs`` (from :func:`reused_outputs`) to its prepared inputs' cache."""
    if outputs.reused and inputs.outputs_cache is not None:
        inputs.outputs_cache[(outputs.names, outputs.with_stats)] = outputs
