"""Diffuse irradiance kernels: brute-force cosine convolution and order-2 spherical harmonics.

Brute force (the definition): E(n) = Σ_texels max(0, d·n)·L(d)·Ω(d) over every environment texel,
d its centre direction and Ω its exact solid angle. Work ∝ environment texels × normals.

SH (Ramamoorthi & Hanrahan 2001): L_lm = Σ L(d)·Y_lm(d)·Ω(d) for the 9 real harmonics l ≤ 2, then

    E(n) = c1 L22 (x² − y²) + c3 L20 z² + c4 L00 − c5 L20
           + 2 c1 (L2−2 xy + L21 xz + L2−1 yz) + 2 c2 (L11 x + L1−1 y + L10 z)

with c1 = 0.429043, c2 = 0.511664, c3 = 0.743125, c4 = 0.886227, c5 = 0.247708. Coefficients are
stored in the order l² + l + m: L00, L1−1, L10, L11, L2−2, L2−1, L20, L21, L22.
"""

import math
from typing import Any

import warp as wp

from sampling.kernels.types import kernel_factory

# Real SH normalisation constants (l <= 2), Ramamoorthi & Hanrahan 2001 eq. 3, in closed form (the
# paper prints them to 6 digits: 0.282095, 0.488603, 1.092548, 0.315392, 0.546274).
Y00 = 0.5 / math.sqrt(math.pi)
Y1 = math.sqrt(3.0 / (4.0 * math.pi))
Y2 = 0.5 * math.sqrt(15.0 / math.pi)
Y20 = 0.25 * math.sqrt(5.0 / math.pi)
Y22 = 0.25 * math.sqrt(15.0 / math.pi)
# Clamped-cosine convolution Â0 = π, Â1 = 2π/3, Â2 = π/4 folded into the basis (eq. 13): the
# paper's 0.429043, 0.511664, 0.743125, 0.886227, 0.247708, exact to float64 here so that a
# constant environment gives π·L to rounding, not to the 6th digit.
C1 = (math.pi / 4.0) * Y22
C2 = (math.pi / 3.0) * Y1  # the formula's 2·c2 is Â1·Y1
C3 = (math.pi / 4.0) * 3.0 * Y20
C4 = math.pi * Y00
C5 = (math.pi / 4.0) * Y20


@kernel_factory
def brute_kernel(F: Any) -> Any:
    """E(n) for each normal by summing over every environment texel.

    Arguments: radiance (N vec4), dir_omega (N vec4: unit direction xyz, solid angle w), N,
    normals (M vec3, unit), out (M vec4; alpha carries Σ max(0, d·n)Ω, π for a full sphere), start.
    """
    V3 = wp.types.vector(3, F)
    V4 = wp.types.vector(4, F)

    @wp.kernel(enable_backward=False, module="unique")
    def irradiance_brute(
        radiance: wp.array(dtype=V4),
        dir_omega: wp.array(dtype=V4),
        count: int,
        normals: wp.array(dtype=V3),
        out: wp.array(dtype=V4),
        start: int,
    ):
        k = wp.tid() + start
        n = normals[k]
        acc = V4(F(0.0), F(0.0), F(0.0), F(0.0))
        for e in range(count):
            q = dir_omega[e]
            c = q[0] * n[0] + q[1] * n[1] + q[2] * n[2]
            if c > F(0.0):
                w = c * q[3]
                L = radiance[e]
                acc = acc + V4(w * L[0], w * L[1], w * L[2], w)
        out[k] = acc

    return irradiance_brute


@kernel_factory
def sh_project_kernel(F: Any) -> Any:
    """Partial SH projections: thread r sums row r (``width`` texels) into partials[9r .. 9r+8].

    Per-row partials (summed in float64 by the caller) keep the reduction deterministic and
    accurate without atomics. Arguments: radiance (N vec4), dir_omega (N vec4), width,
    partials (9·rows vec4), start.
    """
    V3 = wp.types.vector(3, F)
    V4 = wp.types.vector(4, F)
    V9 = wp.types.vector(9, F)
    M94 = wp.types.matrix(shape=(9, 4), dtype=F)  # row l² + l + m: the partial sum of L_lm

    @wp.func
    def sh_basis(d: V3) -> V9:
        """The 9 real harmonics Y_lm(d), l <= 2, in the order l² + l + m."""
        x = d[0]
        y = d[1]
        z = d[2]
        return V9(F(Y00), F(Y1) * y, F(Y1) * z, F(Y1) * x, F(Y2) * x * y, F(Y2) * y * z,
                  F(Y20) * (F(3.0) * z * z - F(1.0)), F(Y2) * x * z, F(Y22) * (x * x - y * y))  # fmt: skip

    @wp.kernel(enable_backward=False, module="unique")
    def sh_project(
        radiance: wp.array(dtype=V4),
        dir_omega: wp.array(dtype=V4),
        width: int,
        partials: wp.array(dtype=V4),
        start: int,
    ):
        r = wp.tid() + start
        p = M94()
        for i in range(width):
            e = r * width + i
            q = dir_omega[e]
            L = radiance[e] * q[3]
            y = sh_basis(V3(q[0], q[1], q[2]))
            for k in range(9):
                p[k] = p[k] + y[k] * L
        for k in range(9):
            partials[9 * r + k] = p[k]

    return sh_project


@kernel_factory
def sh_eval_kernel(F: Any) -> Any:
    """E(n) per normal from 9 coefficients, the closed form above.

    Arguments: coeffs (9 vec4), normals (M vec3, unit), out, start.
    """
    V3 = wp.types.vector(3, F)
    V4 = wp.types.vector(4, F)

    @wp.kernel(enable_backward=False, module="unique")
    def sh_eval(coeffs: wp.array(dtype=V4), normals: wp.array(dtype=V3), out: wp.array(dtype=V4), start: int):
        k = wp.tid() + start
        L = coeffs
        n = normals[k]
        x = n[0]
        y = n[1]
        z = n[2]
        c1 = F(C1)
        c2 = F(C2)
        e = (c1 * (x * x - y * y)) * L[8] + (F(C3) * z * z - F(C5)) * L[6] + F(C4) * L[0]
        e = e + (F(2.0) * c1) * (x * y * L[4] + x * z * L[7] + y * z * L[5])
        e = e + (F(2.0) * c2) * (x * L[3] + y * L[1] + z * L[2])
        out[k] = e

    return sh_eval
