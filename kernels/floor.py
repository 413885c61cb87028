"""The floor kernel: what every lookup kernel does besides filtering, to measure a replay's fixed cost.

It reads a lookup's per-sample inputs (coordinates, derivatives, λbase) and writes a constant colour
and constant stats, so a replay that launches it instead of the filter (sampling/lookup/floor.py)
costs what the call, the launch and the memory traffic of the inputs and outputs cost.
"""



import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.types import FOOTPRINT_STATS, Precision, kernel_factory


@kernel_factory
def floor_kernel(precision: str, dim: int, with_stats: bool):
    """The floor kernel of one precision, coordinate size (2: uv, 3: directions) and stats choice.

    ``floor(coords, dx, dy, lod_base, lod_stride, out, start)``: coords and derivatives (N vec
    ``dim``; derivatives of length 1 and unread when none) and λbase as the lookup kernels take it.

    Writes out.color = 0 (1 where an input is NaN, which the boundary checks never let through:
    the condition keeps every read), and λ = λbase, 1 probe, 0 texels, 0 levels with stats.
    """
    F = Precision(precision).warp
    V = wp.types.vector(dim, F)
    V4 = wp.types.vector(4, F)
    args = lookup_args(F)
    write_stats = make_stats_writer(F, with_stats, FOOTPRINT_STATS)

    @wp.kernel(enable_backward=False, module="unique")
    def floor(
        coords: wp.array(dtype=V),
        dx: wp.array(dtype=V),
        dy: wp.array(dtype=V),
        lod_base: wp.array(dtype=F),
        lod_stride: int,
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        g = tid * wp.min(dx.shape[0] - 1, 1)  # 0 without derivatives
        total = wp.dot(coords[tid] + dx[g] + dy[g], V(F(1.0)))
        lam = lod_base[tid * lod_stride]
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        if total != total or lam != lam:
            c = V4(F(1.0), F(1.0), F(1.0), F(1.0))
        out.color[tid] = c
        write_stats(out, tid, lam, 1, 0, 0, 0)

    return floor
