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
        width, height = int(texture[0]), int(texture[1])
    else:
        try:
            width, height = int(texture.width), int(texture.height)
        except AttributeError:
            kind = type(texture).__name__
            raise TypeError(f"texture: expected a Texture or a (width, height) pair, got {kind}") from None
    if width < 1 or height < 1:
        raise ValueError(f"texture: size must be positive, got {width}x{height}")
    return width, height


def _as_derivative(name: str, value, shape: tuple[int, ...] | None) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"{name}: expected a real numeric array, got dtype {arr.dtype}")
    if arr.ndim < 1 or arr.shape[-1] != 2:
        raise ValueError(f"{name}: expected shape (..., 2), got {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name}: shape {arr.shape} does not match duv_dx's {shape}")
    return arr


def footprint(texture, duv_dx, duv_dy, *, precision: str = "float32") -> Footprint:
    """Compute the texel-space footprint of each lookup (see the module docstring for the formulas).

    Args:
        texture: a ``sampling.Texture`` (its level-0 size is used) or a ``(width, height)`` pair.
        duv_dx: (..., 2) derivatives of (u, v) with respect to screen x, normalised units.
        duv_dy: (..., 2) derivatives with respect to screen y, same shape.
        precision: "float32" (as the filters compute it) or "float64".

    Returns:
        A :class:`Footprint` of NumPy arrays in the requested precision.

    Raises:
        TypeError: a non-numeric derivative array or an unsupported texture argument.
        ValueError: mismatched shapes, a bad precision name, or a non-positive size.
    """
    import warp as wp

    from ._warp import init_warp
    from .kernels.footprint import footprint_kernel

    width, height = _level0_size(texture)
    gx = _as_derivative("duv_dx", duv_dx, None)
    gy = _as_derivative("duv_dy", duv_dy, gx.shape)
    if precision not in ("float32", "float64"):
        raise ValueError(f"precision: expected 'float32' or 'float64', got {precision!r}")
    init_warp()
    F = wp.float32 if precision == "float32" else wp.float64
    np_f = np.float32 if precision == "float32" else np.float64
    V2 = wp.types.vector(2, F)
    batch = gx.shape[:-1]
    n = int(np.prod(batch, dtype=np.int64))
    gx_w = wp.array(np.ascontiguousarray(gx.reshape(n, 2), dtype=np_f), dtype=V2)
    gy_w = wp.array(np.ascontiguousarray(gy.reshape(n, 2), dtype=np_f), dtype=V2)
    outs = {name: wp.array(np.full((n, 2), np.nan, np_f), dtype=V2) for name in _FIELDS_V2}
    outs.update({name: wp.array(np.full(n, np.nan, np_f), dtype=F) for name in _FIELDS_F})
    outs["valid"] = wp.array(np.full(n, -1, np.int32), dtype=wp.int32)
    order = ("dx", "dy", "px", "py", "major", "minor", "direction", "anisotropy", "area", "valid")
    if n:
        _launch(footprint_kernel(F), n, [gx_w, gy_w, F(width), F(height)] + [outs[k] for k in order])
    result = {}
    for name in order:
        arr = outs[name].numpy()
        result[name] = arr.reshape(batch + arr.shape[1:])
    if n and (np.any(result["valid"] < 0) or np.isnan(result["major"]).any()):
        raise RuntimeError("footprint kernel left outputs unwritten")  # poison check: a kernel bug
    result["valid"] = result["valid"].astype(bool)
    return Footprint(**result)


def _launch(kernel, n: int, inputs: list) -> None:
    """Launch over ``n`` items on both cores (the kernel's last argument is the tile start)."""
    try:
        from ._launch import parallel_launch
    except ImportError:  # TEMPORARY until the foundation's _launch lands on main
        import warp as wp

        wp.launch(kernel, n, inputs + [0])
        return
    parallel_launch(kernel, n, inputs)
