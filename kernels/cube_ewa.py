"""EWA on cube maps: kernels/ewa.py's filter laid on the face of the direction.

Per lookup: face, (s, t) and ∂(s, t)/∂x, ∂y on the direction's face (GL 4.6 eq. 8.12 with |ma|, the
projection the cube LOD uses, kernels/cube.py), times the face size S, are the texel-space derivative
vectors of a 2D texture of size S x S; from there everything is the 2D EWA's ``ewa_lookup``
(eccentricity clamp, λ from the clamped minor axis, the texel bound, two levels blended), not a copy.

What is cube-specific is the texel source. The ellipse is laid on the centre face's texel grid at
level k, extended past the face's edges (the face's plane). A grid texel (i, j) on the face reads the
face; one off the face reads the texel its centre belongs to on the cube: the centre's point on the
face plane, (sc, tc) = ((2i + 1 − S)/S, (2j + 1 − S)/S) at ma = ±1, is turned into a direction, its
face re-selected (Table 8.19, ties z over y over x) and the texel containing its (s, t) there read
(seamless). With seamless=False an off-face grid texel clamps to the face edge. The weight of a grid
texel is always its Heckbert weight on the centre face's grid.
"""

import functools
from types import SimpleNamespace
from typing import Any

import warp as wp

from sampling.kernels.args import lookup_args, make_stats_writer
from sampling.kernels.cube import cube_funcs
from sampling.kernels.ewa import make_ewa_box, make_ewa_filter
from sampling.kernels.texel import make_coord_func, texel_address, vector_types
from sampling.kernels.types import EWA_STATS, Precision, Wrap, kernel_factory


@functools.cache
def make_cube_ewa_source(F: Any, seamless: bool) -> Any:
    """A cube face as the texel source of :func:`sampling.kernels.ewa.make_ewa_filter` (src = face).

    Returns a namespace of ``level_entry``, ``site`` (which texel grid texel (i, j) is: (face, x, y)
    on the cube) and ``fetch`` (its value).
    """
    fn = cube_funcs(F)
    V4 = vector_types(F)[1]
    texel_coord = make_coord_func(F)

    @wp.func
    def level_entry(levels: wp.array(dtype=wp.vec3i), k: int, face: int) -> wp.vec3i:
        return levels[6 * k + face]

    @wp.func
    def off_face_site(size: int, i: int, j: int, face: int) -> wp.vec3i:
        """(face, x, y) of the texel the centre of grid texel (i, j), off ``face``, falls in (seamless)."""
        last = size - 1
        inv = F(1.0) / F(size)
        ma = F(1.0) - F(2.0) * F(face % 2)  # +1 on +X/+Y/+Z (even faces), −1 on the negative ones
        v = fn.face_direction(face, F(2 * i + 1 - size) * inv, F(2 * j + 1 - size) * inv, ma)
        nf = fn.cube_face(v)
        ns, nt, nma = fn.face_st(nf, v)
        ii, fa = texel_coord(ns, size, F(0.0))
        jj, fb = texel_coord(nt, size, F(0.0))
        return wp.vec3i(nf, wp.clamp(ii, 0, last), wp.clamp(jj, 0, last))

    @wp.func
    def site(levels: wp.array(dtype=wp.vec3i), k: int, lvl: wp.vec3i, i: int, j: int, face: int) -> wp.vec3i:
        last = lvl[1] - 1
        if i >= 0 and i <= last and j >= 0 and j <= last:
            return wp.vec3i(face, i, j)
        if wp.static(not seamless):
            return wp.vec3i(face, wp.clamp(i, 0, last), wp.clamp(j, 0, last))
        return off_face_site(lvl[1], i, j, face)

    @wp.func
    def fetch(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, lvl: wp.vec3i, i: int, j: int, face: int
    ) -> V4:
        last = lvl[1] - 1
        # On the face (most texels) the level entry is the one in hand: no second level-table read.
        if i >= 0 and i <= last and j >= 0 and j <= last:
            return texels[texel_address(lvl, i, j)]
        at = site(levels, k, lvl, i, j, face)
        return texels[texel_address(levels[6 * k + at[0]], at[1], at[2])]

    return SimpleNamespace(level_entry=level_entry, site=site, fetch=fetch)


@kernel_factory
def cube_ewa_kernel(seamless: bool, precision: str, with_stats: bool) -> Any:
    """The cube EWA lookup kernel.

    ``sample_cube_ewa(tex, params, dirs, ddx, ddy, out, start)`` (records: kernels/args.py): dirs and
    their derivatives (N vec3); reads params.max_texels. Writes out.color, and out.lod, out.probes,
    out.texels, out.levels, out.coarser with stats. The zero direction returns zeros, reads nothing
    and reports λ = 0, 0 probes and 0 levels.
    """
    F = Precision(precision).warp
    args = lookup_args(F)
    fn = cube_funcs(F)
    V2, V4 = vector_types(F)
    # Clamping "wraps" only pick ewa_box's coordinate reduction: a no-op for face coordinates in [0, 1].
    ewa_box = make_ewa_box(F, Wrap.CLAMP_TO_EDGE, Wrap.CLAMP_TO_EDGE)
    source = make_cube_ewa_source(F, seamless)
    ewa_lookup = make_ewa_filter(F, ewa_box, source.level_entry, source.fetch, int).ewa_lookup
    write_stats = make_stats_writer(F, with_stats, EWA_STATS)

    @wp.kernel(enable_backward=False, module="unique")
    def sample_cube_ewa(
        tex: args.MipStorage,
        params: args.SamplerParams,
        dirs: wp.array(dtype=fn.vec3),
        ddx: wp.array(dtype=fn.vec3),
        ddy: wp.array(dtype=fn.vec3),
        out: args.LookupOutputs,
        start: int,
    ):
        tid = wp.tid() + start
        d = dirs[tid]
        face = fn.cube_face(d)
        c = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        lam = F(0.0)
        probes = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        n = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        nl = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        pushed = int(0)  # noqa: UP018 (Warp: a mutable int variable)
        if face >= 0:
            s, t, ama = fn.face_st(face, d)
            # Non-finite directions are rejected at the boundary; here they read nothing either.
            if wp.isfinite(s) and wp.isfinite(t):
                sz = params.size
                ax, ay = fn.face_texel_axes(face, d, ddx[tid], ddy[tid], sz)
                c, lam, n, nl, pushed = ewa_lookup(tex.texels, tex.levels, tex.q, s, t, ax, ay, sz, params.lod,
                                                   params.max_texels, face)  # fmt: skip
                probes = 1
        out.color[tid] = c
        write_stats(out, tid, lam, probes, n, nl, pushed)

    return sample_cube_ewa
