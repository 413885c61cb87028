"""Texel-space footprint of a pixel: derivative lengths and the exact ellipse axes.

The Jacobian of (u*W, v*H) with respect to screen (x, y) is J = [[ux, uy], [vx, vy]]; its columns
are the derivative vectors dx = (ux, vx) and dy = (uy, vy). The image of the unit circle of screen
space is the ellipse whose semi-axes are the singular values of J, the square roots of the
eigenvalues of J^T J = [[A, C], [C, B]], A = |dx|^2, B = |dy|^2, C = dx . dy:

    l^2 = (A + B) / 2 +- sqrt(((A - B) / 2)^2 + C^2)

The minor axis is taken as |det J| / major (the product of the singular values is |det J|), which
stays exact when the columns are (nearly) parallel, where the difference above cancels.

Everything is a function of the scalar type F (closure variable), so the same source builds in
float32 and float64.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import numpy as np
import warp as wp

from sampling.kernels.types import kernel_factory

FLT_MAX = float(np.finfo(np.float32).max)  # exactly a float32: survives Warp's float32 closure constants

@functools.cache
def footprint_funcs(F):
    """The ``@wp.func`` pieces for scalar type ``F`` (``wp.float32`` or ``wp.float64``).

    Returns:
        A namespace with ``ellipse_axes(ux, vx, uy, vy)``, which returns
        ``(major, minor, dir_u, dir_v)``: the semi-axis lengths (major >= minor >= 0, in texels) and
        the unit direction of the major axis in texel space. A zero Jacobian gives (0, 0, 1, 0);
        a non-finite entry gives the same zero footprint (callers flag it separately). In float32
        the axes saturate at FLT_MAX (a footprint that large reads the last level anyway).
    """

    @wp.func
    def ellipse_axes(ux: F, vx: F, uy: F, vy: F):
        zero = F(0.0)
        one = F(1.0)
        finite = wp.isfinite(ux) and wp.isfinite(vx) and wp.isfinite(uy) and wp.isfinite(vy)
        # Scale by the largest entry first so that squaring neither overflows nor underflows.
        s = wp.max(wp.max(wp.abs(ux), wp.abs(vx)), wp.max(wp.abs(uy), wp.abs(vy)))
        if (not finite) or s == zero:
            return zero, zero, one, zero
        a = ux / s
        b = vx / s
        c = uy / s
        d = vy / s
        A = a * a + b * b
        B = c * c + d * d
        C = a * c + b * d
        half_sum = F(0.5) * (A + B)
        half_diff = F(0.5) * (A - B)
        root = wp.sqrt(half_diff * half_diff + C * C)
        major = wp.sqrt(half_sum + root)
        minor = wp.abs(a * d - c * b) / major
        # Major-axis direction: eigenvector of J J^T = [[ux^2+uy^2, m12], [m12, vx^2+vy^2]].
        m11 = a * a + c * c
        m22 = b * b + d * d
        m12 = a * b + c * d
        theta = F(0.5) * wp.atan2(F(2.0) * m12, m11 - m22)
        if wp.static(F == wp.float32):
            # The major axis can reach sqrt(2)·FLT_MAX for derivatives the boundary accepts (each
            # component below FLT_MAX texels): saturate there, as a footprint of FLT_MAX texels
            # already reads the last level, instead of returning inf (NaN weights downstream).
            big = wp.float64(FLT_MAX)
            scale = wp.float64(s)
            major_s = F(wp.min(wp.float64(major) * scale, big))
            minor_s = F(wp.min(wp.float64(wp.min(minor, major)) * scale, big))
            return major_s, minor_s, wp.cos(theta), wp.sin(theta)
        return major * s, wp.min(minor, major) * s, wp.cos(theta), wp.sin(theta)

    return SimpleNamespace(ellipse_axes=ellipse_axes)


@kernel_factory
def footprint_kernel(F):
    """Kernel writing every field of :class:`sampling.Footprint` for arrays of derivatives.

    Arguments (in order): duv_dx, duv_dy (vec2 arrays, normalised uv units), width, height (level 0
    size), then the outputs dx, dy (vec2), px, py, major, minor (F), direction (vec2), anisotropy,
    area (F), valid (int32), and the tile start index (for ``parallel_launch``).
    """
    V2 = wp.types.vector(2, F)
    ellipse_axes = footprint_funcs(F).ellipse_axes

    @wp.kernel(enable_backward=False, module="unique")
    def footprint_fields(
        duv_dx: wp.array(dtype=V2),
        duv_dy: wp.array(dtype=V2),
        width: F,
        height: F,
        out_dx: wp.array(dtype=V2),
        out_dy: wp.array(dtype=V2),
        out_px: wp.array(dtype=F),
        out_py: wp.array(dtype=F),
        out_major: wp.array(dtype=F),
        out_minor: wp.array(dtype=F),
        out_direction: wp.array(dtype=V2),
        out_anisotropy: wp.array(dtype=F),
        out_area: wp.array(dtype=F),
        out_valid: wp.array(dtype=wp.int32),
        start: int,
    ):
        i = wp.tid() + start
        ux = duv_dx[i][0] * width
        vx = duv_dx[i][1] * height
        uy = duv_dy[i][0] * width
        vy = duv_dy[i][1] * height
        finite = wp.isfinite(ux) and wp.isfinite(vx) and wp.isfinite(uy) and wp.isfinite(vy)
        zero = F(0.0)
        if not finite:
            ux = zero
            vx = zero
            uy = zero
            vy = zero
        major, minor, cu, cv = ellipse_axes(ux, vx, uy, vy)
        out_dx[i] = V2(ux, vx)
        out_dy[i] = V2(uy, vy)
        out_px[i] = wp.sqrt(ux * ux + vx * vx)
        out_py[i] = wp.sqrt(uy * uy + vy * vy)
        out_major[i] = major
        out_minor[i] = minor
        out_direction[i] = V2(cu, cv)
        ratio = F(1.0)
        if minor > zero:
            ratio = major / minor
        elif major > zero:
            ratio = F(wp.inf)
        out_anisotropy[i] = ratio
        out_area[i] = major * minor
        out_valid[i] = wp.where(finite, 1, 0)

    return footprint_fields
