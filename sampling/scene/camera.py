"""The pinhole camera: view matrix (gluLookAt convention), projection, and primary-ray setup."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from sampling.scene import _checks

# |forward x up| below this (both unit) means "up parallel to the view direction": the roll is undefined.
_PARALLEL_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Camera:
    """A pinhole camera looking from ``position`` at ``look_at``.

    Pixel (x, y) (x right, y = image row, downward; centres at x + 1/2, y + 1/2 as in GL window
    coordinates, flipped vertically) looks along d = f + (x + 1/2 - W/2) rs + (y + 1/2 - H/2) ds, with
    f the unit view direction, rs = s 2 tan(fov_y/2)/H and ds = -u 2 tan(fov_y/2)/H (square pixels;
    s and u the camera's right and true-up axes as in gluLookAt).

    Attributes:
        position: eye position (world units).
        look_at: a point the camera looks at (not equal to ``position``).
        up: approximate up direction (not parallel to the view direction).
        fov_y: vertical field of view in degrees, in (0, 180).
        resolution: (width, height) in pixels.
    """

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 45.0
    resolution: tuple[int, int] = (512, 512)

    def __post_init__(self) -> None:
        position = _checks.vector("position", self.position)
        look_at = _checks.vector("look_at", self.look_at)
        up = _checks.nonzero_vector("up", self.up)
        fov_y = _checks.number("fov_y", self.fov_y)
        if not 0.0 < fov_y < 180.0:
            raise ValueError(f"fov_y: must be in (0, 180) degrees, got {fov_y}")
        res = self.resolution
        if isinstance(res, (str, bytes)) or not hasattr(res, "__len__") or len(res) != 2:
            raise ValueError(f"resolution: expected [width, height], got {res!r}")
        resolution = (_checks.positive_int("resolution[0]", res[0]), _checks.positive_int("resolution[1]", res[1]))
        view = np.subtract(look_at, position)
        if not np.linalg.norm(view) > 0.0:
            raise ValueError("look_at: must differ from position (the view direction is undefined)")
        f = view / np.linalg.norm(view)
        if np.linalg.norm(np.cross(f, up / np.linalg.norm(up))) < _PARALLEL_TOLERANCE:
            raise ValueError(f"up: {_checks.fmt(up)} is parallel to the view direction {_checks.fmt(f)}")
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "look_at", look_at)
        object.__setattr__(self, "up", tuple(float(c) for c in up))
        object.__setattr__(self, "fov_y", fov_y)
        object.__setattr__(self, "resolution", resolution)

    @property
    def width(self) -> int:
        """Image width in pixels."""
        return self.resolution[0]

    @property
    def height(self) -> int:
        """Image height in pixels."""
        return self.resolution[1]

    def with_resolution(self, width: int, height: int) -> Camera:
        """The same camera rendering ``width`` x ``height`` pixels (same vertical field of view)."""
        return dataclasses.replace(self, resolution=(width, height))

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, u, f): unit right, true up and view direction in world space (float64)."""
        f = np.subtract(self.look_at, self.position)
        f = f / np.linalg.norm(f)
        s = np.cross(f, self.up)
        s = s / np.linalg.norm(s)
        return s, np.cross(s, f), f

    def view_matrix(self) -> np.ndarray:
        """V, world to eye space (4x4 float64), as gluLookAt builds it: the eye looks down -z."""
        s, u, f = self.basis()
        e = np.asarray(self.position)
        v = np.eye(4)
        v[0, :3], v[1, :3], v[2, :3] = s, u, -f
        v[:3, 3] = -v[:3, :3] @ e
        return v

    def inverse_view_matrix(self) -> np.ndarray:
        """V^-1, eye to world space (4x4 float64): the rotation transposed, then the eye position."""
        v = self.view_matrix()
        inv = np.eye(4)
        inv[:3, :3] = v[:3, :3].T
        inv[:3, 3] = self.position
        return inv

    def projection_matrix(self, near: float = 0.01, far: float = 1000.0) -> np.ndarray:
        """The gluPerspective projection for this field of view and aspect ratio (4x4 float64)."""
        if not 0.0 < near < far:
            raise ValueError(f"near, far: need 0 < near < far, got {near}, {far}")
        cot = 1.0 / math.tan(math.radians(self.fov_y) / 2.0)
        aspect = self.width / self.height
        p = np.zeros((4, 4))
        p[0, 0], p[1, 1] = cot / aspect, cot
        p[2, 2], p[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
        p[3, 2] = -1.0
        return p

    def pixel_steps(self) -> tuple[np.ndarray, np.ndarray]:
        """(rs, ds): world-space image-plane steps of one pixel right and one pixel down (at distance 1)."""
        s, u, _ = self.basis()
        step = 2.0 * math.tan(math.radians(self.fov_y) / 2.0) / self.height
        return s * step, -u * step
