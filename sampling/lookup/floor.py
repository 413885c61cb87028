"""A lookup's floor: the same call with a kernel that reads its inputs and writes a constant.

Inside :func:`floor_lookups`, ``sample()`` and ``sample_cube()`` check their arguments as always,
then launch kernels/floor.py's kernel on the samples instead of planning and filtering, and return
its constant colours and stats in the usual form. Timing a replay inside it measures what a
replay costs that is not filtering (the calls, conversions, launches, reading the inputs, writing
the outputs): the report's ``settings.timing.floor_s``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from sampling._buffers import to_warp
from sampling.kernels.types import FOOTPRINT_STATS
from sampling.lookup.inputs import LookupInputs
from sampling.lookup.outputs import give_back, reused_outputs


@dataclass
class _Floor:
    enabled: bool = False


FLOOR = _Floor()


@contextlib.contextmanager
def floor_lookups() -> Iterator[None]:
    """Within it, every ``sample()`` / ``sample_cube()`` launches the floor kernel instead of its filter."""
    previous, FLOOR.enabled = FLOOR.enabled, True
    try:
        yield
    finally:
        FLOOR.enabled = previous


def run_floor(inputs: LookupInputs, channels: int):
    """The floor kernel over ``inputs``: colours (zeros) and, with stats, the stats, shaped as a lookup's."""
    from sampling.kernels.floor import floor_kernel

    dim = inputs.coords.shape[-1]
    if inputs.grads:
        dx, dy = inputs.device_array("dx"), inputs.device_array("dy")
    else:
        # Kept with the device arrays, as a lookup keeps what it makes once per prepared input.
        dx = dy = inputs.device_arrays.get("no_grads")
        if dx is None:
            import warp as wp

            dx = dy = to_warp(np.zeros((1, dim), inputs.precision.numpy), wp.types.vector(dim, inputs.precision.warp),
                              inputs.device)  # fmt: skip
            inputs.device_arrays["no_grads"] = dx
    outputs = reused_outputs(inputs, FOOTPRINT_STATS)
    kernel = floor_kernel(inputs.precision, dim, inputs.stats)
    head = [inputs.device_array("coords"), dx, dy, inputs.device_array("lod"), inputs.lod_stride]
    outputs.launch(kernel, inputs.n, head, inputs.device)
    colours = outputs.colours(channels, inputs.shape)
    stats = outputs.sample_stats(inputs.shape, None) if inputs.stats else None
    give_back(inputs, outputs)
    return colours if stats is None else (colours, stats)
