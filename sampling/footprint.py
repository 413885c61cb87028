"""Per-pixel texel footprints: what the filtering hardware works from.

For a lookup with screen-space derivatives ``duv_dx``, ``duv_dy`` (normalised uv units, textureGrad
semantics) on a texture of level-0 size W x H, the footprint is described in level-0 texel units:

- ``dx = (W * du/dx, H * dv/dx)``, ``dy = (W * du/dy, H * dv/dy)``: the columns of the Jacobian J of
  (u W, v H) with respect to the screen; ``px = |dx|``, ``py = |dy|`` (GL's Px, Py; rho = max).
- ``major``, ``minor``: the semi-axes of the image of the unit circle of screen space, the singular
  values of J: ``l^2 = (A + B)/2 +- sqrt(((A - B)/2)^2 + C^2)`` with A = |dx|^2, B = |dy|^2,
  C = dx . dy (the eigenvalues of J^T J); ``minor`` is computed as ``|det J| / major``.
- ``direction``: unit vector of the major axis in texel space.
- ``anisotropy = major / minor``; ``area = |det J| = major * minor``: the texels one pixel square covers.

Degenerate Jacobians (documented, and tested):

- zero Jacobian: ``major = minor = 0``, ``anisotropy = 1``, ``direction = (1, 0)``, ``area = 0``;
- one zero column or parallel columns (a line footprint): ``minor = 0``, ``anisotropy = inf``,
  ``direction`` along the line, ``area = 0``;
- any non-finite entry (NaN or inf in ``duv_dx``/``duv_dy``): ``valid = False`` and the footprint is
  the zero footprint above (``dx = dy = 0``), so nothing downstream sees a NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling._buffers import from_warp, to_warp
from sampling._launch import parallel_launch
from sampling._warp import init_warp
from sampling.kernels.types import Precision

_FIELDS_F = ("px", "py", "major", "minor", "anisotropy", "area")
_FIELDS_V2 = ("dx", "dy", "direction")


@dataclass(frozen=True)
class Footprint:
    """Texel-space footprints of a batch of lookups; every field has the batch shape ``S``.

    Attributes:
        dx: (S..., 2) derivative vector d(uW, vH)/dx in level-0 texels.
        dy: (S..., 2) derivative vector d(uW, vH)/dy.
        px: (S...) |dx|.
        py: (S...) |dy|.
        major: (S...) major semi-axis of the footprint ellipse (texels), >= minor.
        minor: (S...) minor semi-axis (texels), >= 0.
        direction: (S..., 2) unit direction of the major axis in texel space.
        anisotropy: (S...) major / minor (1 for a zero footprint, inf for a line footprint).
        area: (S...) |det J|, texels covered by one pixel square.
        valid: (S...) False where an input derivative was not finite.
    """

    dx: np.ndarray
    dy: np.ndarray
    px: np.ndarray
    py: np.ndarray
    major: np.ndarray
    minor: np.ndarray
    direction: np.ndarray
    anisotropy: np.ndarray
    area: np.ndarray
    valid: np.ndarray


def _level0_size(texture) -> tuple[int, int]:
    """(W, H) of level 0 from a Texture, or from a ``(W, H)`` pair."""
    if isinstance(texture, tuple | list) and len(texture) == 2:
        for v in texture:  # int() would truncate 2.5 to 2
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
                raise TypeError(f"texture: a (width, height) pair needs integers, got {tuple(texture)!r}")
        width, height = int(texture[0]), int(texture[1])
    else:
        try:
            width, height = int(texture.width), int(texture.height)
        except AttributeError:
            kind = type(texture).__name__
            raise TypeError(f"texture: expected a Texture or a (width, height) pair, got {kind}") from None
    if width < 1 or height < 1:
        raise ValueError(f"texture: size must be positive, got {width}x{height}")
    if max(width, height) > 2**31 - 1:
        raise ValueError("texture: size must be below 2**31 texels per axis")
    return width, height


def footprint(texture, duv_dx, duv_dy, *, precision: str = "float32", device: str | None = "cpu") -> Footprint:
    """Compute the texel-space footprint of each lookup (see the module docstring for the formulas).

    Args:
        texture: a ``sampling.Texture`` (its level-0 size is used) or a ``(width, height)`` pair.
        duv_dx: (..., 2) derivatives of (u, v) with respect to screen x, normalised units.
        duv_dy: (..., 2) derivatives with respect to screen y, same shape.
        precision: "float32" (as the filters compute it) or "float64".
        device: Warp device, "cpu" (default) or "cuda:0".

    Returns:
        A :class:`Footprint` of NumPy arrays in the requested precision.

    Raises:
        TypeError: a non-numeric derivative array or an unsupported texture argument.
        ValueError: mismatched shapes, a bad precision name, or a non-positive size.
    """
    import warp as wp

    from sampling.kernels.footprint import footprint_kernel

    width, height = _level0_size(texture)
    prec = Precision.parse(precision, "precision")
    np_f = prec.numpy
    # Non-finite derivatives are allowed here: they give the documented invalid footprint.
    gx = _validate.coordinate_array(duv_dx, "duv_dx", last_dim=2, dtype=np_f, finite=False)
    gy = _validate.coordinate_array(duv_dy, "duv_dy", last_dim=2, dtype=np_f, finite=False)
    _validate.matching_shape(gy, "duv_dy", gx.shape, "duv_dx")
    init_warp()
    F = prec.warp
    V2 = wp.types.vector(2, F)
    batch = gx.shape[:-1]
    n = int(np.prod(batch, dtype=np.int64))
    # Poisoned outputs: NaN (or -1) left anywhere means the kernel missed an element.
    host = {name: np.full((n, 2), np.nan, np_f) for name in _FIELDS_V2}
    host.update({name: np.full(n, np.nan, np_f) for name in _FIELDS_F})
    host["valid"] = np.full(n, -1, np.int32)
    order = ("dx", "dy", "px", "py", "major", "minor", "direction", "anisotropy", "area", "valid")
    types = {name: V2 if name in _FIELDS_V2 else (wp.int32 if name == "valid" else F) for name in order}
    if n:
        outs = {name: to_warp(host[name], types[name], device) for name in order}
        inputs = [to_warp(gx.reshape(n, 2), V2, device), to_warp(gy.reshape(n, 2), V2, device), F(width), F(height)]
        parallel_launch(footprint_kernel(F), n, inputs + [outs[k] for k in order], device)
        for name in order:
            from_warp(outs[name], host[name])
    result = {name: host[name].reshape(batch + host[name].shape[1:]) for name in order}
    if n and (np.any(result["valid"] < 0) or np.isnan(result["major"]).any() or np.isnan(result["dx"]).any()):
        raise RuntimeError("footprint kernel left outputs unwritten")  # a kernel bug, never user input
    result["valid"] = result["valid"].astype(bool)
    return Footprint(**result)
