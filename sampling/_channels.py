"""Per-channel arithmetic on (..., C) colour arrays with a short last axis.

NumPy runs an operation on an (N, 3) array broadcast against a (3,) vector, or on a strided
(N, 3) view of (N, 4) colours, as one inner loop per row (about 25 ns each); done one channel at a
time the inner loops run over N. The numbers are the same: each element gets the same operation in
the same dtype.
"""

from __future__ import annotations

import numpy as np


def copy_channels(values: np.ndarray) -> np.ndarray:
    """A C-contiguous copy of ``values`` (..., C), e.g. the first three channels of RGBA colours."""
    out = np.empty(values.shape, values.dtype)
    for k in range(values.shape[-1]):
        out[..., k] = values[..., k]
    return out


def times_channels(values: np.ndarray, scale: np.ndarray | np.generic) -> np.ndarray:
    """``values * scale`` for ``values`` (..., C) and ``scale`` a NumPy scalar or a (C,) array.

    The result has the dtype ``values * scale`` has (``scale`` must be a NumPy value: a Python float
    would promote differently). Any other ``scale`` shape is broadcast as NumPy does.
    """
    scale = np.asarray(scale)
    channels = values.shape[-1]
    if scale.ndim > 1 or (scale.ndim == 1 and scale.shape[0] != channels):
        return values * scale
    dtype = np.result_type(values, scale)
    scale = np.broadcast_to(scale, (channels,))
    out = np.empty(values.shape, dtype)
    for k in range(channels):
        np.multiply(values[..., k].astype(dtype, copy=False), scale[k], out=out[..., k])
    return out
