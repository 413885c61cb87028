"""A lookup's arguments checked once, at the boundary, and held as arrays of the kernel's precision.

Every check names the argument it is about (sampling._validate); the same checks run whatever filter
or profile the lookup then takes, so no path can skip one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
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


def _checked(coords, dx, dy, lod, stats, precision, device, names: tuple[str, str, str],
             size: int | None) -> LookupInputs:  # fmt: skip
    """The checks every lookup shares, in order; ``names``: the coordinates' and derivatives' arguments.

    ``size``: a texture's larger side, for 2D coordinates whose derivatives must stay finite in texel
    units (× the size) in the kernel's precision; None for a cube map's directions.
    """
    cname, xname, yname = names
    _validate.choice(precision, "precision", tuple(p.value for p in Precision))
    if (dx is None) != (dy is None):
        raise ValueError(f"{xname}, {yname}: give both derivatives or neither")
    if dx is not None and lod is not None:
        raise ValueError(f"lod: give either lod or the derivatives {xname}/{yname}, not both")
    _validate.flag(stats, "stats")
    _validate.warp_device(device)
    prec = Precision(precision)
    dim = 3 if size is None else 2
    c = _validate.coordinate_array(coords, cname, last_dim=dim, dtype=prec.numpy)
    shape = c.shape[:-1]
    if dx is not None:
        dx = _validate.coordinate_array(dx, xname, last_dim=dim, dtype=prec.numpy)
        dy = _validate.coordinate_array(dy, yname, last_dim=dim, dtype=prec.numpy)
        for d, name in ((dx, xname), (dy, yname)):
            _validate.matching_shape(d, name, c.shape, cname)
            if size is not None:
                _validate.texel_scaled(d, name, size)
        dx, dy = dx.reshape(-1, dim), dy.reshape(-1, dim)
    lam, stride = explicit_lod(lod, shape, f"{cname} without its last axis", prec.numpy)
    return LookupInputs(c.reshape(-1, dim), dx, dy, lam, stride, shape, prec, device, bool(stats))


def texture_inputs(texture, uv, duv_dx, duv_dy, lod, stats, precision, device) -> LookupInputs:
    """The checked arguments of ``sampling.sample`` (the texture and sampler types checked there)."""
    names = ("uv", "duv_dx", "duv_dy")
    return _checked(uv, duv_dx, duv_dy, lod, stats, precision, device, names, max(texture.width, texture.height))


def cube_inputs(direction, ddir_dx, ddir_dy, lod, stats, precision, device) -> LookupInputs:
    """The checked arguments of ``sampling.sample_cube`` (cube, sampler and ``seamless`` checked there)."""
    names = ("direction", "ddir_dx", "ddir_dy")
    return _checked(direction, ddir_dx, ddir_dy, lod, stats, precision, device, names, None)
