"""Argument checks shared by every public function.

Each check raises ``TypeError`` (wrong kind of value) or ``ValueError`` (wrong shape, range or
non-finite values) with a message that starts with the argument's name and says what was expected.
"""

from __future__ import annotations

import os

import numpy as np

from sampling._interop import host_view
from sampling._warp import init_warp


def coordinate_array(
    value: object, name: str, *, last_dim: int | None, dtype: type = np.float32, finite: bool = True
) -> np.ndarray:
    """Convert ``value`` to a C-contiguous float array and check its shape and values.

    Args:
        value: array-like of real numbers.
        name: the argument's name, used in error messages.
        last_dim: required size of the last axis, or None for any shape.
        dtype: the dtype of the returned array (float32 or float64).
        finite: reject NaN and infinity.

    Returns:
        The converted array (a view when no conversion was needed).
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name}: expected an array of real numbers, got {type(value).__name__}")
    arr = np.asarray(host_view(value, name))
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise TypeError(f"{name}: expected real numbers, got dtype {arr.dtype}")
    if arr.dtype == np.bool_:
        raise TypeError(f"{name}: expected real numbers, got dtype bool")
    if last_dim is not None and (arr.ndim == 0 or arr.shape[-1] != last_dim):
        raise ValueError(f"{name}: expected shape (..., {last_dim}), got {arr.shape}")
    with np.errstate(over="ignore"):  # values beyond dtype's range become inf, rejected below
        out = np.asarray(arr, dtype=dtype, order="C")  # ascontiguousarray would make 0-d arrays 1-d
    # Checked after the conversion: a finite float64 beyond float32's range (1e39) becomes inf there.
    # min and max propagate NaN and expose ±inf without allocating a mask the size of the input.
    if finite and out.size and not np.isfinite([out.min(), out.max()]).all():
        bad = int(np.size(out) - np.count_nonzero(np.isfinite(out)))
        raise ValueError(
            f"{name}: contains {bad} non-finite value(s) (NaN or inf, or beyond the {np.dtype(dtype).name} range)"
        )
    return out


def matching_shape(arr: np.ndarray, name: str, shape: tuple[int, ...], other: str) -> None:
    """Check that ``arr`` has ``shape`` (the shape of argument ``other``)."""
    if arr.shape != shape:
        raise ValueError(f"{name}: shape {arr.shape} does not match {other}'s shape {shape}")


def choice(value: object, name: str, valid: tuple[str, ...]) -> str:
    """Check that ``value`` is one of the strings ``valid``."""
    if not isinstance(value, str) or value not in valid:
        raise ValueError(f"{name}: expected one of {', '.join(map(repr, valid))}, got {value!r}")
    return value


def non_negative_int(value: object, name: str) -> int:
    """Check that ``value`` is an integer >= 0."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name}: expected an integer >= 0, got {value!r}")
    return int(value)


def positive_int(value: object, name: str) -> int:
    """Check that ``value`` is an integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
    return int(value)


def texel_scaled(arr: np.ndarray, name: str, size: int) -> None:
    """Check that derivatives ``arr`` stay finite in texel units (× ``size``) in ``arr``'s precision.

    Kernels scale derivatives by the texture size in their own precision; past the float32 range
    (|d|·size > 3.4e38) the footprint filters would see inf − inf.
    """
    if arr.size and np.issubdtype(arr.dtype, np.floating):
        limit = float(np.finfo(arr.dtype).max) / size
        worst = float(np.abs([arr.min(), arr.max()]).max())
        if worst > limit:
            raise ValueError(
                f"{name}: |derivative| {worst:g} times the texture size {size} exceeds the {arr.dtype} range"
            )


def flag(value: object, name: str) -> bool:
    """Check that ``value`` is True or False (NumPy bools too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def warp_device(device: object) -> None:
    """Check that Warp knows ``device`` ("cpu", "cuda:0", None for the default).

    Warp's own message does not say which argument it is about.
    """
    import warp as wp

    init_warp()
    try:
        wp.get_device(device)
    except (ValueError, RuntimeError, TypeError) as exc:
        raise ValueError(f"device: {exc}") from None


def existing_file(path: str) -> None:
    """Check that ``path`` names a regular file (a folder is not "not found": it says so)."""
    if os.path.isdir(path):
        raise FileNotFoundError(f"path: {path} is a folder, not an image file")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"path: no such file: {path}")
