"""Spherical environment parameterisations: latitude-longitude and sphere maps, and texel solid angles.

Conventions (docs/cubemaps.md):

* Lat-long (equirectangular) image (H, W): u = 1/2 + atan2(x, −z)/(2π), v = acos(y/|d|)/π, so row 0
  is the zenith (+Y), the image centre looks along −Z (GL's default view direction) and u grows
  toward +X. Inverse: θ = πv, φ = 2π(u − 1/2), d = (sin θ sin φ, cos θ, −sin θ cos φ).
* Sphere map (GL_SPHERE_MAP): m = 2·sqrt(rx² + ry² + (rz + 1)²), s = rx/m + 1/2, t = ry/m + 1/2 for the
  unit direction r; the centre is +Z, the whole rim is −Z. The inverse (disc point p = (2s−1, 2t−1),
  pz = sqrt(1 − |p|²)) is r = (2·pz·px, 2·pz·py, 2·pz² − 1). The map is Lambert's azimuthal equal-area
  projection: dΩ = 4 dA on the unit disc, so every texel inside the disc has the same solid angle.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np

from sampling._validate import matching_shape, positive_int
from sampling.environment.cube_faces import check_directions
from sampling.environment.hdr_files import EXR_SUFFIXES, HDR_SUFFIXES, read_hdr
from sampling.sample import sample
from sampling.sample_cube import sample_cube
from sampling.sampler import Filter, Sampler
from sampling.texture import Texture

TWO_PI = 2.0 * np.pi


# --- lat-long -------------------------------------------------------------------------------------------


def latlong_to_direction(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit direction (float64, u.shape + (3,)) of lat-long coordinates (u, v)."""
    theta = np.pi * np.asarray(v, np.float64)
    phi = TWO_PI * (np.asarray(u, np.float64) - 0.5)
    st = np.sin(theta)
    return np.stack([st * np.sin(phi), np.cos(theta), -st * np.cos(phi)], -1)


def direction_to_latlong(
    d: np.ndarray, dd: tuple[np.ndarray, ...] = ()
) -> tuple[np.ndarray, list[np.ndarray]]:
    """(u, v) of directions d (..., 3) and the (du, dv) each derivative in ``dd`` causes.

    The derivative is the analytic one (atan2's, not a difference), so it stays small across the
    u = 0/1 seam; at the poles, where u is singular, du is 0 and dv is the angular rate |dd⊥|/π.
    """
    d = np.asarray(d, np.float64)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    r2 = x * x + z * z
    n = np.sqrt(r2 + y * y)
    u = 0.5 + np.arctan2(x, -z) / TWO_PI
    v = np.arccos(np.clip(y / np.where(n > 0, n, 1.0), -1.0, 1.0)) / np.pi
    derivs = []
    safe_r2 = np.where(r2 > 0, r2, 1.0)
    safe_n2 = np.where(n > 0, n * n, 1.0)
    for g in dd:
        g = np.asarray(g, np.float64)
        du = np.where(r2 > 0, (-z * g[..., 0] + x * g[..., 2]) / safe_r2, 0.0) / TWO_PI
        # dθ = (y (d·g)/|d|² − gy) / sqrt(x² + z²)
        dot = np.sum(d * g, -1)
        perp = np.linalg.norm(g - d * (dot / safe_n2)[..., None], axis=-1) / np.where(n > 0, n, 1.0)
        dv = np.where(r2 > 0, (y * dot / safe_n2 - g[..., 1]) / np.sqrt(safe_r2), perp) / np.pi
        derivs.append(np.stack([du, dv], -1))
    return np.stack([u, v], -1), derivs


# --- sphere map -----------------------------------------------------------------------------------------


def sphere_to_direction(s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Unit direction of sphere-map coordinates (points outside the disc are pushed onto the rim)."""
    px = 2.0 * np.asarray(s, np.float64) - 1.0
    py = 2.0 * np.asarray(t, np.float64) - 1.0
    rho2 = px * px + py * py
    scale = np.where(rho2 > 1.0, 1.0 / np.sqrt(np.where(rho2 > 0, rho2, 1.0)), 1.0)
    px, py = px * scale, py * scale
    pz = np.sqrt(np.maximum(0.0, 1.0 - px * px - py * py))
    return np.stack([2 * pz * px, 2 * pz * py, 2 * pz * pz - 1.0], -1)


def direction_to_sphere(
    d: np.ndarray, dd: tuple[np.ndarray, ...] = ()
) -> tuple[np.ndarray, list[np.ndarray]]:
    """(s, t) of directions d (..., 3) and the (ds, dt) each derivative in ``dd`` causes.

    With k = sqrt(2(1 + uz)) for the unit direction u: s = ux/(2k) + 1/2, t = uy/(2k) + 1/2, and
    ds = dux/(2k) − ux·duz/(2k³) (likewise t). The antipode of the centre (u = −Z, m = 0) maps to
    (1, 1/2), a point of the rim, with zero derivatives.
    """
    d = np.asarray(d, np.float64)
    n = np.linalg.norm(d, axis=-1)
    safe_n = np.where(n > 0, n, 1.0)
    u = d / safe_n[..., None]
    k = np.sqrt(np.maximum(0.0, 2.0 * (1.0 + u[..., 2])))
    ok = k > 1e-12
    sk = np.where(ok, k, 1.0)
    st = np.stack([np.where(ok, u[..., 0] / (2 * sk) + 0.5, 1.0), np.where(ok, u[..., 1] / (2 * sk) + 0.5, 0.5)], -1)
    derivs = []
    for g in dd:
        g = np.asarray(g, np.float64)
        du = (g - u * np.sum(u * g, -1)[..., None]) / safe_n[..., None]
        ds = du[..., 0] / (2 * sk) - u[..., 0] * du[..., 2] / (2 * sk**3)
        dt = du[..., 1] / (2 * sk) - u[..., 1] * du[..., 2] / (2 * sk**3)
        derivs.append(np.where(ok[..., None], np.stack([ds, dt], -1), 0.0))
    return st, derivs


# --- texel solid angles ---------------------------------------------------------------------------------


def _cube_area(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))


def _disc_quadrant_area(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Signed area of the unit disc inside [0, x] x [0, y] (exact)."""
    sx, sy = np.sign(x), np.sign(y)
    xm, ym = np.minimum(np.abs(x), 1.0), np.minimum(np.abs(y), 1.0)
    xc = np.minimum(np.sqrt(np.maximum(0.0, 1.0 - ym * ym)), xm)  # up to xc the disc is taller than ym

    def prim(a: np.ndarray) -> np.ndarray:  # ∫0^a sqrt(1 − x²) dx
        return 0.5 * (a * np.sqrt(np.maximum(0.0, 1.0 - a * a)) + np.arcsin(a))

    return sx * sy * (ym * xc + prim(xm) - prim(xc))


def texel_solid_angles(size: int | tuple[int, int], kind: str = "cube") -> np.ndarray:
    """Exact solid angle (steradians, float64) of every texel of an environment map.

    Args:
        size: cube face size S, sphere-map size S, or lat-long (W, H) (an int H means W = 2H).
        kind: ``"cube"`` → (6, S, S): Ω = A(x0,y0) − A(x0,y1) − A(x1,y0) + A(x1,y1) with
            A(x, y) = atan2(xy, sqrt(x² + y² + 1)) over the texel's face-coordinate square;
            ``"latlong"`` → (H, W): Ω = (2π/W)(cos θj − cos θj+1); ``"sphere"`` → (S, S): 4 × the
            area of the texel inside the unit disc (0 outside). Each map sums to 4π.
    """
    if isinstance(size, (tuple, list)) and kind == "latlong":
        if len(size) != 2:
            raise ValueError(f"size: expected (W, H), got {size!r}")
        w, h = positive_int(size[0], "size"), positive_int(size[1], "size")
    else:
        s = positive_int(size, "size")  # 0 divided by zero; 2.5 was truncated silently
        w, h = 2 * s, s
    if kind == "latlong":
        c = np.cos(np.pi * np.arange(h + 1) / h)
        return np.broadcast_to(((c[:-1] - c[1:]) * (TWO_PI / w))[:, None], (h, w)).copy()
    if kind in ("cube", "sphere"):  # both integrate an area function A over each texel's square
        e = 2.0 * np.arange(s + 1) / s - 1.0
        x0, x1, y0, y1 = e[None, :-1], e[None, 1:], e[:-1, None], e[1:, None]
        a = _cube_area if kind == "cube" else _disc_quadrant_area
        omega = a(x1, y1) - a(x0, y1) - a(x1, y0) + a(x0, y0)
        return np.broadcast_to(omega, (6, s, s)).copy() if kind == "cube" else np.maximum(0.0, 4.0 * omega)
    raise ValueError(f"kind: expected one of 'cube', 'latlong', 'sphere', got {kind!r}")


def solid_angle_ratio(omega: np.ndarray, min_fraction: float = 0.0) -> float:
    """Max/min texel solid angle over the texels with Ω > min_fraction·max(Ω).

    ``min_fraction=0`` counts every texel that covers any direction; for a sphere map the rim texels
    the disc only grazes make that ratio meaningless, and ``min_fraction=1 - 1e-9`` (fully covered
    texels) shows the map is equal-area (ratio 1).
    """
    o = np.asarray(omega)
    o = o[o > min_fraction * o.max()]
    return float(o.max() / o.min())


# --- maps and lookups -----------------------------------------------------------------------------------


def latlong_texel_footprints(width: int, height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel-centre directions of a lat-long image (H, W, 3) and their change over one pixel in x and y."""
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(height) + 0.5) / height
    uu, vv = np.meshgrid(u, v)
    theta, phi = np.pi * vv, TWO_PI * (uu - 0.5)
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    d = np.stack([st * sp, ct, -st * cp], -1)
    d_du = TWO_PI * np.stack([st * cp, np.zeros_like(st), st * sp], -1)
    d_dv = np.pi * np.stack([ct * sp, -st, -ct * cp], -1)
    return d, d_du / width, d_dv / height


class _EnvImage:
    """An environment stored as one 2D texture (lat-long or sphere map), with its fixed wrap modes."""

    wrap_u = "clamp_to_edge"
    wrap_v = "clamp_to_edge"

    def __init__(self, image: object, *, name: str = ""):
        if isinstance(image, Texture):
            self.texture = image
        elif isinstance(image, np.ndarray):
            self.texture = Texture(image, name=name)
        elif not isinstance(image, (str, os.PathLike)):
            raise TypeError(f"image: expected an array, a Texture or a path, got {type(image).__name__}")
        elif os.path.splitext(os.fspath(image))[1].lower() in HDR_SUFFIXES + EXR_SUFFIXES:
            self.texture = Texture(read_hdr(image), name=name or os.path.basename(os.fspath(image)))
        else:
            self.texture = Texture.from_file(image)
        self.name = name or self.texture.name

    def sampler_for(self, sampler: object):
        """``sampler`` (default trilinear) with this map's wrap modes."""
        base = Sampler() if sampler is None else sampler
        if not isinstance(base, Sampler):
            raise TypeError(f"sampler: expected sampling.Sampler, got {type(base).__name__}")
        return dataclasses.replace(base, wrap_u=self.wrap_u, wrap_v=self.wrap_v)


class LatLongMap(_EnvImage):
    """A latitude-longitude environment (H, W, C): u wraps (repeat), v clamps at the poles."""

    wrap_u = "repeat"


class SphereMap(_EnvImage):
    """A GL sphere map (S, S, C); texels outside the unit disc are never the nearest to a direction."""


def _project_scaled(project, d: np.ndarray, derivs: tuple) -> tuple[np.ndarray, list[np.ndarray]]:
    """``project(d, derivs)`` for directions of any length, as the cube path does it.

    |d|² overflows float64 from |d| ~ 1e154 and underflows below ~1e-154 (another direction's
    colour): d is divided by its largest component first, and each derivative by its own (the
    projected derivative is linear in g and of degree −1 in d, so the ratio is applied last).
    ∂(u, v) longer than ``FACE_DERIVATIVE_MAX`` per pixel (a tiny direction with an ordinary
    derivative) is scaled down to it, its direction kept: λ is past the last level either way.
    """
    from sampling.kernels.cube import FACE_DERIVATIVE_MAX

    m = np.max(np.abs(d), axis=-1, keepdims=True)
    m = np.where(m > 0, m, 1.0)
    unit, ratios = [], []
    for g in derivs:
        mg = np.max(np.abs(g), axis=-1, keepdims=True)
        unit.append(g / np.where(mg > 0, mg, 1.0))
        with np.errstate(over="ignore"):
            ratios.append(mg / m)
    uv, duv = project(d / m, tuple(unit))
    scaled = []
    for dv, ratio in zip(duv, ratios, strict=True):
        length = np.linalg.norm(dv, axis=-1, keepdims=True)
        safe = np.where(length > 0, length, 1.0)
        with np.errstate(over="ignore", invalid="ignore"):
            factor = np.where(length * ratio > FACE_DERIVATIVE_MAX, FACE_DERIVATIVE_MAX / safe, ratio)
            scaled.append(np.where(length > 0, dv * factor, 0.0))
    return uv, scaled


def _sample_env(env: _EnvImage, project, sampler, direction, ddir_dx, ddir_dy, lod, stats, precision, device):
    d = check_directions(direction, "direction")
    if (ddir_dx is None) != (ddir_dy is None):
        raise ValueError("ddir_dx, ddir_dy: give both derivatives or neither")
    if ddir_dx is not None and lod is not None:
        raise ValueError("lod: give either lod or the derivatives ddir_dx/ddir_dy, not both")
    derivs = ()
    if ddir_dx is not None:
        derivs = (check_directions(ddir_dx, "ddir_dx"), check_directions(ddir_dy, "ddir_dy"))
        for g, name in zip(derivs, ("ddir_dx", "ddir_dy"), strict=True):
            matching_shape(g, name, d.shape, "direction")
    zero = ~np.any(d != 0, axis=-1)
    env_sampler = env.sampler_for(sampler)
    if not derivs and env_sampler.min_filter in (Filter.EWA, Filter.SAT):
        name = env_sampler.min_filter.name.lower()
        raise ValueError(f"ddir_dx: min_filter={name!r} needs the derivatives ddir_dx, ddir_dy")
    uv, duv = _project_scaled(project, np.where(zero[..., None], 1.0, d), derivs)
    res = sample(env.texture, env_sampler, uv, *duv, lod=lod, stats=stats, precision=precision, device=device)
    colours = res[0] if stats else res
    colours[zero] = 0.0
    return res


def _env_lookup(kind: type[_EnvImage], project, name: str, doc: str):
    """The public lookup ``name`` of maps of class ``kind``, projecting directions with ``project``."""

    def lookup(env, sampler, direction, ddir_dx=None, ddir_dy=None, *, lod=None, stats=False, precision="float32",
               device="cpu"):  # fmt: skip
        if not isinstance(env, kind):
            raise TypeError(f"env: expected sampling.{kind.__name__}, got {type(env).__name__}")
        return _sample_env(env, project, sampler, direction, ddir_dx, ddir_dy, lod, stats, precision, device)

    lookup.__name__ = lookup.__qualname__ = name
    lookup.__doc__ = doc
    return lookup


sample_latlong = _env_lookup(LatLongMap, direction_to_latlong, "sample_latlong", """Look up a lat-long map.

    Same arguments and results as :func:`sample_cube`. The direction and its derivatives become (u, v)
    and ∂(u, v) analytically (``direction_to_latlong``), then the 2D path filters, so every filter of
    :func:`sampling.sample` applies. The zero vector returns zeros.
    """)
sample_sphere = _env_lookup(SphereMap, direction_to_sphere, "sample_sphere", """Look up a sphere map.

    As :func:`sample_latlong`, through ``direction_to_sphere``.
    """)


def sphere_map_from_cube(cube, size: int, *, sampler=None) -> SphereMap:
    """Resample a CubeMap into a size x size sphere map (trilinear, one-texel footprints)."""
    c = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(c, c)
    h = 0.5 / size
    d = sphere_to_direction(s, t)
    dx = sphere_to_direction(s + h, t) - sphere_to_direction(s - h, t)
    dy = sphere_to_direction(s, t + h) - sphere_to_direction(s, t - h)
    return SphereMap(np.asarray(sample_cube(cube, sampler, d, dx, dy), np.float32), name=f"{cube.name}[sphere]")


def latlong_from_cube(cube, width: int, height: int | None = None, *, sampler=None) -> LatLongMap:
    """Resample a CubeMap into a lat-long map (height defaults to width/2)."""
    return LatLongMap(cube.to_equirect(width, height, sampler=sampler), name=f"{cube.name}[latlong]")
