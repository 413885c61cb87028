"""A lookup's arguments checked once, at the boundary, and held as arrays of the kernel's precision.

Every check names the argument it is about (sampling._validate); the same checks run whatever filter
or profile the lookup then takes, so no path can skip one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling.environment.cube_faces import check_directions
from sampling.kernels.types import Precision


@dataclass
class LookupInputs:
    """The checked arguments of one lookup.

    Attributes:
        coords: (N, 2) uv or (N, 3) directions.
        dx: (N, 2 | 3) derivatives along x, or None (no derivatives).
        dy: (N, 2 | 3) derivatives along y, or None.
        lod: explicit λbase (textureLod; zeros(1) when none was given): one value or N.
        lod_stride: 0 when ``lod`` is one value for every sample, else 1.
        shape: the sample grid's shape (the coordinates' without the last axis).
        precision: the kernel arithmetic.
        device: the Warp device.
        stats: whether the caller asked for a SampleStats.
    """

    coords: np.ndarray
    dx: np.ndarray | None
    dy: np.ndarray | None
    lod: np.ndarray
    lod_stride: int
    shape: tuple
    precision: Precision
    device: object
    stats: bool

    @property
    def n(self) -> int:
        """The number of samples."""
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def grads(self) -> bool:
        """True for a textureGrad lookup (derivatives given)."""
        return self.dx is not None


def _common(precision, stats, device, dx, dy, lod, dnames: tuple[str, str]) -> Precision:
    """The checks every lookup shares; returns the precision."""
    _validate.choice(precision, "precision", tuple(p.value for p in Precision))
    if (dx is None) != (dy is None):
        raise ValueError(f"{dnames[0]}, {dnames[1]}: give both derivatives or neither")
    if dx is not None and lod is not None:
        raise ValueError(f"lod: give either lod or the derivatives {dnames[0]}/{dnames[1]}, not both")
    _validate.flag(stats, "stats")
    _validate.warp_device(device)
    return Precision(precision)


def explicit_lod(lod, shape: tuple, what: str, dtype: type) -> tuple[np.ndarray, int]:
    """λbase from textureLod's ``lod`` (None: 0) and its stride: 0 for a scalar, 1 for one per sample.

    Raises:
        ValueError: non-finite values, or an array whose shape is not ``shape`` (named ``what``).
    """
    if lod is None:
        return np.zeros(1, dtype=dtype), 0
    lam = _validate.coordinate_array(lod, "lod", last_dim=None, dtype=dtype)
    if lam.ndim == 0:
        return lam.reshape(1), 0
    _validate.matching_shape(lam, "lod", shape, what)
    return lam.reshape(-1), 1


def texture_inputs(texture, uv, duv_dx, duv_dy, lod, stats, precision, device) -> LookupInputs:
    """The checked arguments of ``sampling.sample`` (the texture and sampler types checked there).

    Derivatives must stay finite in texel units (× the texture's size) in the kernel's precision.
    """
    prec = _common(precision, stats, device, duv_dx, duv_dy, lod, ("duv_dx", "duv_dy"))
    dtype = prec.numpy
    uv = _validate.coordinate_array(uv, "uv", last_dim=2, dtype=dtype)
    shape = uv.shape[:-1]
    dx = dy = None
    if duv_dx is not None:
        dx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=dtype)
        dy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=dtype)
        for d, name in ((dx, "duv_dx"), (dy, "duv_dy")):
            _validate.matching_shape(d, name, uv.shape, "uv")
            _validate.texel_scaled(d, name, max(texture.width, texture.height))
        dx, dy = dx.reshape(-1, 2), dy.reshape(-1, 2)
    lam, stride = explicit_lod(lod, shape, "uv without its last axis", dtype)
    return LookupInputs(uv.reshape(-1, 2), dx, dy, lam, stride, shape, prec, device, bool(stats))


def cube_inputs(direction, ddir_dx, ddir_dy, lod, stats, precision, device) -> LookupInputs:
    """The checked arguments of ``sampling.sample_cube`` (cube, sampler and ``seamless`` checked there)."""
    prec = _common(precision, stats, device, ddir_dx, ddir_dy, lod, ("ddir_dx", "ddir_dy"))
    dtype = prec.numpy
    d = check_directions(direction, "direction", dtype)
    shape = d.shape[:-1]
    dx = dy = None
    if ddir_dx is not None:
        dx = check_directions(ddir_dx, "ddir_dx", dtype)
        dy = check_directions(ddir_dy, "ddir_dy", dtype)
        _validate.matching_shape(dx, "ddir_dx", d.shape, "direction")
        _validate.matching_shape(dy, "ddir_dy", d.shape, "direction")
        dx, dy = dx.reshape(-1, 3), dy.reshape(-1, 3)
    lam, stride = explicit_lod(lod, shape, "direction without its last axis", dtype)
    return LookupInputs(d.reshape(-1, 3), dx, dy, lam, stride, shape, prec, device, bool(stats))
