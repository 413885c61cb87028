"""Cube-map texel access: the texels a face texel is (seamless or clamped), their fetch, level filters, probe.

Texel storage: the flat vec4 array of docs/architecture.md; the level table has 6 entries per level, entry
6k + f = (offset, S_k, S_k) of face f at level k.

Seamless (ARB_seamless_cube_map, GL 4.6 §8.14.2.1): a bilinear tap that falls one texel off a face
is read from the adjacent face (``seamless_address``); at a corner, where two indices are off, the
missing texel is the mean of the three that exist. Not seamless: taps clamp to the face edge.

The per-probe function ``cube_probe(texels, levels, q, s, t, lam, face, 0)`` is what the cube lookups
(kernels/cube_sample.py) call: once for GL's filters, N times along the footprint's axis for the
anisotropic kernel, each probe re-selecting its face when it leaves the centre's.
"""

import functools
from typing import Any

import warp as wp

from sampling.kernels.cube import cube_funcs
from sampling.kernels.cubic import make_cube_cubic_level_filter
from sampling.kernels.gl_filter import make_mip_filter
from sampling.kernels.texel import make_coord_func, texel_address, vector_types
from sampling.kernels.types import (
    CubeCorner,
    Filter,
)


@functools.cache
def make_cube_sites(seamless: bool, corner: str = "mean", reach: int = 1) -> Any:
    """``cube_sites(levels, k, face, i, j) -> (n, a0, a1, a2)``: the texels texel (i, j) of a face reads.

    For i, j in [−reach, S − 1 + reach] (clamped there first): n = 1 texel (face, i, j) ``a0`` in the
    face, across an edge, or clamped to the face without ``seamless``; at a corner of a seamless
    lookup n = 3 (``corner="mean"``: the texel clamped into the face and the two across its edges
    with the other index clamped, GL's mean) or n = 1 (``"across_s"``, the texel across the s edge
    with t clamped: softpipe's get_texel_cube_seamless). ``reach`` 1 is the bilinear footprint's;
    ``reach`` 2 (the 4x4 cubic footprint) reads a tap d texels over an edge d − 1 texels into the
    unfolded neighbour (``unfolded_address``, kernels/cube.py). The lookups' fetch and the texel
    traces both address through here.
    """
    fn = cube_funcs(wp.float32)
    across = fn.seamless_address if reach == 1 else fn.unfolded_address

    if not seamless:

        @wp.func
        def cube_sites(levels: wp.array(dtype=wp.vec3i), k: int, face: int, i: int, j: int):
            size = levels[6 * k + face][1]
            a = wp.vec3i(face, wp.clamp(i, 0, size - 1), wp.clamp(j, 0, size - 1))
            return 1, a, a, a

        return cube_sites

    @wp.func
    def cube_sites(levels: wp.array(dtype=wp.vec3i), k: int, face: int, i: int, j: int):
        size = levels[6 * k + face][1]
        ii = wp.clamp(i, -reach, size - 1 + reach)
        jj = wp.clamp(j, -reach, size - 1 + reach)
        ci = wp.clamp(ii, 0, size - 1)
        cj = wp.clamp(jj, 0, size - 1)
        off_i = ii != ci
        off_j = jj != cj
        if off_i and off_j:
            if wp.static(corner == CubeCorner.ACROSS_S):
                a = across(face, ii, cj, size)
                return 1, a, a, a
            across_s = across(face, ii, cj, size)
            return 3, wp.vec3i(face, ci, cj), across_s, across(face, ci, jj, size)
        if off_i or off_j:
            a = across(face, ii, jj, size)
            return 1, a, a, a
        a = wp.vec3i(face, ii, jj)
        return 1, a, a, a

    return cube_sites


@functools.cache
def make_cube_fetch(F: Any, seamless: bool, corner: str = "mean", reach: int = 1) -> Any:
    """``cube_fetch(texels, levels, k, face, i, j) -> vec4`` for i, j in [−reach, S − 1 + reach]: the mean of its sites.

    The sites are :func:`make_cube_sites`'s (one texel, or a seamless corner's three).
    """
    V4 = vector_types(F)[1]
    sites = make_cube_sites(seamless, corner, reach)
    # Formed here: Warp evaluates ``1.0 / 3.0`` in a kernel body in float32, 1e-8 off in float64 lookups.
    third = 1.0 / 3.0

    @wp.func
    def read(texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, a: wp.vec3i) -> V4:
        return texels[texel_address(levels[6 * k + a[0]], a[1], a[2])]

    # Out of line: the edge path is rare, and inlined four times into every level filter it made the
    # common in-face path of a seamless lookup 15 % slower than a clamped one (docs/performance.md).
    @wp.func(inline=False)
    def cube_fetch(
        texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, face: int, i: int, j: int
    ) -> V4:
        n, a0, a1, a2 = sites(levels, k, face, i, j)
        if n == 3:
            return (read(texels, levels, k, a0) + read(texels, levels, k, a1) + read(texels, levels, k, a2)) * F(
                third)  # fmt: skip
        return read(texels, levels, k, a0)

    return cube_fetch


@functools.cache
def make_cube_level_filter(F: Any, linear: bool, seamless: bool, corner: str = "mean") -> Any:
    """``level_filter(texels, levels, k, s, t, face) -> (color, texels_read)`` within level k of one face."""
    fetch = make_cube_fetch(F, seamless, corner)
    texel_coord = make_coord_func(F)
    V4 = vector_types(F)[1]

    if linear:

        @wp.func
        def level_filter(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, face: int
        ):
            lvl = levels[6 * k + face]
            size = lvl[1]
            i0, a = texel_coord(s, size, F(0.5))
            j0, b = texel_coord(t, size, F(0.5))
            one = F(1.0)
            w00 = (one - a) * (one - b)
            w10 = a * (one - b)
            w01 = (one - a) * b
            w11 = a * b
            if i0 >= 0 and j0 >= 0 and i0 + 1 < size and j0 + 1 < size:
                # Inside the face (the common case): no edge logic, one table read.
                c = w00 * texels[texel_address(lvl, i0, j0)] + w10 * texels[texel_address(lvl, i0 + 1, j0)]
                c = c + w01 * texels[texel_address(lvl, i0, j0 + 1)] + w11 * texels[texel_address(lvl, i0 + 1, j0 + 1)]
                return c, 4
            c = w00 * fetch(texels, levels, k, face, i0, j0)
            c = c + w10 * fetch(texels, levels, k, face, i0 + 1, j0)
            c = c + w01 * fetch(texels, levels, k, face, i0, j0 + 1)
            c = c + w11 * fetch(texels, levels, k, face, i0 + 1, j0 + 1)
            return c, 4

    else:

        @wp.func
        def level_filter(
            texels: wp.array(dtype=V4), levels: wp.array(dtype=wp.vec3i), k: int, s: F, t: F, face: int
        ):
            lvl = levels[6 * k + face]
            size = lvl[1]
            i, a = texel_coord(s, size, F(0.0))
            j, b = texel_coord(t, size, F(0.0))
            # s = 1 gives i = S: the face's last texel (a cube face always clamps NEAREST to itself).
            i = wp.min(i, size - 1)
            j = wp.min(j, size - 1)
            if i >= 0 and j >= 0:
                # On the face (every s, t in [0, 1], as face_st gives): the texel itself, one table read.
                return texels[texel_address(lvl, i, j)], 1
            return fetch(texels, levels, k, face, i, j), 1

    return level_filter


def make_cube_texel_filter(F: Any, f: Filter, seamless: bool, corner: str = "mean") -> Any:
    """The within-level filter of ``f`` on a face: 4x4 cubic (kernels/cubic.py), or GL's NEAREST / LINEAR."""
    if f.texel_filter_is_cubic:
        return make_cube_cubic_level_filter(F, f.is_bspline, make_cube_fetch(F, seamless, corner, 2))
    return make_cube_level_filter(F, f.texel_filter_is_linear, seamless, corner)


def make_cube_probe(F: Any, min_filter: Filter, mag_filter: Filter, seamless: bool, corner: str = "mean") -> Any:
    """``cube_probe(texels, levels, q, s, t, lam, face, 0) -> (color, texels, levels_touched)``: one GL probe.

    The 2D path's level choice and blend (``make_mip_filter`` in kernels/gl_filter.py, GL's knobs)
    over the face's level filters: magnification (λ <= 0) filters level 0 with ``mag_filter``,
    minification reads the levels §8.14.3 chooses with ``min_filter``.
    """
    mag = make_cube_texel_filter(F, mag_filter, seamless, corner)
    minf = make_cube_texel_filter(F, min_filter, seamless, corner)
    return make_mip_filter(F, min_filter, mag, minf, int)
