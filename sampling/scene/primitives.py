"""Scene primitives: each packs itself into one parameter row for the ray-casting kernel.

A new kind needs a dataclass here with ``KIND`` (its id in ``sampling.kernels.surfaces``) and
``pack()``, its ``@wp.func`` pieces in the kernel module, and an entry in ``PRIMITIVE_TYPES`` (the
name a scene file uses); the other kinds are untouched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from sampling.kernels import surfaces
from sampling.scene import _checks


@dataclass(frozen=True)
class UVMapping:
    """The affine map from a primitive's local coordinates (a, b) to texture coordinates.

    uv = Rot(rotation) diag(scale) [a, b] + offset, rotation in degrees (counter-clockwise in uv).
    For planes (a, b) are world distances along the tangent axes, so ``scale`` is texture repeats
    per world unit; for quads and spheres (a, b) span [0, 1] over the surface.
    """

    scale: tuple[float, float] = (1.0, 1.0)
    rotation: float = 0.0
    offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        scale = _checks.vector("scale", self.scale, 2)
        if scale[0] == 0.0 or scale[1] == 0.0:
            raise ValueError(f"scale: both components must be non-zero, got {scale}")
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "rotation", _checks.number("rotation", self.rotation))
        object.__setattr__(self, "offset", _checks.vector("offset", self.offset, 2))

    def matrix(self) -> np.ndarray:
        """The 2x3 matrix M with uv = M [a, b, 1] (float64)."""
        c, s = math.cos(math.radians(self.rotation)), math.sin(math.radians(self.rotation))
        m = np.zeros((2, 3))
        m[:, :2] = np.array([[c, -s], [s, c]]) @ np.diag(self.scale)
        m[:, 2] = self.offset
        return m


def _row(*parts: np.ndarray | float, uv: UVMapping) -> np.ndarray:
    row = np.zeros(surfaces.PARAM_WIDTH)
    flat = np.concatenate([np.atleast_1d(np.asarray(p, dtype=np.float64)) for p in parts])
    row[: flat.size] = flat
    row[10:16] = uv.matrix().ravel()
    return row


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class Plane:
    """An infinite plane through ``point`` with unit ``normal``.

    Local coordinates: a = (P - point).T, b = (P - point).B with T the tangent (``tangent`` projected
    onto the plane, by default world x, or world z when the normal is along x) and B = N x T.
    """

    KIND: ClassVar[int] = surfaces.PLANE
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    material: str
    tangent: tuple[float, float, float] | None = None
    uv: UVMapping = field(default_factory=UVMapping)

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _checks.vector("point", self.point))
        n = _unit(_checks.nonzero_vector("normal", self.normal))
        object.__setattr__(self, "normal", tuple(n))
        if self.tangent is not None:
            t = _checks.nonzero_vector("tangent", self.tangent)
            if np.linalg.norm(t - n * (t @ n)) < 1e-9 * np.linalg.norm(t):
                raise ValueError(f"tangent: {_checks.fmt(t)} is parallel to the normal")
            object.__setattr__(self, "tangent", tuple(t))

    def axes(self) -> tuple[np.ndarray, np.ndarray]:
        """(T, B): the unit tangent axes of the local coordinates."""
        n = np.asarray(self.normal)
        if self.tangent is not None:
            t = np.asarray(self.tangent)
        else:
            t = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        t = _unit(t - n * (t @ n))
        return t, np.cross(n, t)

    def pack(self) -> np.ndarray:
        """The kernel parameter row [p0, e1 = T, e2 = B, -, M]."""
        t, b = self.axes()
        return _row(self.point, t, b, 0.0, uv=self.uv)


@dataclass(frozen=True)
class Quad:
    """A parallelogram {corner + a edge_u + b edge_v : 0 <= a, b <= 1}, normal edge_u x edge_v."""

    KIND: ClassVar[int] = surfaces.QUAD
    corner: tuple[float, float, float]
    edge_u: tuple[float, float, float]
    edge_v: tuple[float, float, float]
    material: str
    uv: UVMapping = field(default_factory=UVMapping)

    def __post_init__(self) -> None:
        object.__setattr__(self, "corner", _checks.vector("corner", self.corner))
        eu = _checks.nonzero_vector("edge_u", self.edge_u)
        ev = _checks.nonzero_vector("edge_v", self.edge_v)
        if np.linalg.norm(np.cross(eu, ev)) <= 1e-9 * np.linalg.norm(eu) * np.linalg.norm(ev):
            raise ValueError(f"edge_v: {_checks.fmt(ev)} is parallel to edge_u {_checks.fmt(eu)} (degenerate quad)")
        object.__setattr__(self, "edge_u", tuple(eu))
        object.__setattr__(self, "edge_v", tuple(ev))

    def pack(self) -> np.ndarray:
        """The kernel parameter row [corner, edge_u, edge_v, -, M]."""
        return _row(self.corner, self.edge_u, self.edge_v, 0.0, uv=self.uv)


@dataclass(frozen=True)
class Sphere:
    """A sphere with a latitude-longitude mapping about ``pole``.

    With n = (P - center)/radius, e_y = pole, e_x = ``meridian`` made orthogonal to the pole and
    e_z = e_x x e_y: u = 1/2 + atan2(-n.e_z, n.e_x)/(2 pi) (the seam u = 0 faces -e_x),
    v = theta/pi with theta the angle from the pole (v = 0 at the pole, as row 0 of an
    equirectangular image).
    """

    KIND: ClassVar[int] = surfaces.SPHERE
    center: tuple[float, float, float]
    radius: float
    material: str
    pole: tuple[float, float, float] = (0.0, 1.0, 0.0)
    meridian: tuple[float, float, float] = (1.0, 0.0, 0.0)
    uv: UVMapping = field(default_factory=UVMapping)

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _checks.vector("center", self.center))
        object.__setattr__(self, "radius", _checks.positive("radius", self.radius))
        pole = _unit(_checks.nonzero_vector("pole", self.pole))
        m = _checks.nonzero_vector("meridian", self.meridian)
        if np.linalg.norm(m - pole * (m @ pole)) < 1e-9 * np.linalg.norm(m):
            raise ValueError(f"meridian: {_checks.fmt(m)} is parallel to the pole")
        object.__setattr__(self, "pole", tuple(pole))
        object.__setattr__(self, "meridian", tuple(m))

    def pack(self) -> np.ndarray:
        """The kernel parameter row [center, radius, e_y, e_x, M]."""
        ey = np.asarray(self.pole)
        m = np.asarray(self.meridian)
        ex = _unit(m - ey * (m @ ey))
        return _row(self.center, self.radius, ey, ex, uv=self.uv)


Primitive = Plane | Quad | Sphere

PRIMITIVE_TYPES: dict[str, type] = {"plane": Plane, "quad": Quad, "sphere": Sphere}
"""Scene-file ``kind`` name -> primitive class."""


def pack_primitives(primitives: list[Primitive]) -> tuple[np.ndarray, np.ndarray]:
    """(kinds int32 (n,), params float64 (n, PARAM_WIDTH)) for the kernel."""
    kinds = np.array([p.KIND for p in primitives], dtype=np.int32)
    params = np.array([p.pack() for p in primitives], dtype=np.float64).reshape(-1, surfaces.PARAM_WIDTH)
    return kinds, params
