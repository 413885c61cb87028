"""A lookup's arguments checked once, at the boundary, and held as arrays of the kernel's precision.

Every check names the argument it is about (sampling._validate); the same checks run whatever filter
or profile the lookup then takes, so no path can skip one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from sampling import _validate
from sampling._buffers import to_warp
from sampling._interop import NUMPY, ArrayKind, array_kind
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
        device_arrays: the arrays above as Warp arrays, made on first use (:meth:`device_array`) and
            shared by copies of this record (``dataclasses.replace``), so prepared inputs make them once.
        outputs_cache: for prepared inputs, their lookups' output buffers kept between lookups
            (sampling/lookup/outputs.py, shared by copies like ``device_arrays``); None: made per lookup.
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
    device_arrays: dict = field(default_factory=dict, repr=False, compare=False)
    outputs_cache: dict | None = field(default=None, repr=False, compare=False)

    def device_array(self, name: str):
        """``coords``, ``dx``, ``dy`` (vector arrays) or ``lod`` (scalars) on the device, made once and kept."""
        arr = self.device_arrays.get(name)
        if arr is None:
            import warp as wp

            host = getattr(self, name)
            F = self.precision.warp
            arr = to_warp(host, F if name == "lod" else wp.types.vector(host.shape[-1], F), self.device)
            self.device_arrays[name] = arr
        return arr

    @property
    def n(self) -> int:
        """The number of samples."""
        return math.prod(self.shape)

    @property
    def grads(self) -> bool:
        """True for a textureGrad lookup (derivatives given)."""
        return self.dx is not None


@dataclass(frozen=True)
class PreparedLookup:
    """Checked lookup coordinates, derivatives or lod, held for repeated lookups.

    Attributes:
        inputs: the checked arrays (and, once looked up, their Warp arrays).
        cube: True for directions (``prepare_cube``), False for uv (``prepare``).
        worst: the largest |component| of each derivative (0.0 without derivatives), for the
            per-texture check that derivatives stay finite in texel units.
        kind: the kind of array the coordinates were (NumPy, Warp, torch...): the lookups' results
            come back as it.
    """

    inputs: LookupInputs
    cube: bool
    worst: tuple[float, float] = (0.0, 0.0)
    kind: ArrayKind = NUMPY

    @property
    def shape(self) -> tuple:
        """The sample grid's shape (the coordinates' without their last axis)."""
        return self.inputs.shape

    def bind(self, names: tuple[str, str, str], size: int | None, dx, dy, lod, stats, precision,
             device) -> LookupInputs:  # fmt: skip
        """The inputs of one lookup over these samples; the other arguments of the call are checked here.

        Raises:
            TypeError: prepared for the other kind of lookup.
            ValueError: derivatives or lod given again, another precision or device, derivatives
                beyond the texture's range in texel units (``size``).
        """
        cname, xname, yname = names
        if self.cube != (cname == "direction"):
            made = "prepare_cube" if self.cube else "prepare"
            raise TypeError(f"{cname}: prepared with sampling.{made}, which is for the other kind of lookup")
        for name, value in ((xname, dx), (yname, dy), ("lod", lod)):
            if value is not None:
                raise ValueError(f"{name}: the prepared {cname} carry their derivatives and lod; give none here")
        _validate.flag(stats, "stats")
        prepared_in = self.inputs.precision.value
        if precision != prepared_in:
            raise ValueError(f"precision: the {cname} were prepared in {prepared_in}, got {precision!r}")
        import warp as wp

        _validate.warp_device(device)
        if wp.get_device(device) != wp.get_device(self.inputs.device):
            raise ValueError(f"device: the {cname} were prepared on {self.inputs.device!r}, got {device!r}")
        if size is not None and self.inputs.grads:
            for worst, name in zip(self.worst, (xname, yname), strict=True):
                _validate.texel_scaled(np.array([worst], self.inputs.precision.numpy), name, size)
        return dataclasses.replace(self.inputs, stats=bool(stats))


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


def checked(coords, dx, dy, lod, stats, precision, device, names: tuple[str, str, str], dim: int,
            size: int | None) -> LookupInputs:  # fmt: skip
    """The checks every lookup shares, in order; ``names``: the coordinates' and derivatives' arguments.

    ``dim``: 2 for uv, 3 for directions. ``size``: a texture's larger side, for 2D coordinates whose
    derivatives must stay finite in texel units (× the size) in the kernel's precision; None for a
    cube map's directions, or for uv prepared before the texture is known (checked when it is).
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
    """The checked arguments of ``sampling.sample`` (the texture and sampler types checked there).

    ``uv`` may be a :class:`PreparedLookup` (sampling/lookup/prepared.py): checked already, only the
    call's own arguments are.
    """
    names = ("uv", "duv_dx", "duv_dy")
    size = max(texture.width, texture.height)
    if isinstance(uv, PreparedLookup):
        return uv.bind(names, size, duv_dx, duv_dy, lod, stats, precision, device)
    return checked(uv, duv_dx, duv_dy, lod, stats, precision, device, names, 2, size)


def cube_inputs(direction, ddir_dx, ddir_dy, lod, stats, precision, device) -> LookupInputs:
    """The checked arguments of ``sampling.sample_cube`` (cube, sampler and ``seamless`` checked there).

    ``direction`` may be a :class:`PreparedLookup`, as for ``texture_inputs``.
    """
    names = ("direction", "ddir_dx", "ddir_dy")
    if isinstance(direction, PreparedLookup):
        return direction.bind(names, None, ddir_dx, ddir_dy, lod, stats, precision, device)
    return checked(direction, ddir_dx, ddir_dy, lod, stats, precision, device, names, 3, None)


def result_kind(coords: object) -> ArrayKind:
    """The kind of array a lookup's results come back as: its coordinates' (a prepared lookup's own)."""
    return coords.kind if isinstance(coords, PreparedLookup) else array_kind(coords)
