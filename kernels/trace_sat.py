"""Texel traces of the SAT lookup: the summed-area-table entries it reads, with the signed weights of each.

SAT reads no texels: it reads entries of the float64 table S (sampling/filtering.py, (Ht+1) x (Wt+1)
of level 0 or its mirrored tile). A row is one entry read, in the lookup's order: the box corners
(x1, y1), (x0, y1), (x1, y0), (x0, y0); per corner each term (a, b) of the axes' wrap extension
(``make_axis_terms``); per term the four entries of the bilinear interpolation of S. Its weight is

    ±coef_u[a] · coef_v[b] · (bilinear weight) / area,

the sign the corner's in S(x1, y1) − S(x0, y1) − S(x1, y0) + S(x0, y0), so Σ weight · S[y, x] is the
lookup's mean. Under CLAMP_TO_BORDER each corner adds a row at (−1, −1), weighing the box's area off
the texture: the border colour, which reads no memory. The weights need not sum to 1: the entries
are sums of texels, not texels. Positions, fractions and coefficients come
from :func:`~sampling.kernels.sat.make_sat_funcs`, the lookup's own pieces.
"""


import warp as wp

from sampling.kernels.args import lookup_args
from sampling.kernels.sat import make_sat_funcs
from sampling.kernels.texel import vector_types
from sampling.kernels.trace import TraceOut, put_row
from sampling.kernels.types import Precision, Wrap, kernel_factory


@kernel_factory
def sat_trace_kernel(wrap_u: Wrap, wrap_v: Wrap, precision: str):
    """``trace_sat(params, table, uv, duv_dx, duv_dy, rows, start)``: the table entries of SAT lookups.

    The arguments of ``sat_kernel`` (kernels/sat.py) before its outputs; rows as the module says,
    ``rows.x``, ``rows.y`` the table's column and row (``level`` 0). Writes ``rows.count``.
    """
    F = Precision(precision).warp
    V2 = vector_types(F)[0]
    args = lookup_args(F)
    f64 = wp.float64
    sat = make_sat_funcs(wrap_u, wrap_v, precision)
    ku, kv, tile_u, tile_v, bordered = sat.ku, sat.kv, sat.tile_u, sat.tile_v, sat.bordered

    @wp.func
    def corner_rows(w: int, h: int, x: f64, y: f64, scale: f64, rows: TraceOut, r: int) -> int:
        """The rows of S(x, y) in the lookup's sum, each entry weighted by ``scale`` (± 1 / area)."""
        cu, pu = sat.terms_u(x, w)
        cv, pv = sat.terms_v(y, h)
        one = f64(1.0)
        row = r
        for a in range(wp.static(ku)):
            for b in range(wp.static(kv)):
                i, j, fx, fy = sat.table_taps(w * tile_u, h * tile_v, pu[a], pv[b])
                c = scale * cu[a] * cv[b]
                row = put_row(rows, row, 0, 0, i, j, c * ((one - fx) * (one - fy)))
                row = put_row(rows, row, 0, 0, i + 1, j, c * (fx * (one - fy)))
                row = put_row(rows, row, 0, 0, i, j + 1, c * ((one - fx) * fy))
                row = put_row(rows, row, 0, 0, i + 1, j + 1, c * (fx * fy))
        if wp.static(bordered):
            row = put_row(rows, row, 0, 0, -1, -1, scale * sat.outside(x, y, pu, pv))
        return row

    @wp.kernel(enable_backward=False, module="unique")
    def trace_sat(params: args.SamplerParams, table: wp.array(dtype=wp.vec4d), uv: wp.array(dtype=V2),
                  duv_dx: wp.array(dtype=V2), duv_dy: wp.array(dtype=V2), rows: TraceOut, start: int):  # fmt: skip
        tid = wp.tid() + start
        width = int(params.size[0])
        height = int(params.size[1])
        x0, x1, y0, y1 = sat.box(params, uv[tid], duv_dx[tid], duv_dy[tid])
        inv = f64(1.0) / ((x1 - x0) * (y1 - y0))
        r0 = rows.start[tid]
        r = corner_rows(width, height, x1, y1, inv, rows, r0)
        r = corner_rows(width, height, x0, y1, -inv, rows, r)
        r = corner_rows(width, height, x1, y0, -inv, rows, r)
        r = corner_rows(width, height, x0, y0, inv, rows, r)
        rows.count[tid] = r - r0

    return trace_sat
