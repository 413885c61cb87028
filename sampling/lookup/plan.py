"""A lookup plan: which kernel, which levels, which outputs; and the one function that runs any plan."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sampling._buffers import from_warp, to_warp
from sampling.lookup.inputs import LookupInputs
from sampling.lookup.outputs import LookupOutputs, SampleStats


@dataclass
class Plan:
    """One kernel launch over every sample of a lookup.

    Attributes:
        kernel: the specialised lookup kernel.
        stats: the stats buffers it takes, in order (see ``outputs.STAT_ORDER``).
        levels: mip levels to build before the launch (0: the kernel reads no texel storage).
        head: the kernel's arguments before the outputs, given the texel storage (None for 0 levels).
        after: its arguments after the outputs, before the start index.
        grows: textureGrad in one pass: the kernel raises a ``need`` counter (appended to ``after``)
            to the last level a sample needs; missing levels are built and the launch repeats.
        probes: probes per sample (N int32) where the kernel writes none (None: it writes them).
    """

    kernel: object
    stats: tuple[str, ...]
    levels: int
    head: Callable[[object], list]
    after: list
    grows: bool = False
    probes: np.ndarray | None = None


def run(plan: Plan, source, inputs: LookupInputs) -> np.ndarray | tuple[np.ndarray, SampleStats]:
    """Build the planned levels of ``source`` (a MipChain or CubeMap), launch, and shape the results."""
    import warp as wp

    n, device, precision = inputs.n, inputs.device, inputs.precision.value
    outputs = LookupOutputs(n, inputs.precision, device, plan.stats, inputs.stats)
    levels, need = plan.levels, np.zeros(1, np.int32)
    while True:
        storage = source.storage(levels, precision, device) if levels else None
        after = list(plan.after)
        if plan.grows:
            w_need = to_warp(need, wp.int32, device)
            after.append(w_need)
        outputs.launch(plan.kernel, n, plan.head(storage), after, device)
        if not plan.grows:
            break
        needed = int(from_warp(w_need, need)[0]) + 1
        if needed <= storage.num_levels:
            break
        levels = needed
    colours = outputs.colours(source.channels, inputs.shape)
    if not inputs.stats:
        return colours
    return colours, outputs.sample_stats(inputs.shape, plan.probes)
