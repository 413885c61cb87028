"""Moving arrays between NumPy and Warp, and output buffers that tests can poison.

With ``POISON.enabled`` (the test suite turns it on), every output buffer starts filled with NaN
(integers with −1), so a test that finds no NaN knows the kernel wrote every element.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class _Poison:
    enabled: bool = False


POISON = _Poison()


def output_array(shape: tuple[int, ...], dtype: type) -> np.ndarray:
    """A host array for kernel output: uninitialised, or poisoned when ``POISON.enabled``."""
    if not POISON.enabled:
        return np.empty(shape, dtype=dtype)
    return np.full(shape, _poison_value(dtype), dtype=dtype)


def _poison_value(dtype: type) -> float:
    return np.nan if np.issubdtype(np.dtype(dtype), np.floating) else -1


def poison(host: np.ndarray, warr) -> None:
    """Poison an output buffer kept for another launch: ``host`` and its Warp array ``warr``."""
    host.fill(_poison_value(host.dtype))
    if warr.device.is_cuda:  # on the CPU ``warr`` is ``host``
        import warp as wp

        wp.copy(warr, to_warp(host, warr.dtype, warr.device))


def is_cpu(device: object) -> bool:
    """True when ``device`` is Warp's CPU device."""
    import warp as wp

    return not wp.get_device(device).is_cuda


def to_warp(arr: np.ndarray, dtype: object, device: object):
    """``arr`` as a Warp array of ``dtype``: zero-copy on the CPU, a copy on CUDA."""
    import warp as wp

    return wp.array(arr, dtype=dtype, device=device, copy=not is_cpu(device))


def from_warp(warr, host: np.ndarray) -> np.ndarray:
    """The contents of ``warr`` in ``host`` (already there when ``warr`` wraps it zero-copy)."""
    if warr.device.is_cuda:
        host[...] = warr.numpy().reshape(host.shape)
    return host
