"""Lookup coordinates checked once and kept on the device, for repeated lookups over the same samples.

``sampling.prepare(uv, duv_dx, duv_dy)`` and ``sampling.prepare_cube(direction, ddir_dx, ddir_dy)``
run the checks ``sample()`` and ``sample_cube()`` run on every call (the same messages), once; the
result goes where the coordinates go (``sample(texture, sampler, prepared)``), and each call then
checks only what depends on the call: the texture's size against the derivatives (kept as their
largest magnitude), the precision and the device. The Warp arrays, and the output buffers with the
kernels' output record, are made on the first lookup and kept, so a repeated lookup converts and
allocates nothing and launches directly. The buffers are written again only once the previous
lookup's results are no longer referenced (sampling/lookup/outputs.py), so results a caller holds
never change.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from sampling._interop import array_kind
from sampling.lookup.inputs import PreparedLookup, checked

__all__ = ["PreparedLookup", "prepare", "prepare_cube"]

_UV_NAMES = ("uv", "duv_dx", "duv_dy")
_CUBE_NAMES = ("direction", "ddir_dx", "ddir_dy")


def _prepare(coords, dx, dy, lod, precision, device, names, dim: int) -> PreparedLookup:
    inputs = checked(coords, dx, dy, lod, False, precision, device, names, dim, None)
    worst = tuple(float(np.abs([g.min(), g.max()]).max()) if g is not None and g.size else 0.0
                  for g in (inputs.dx, inputs.dy))  # fmt: skip
    return PreparedLookup(dataclasses.replace(inputs, outputs_cache={}), dim == 3, worst, array_kind(coords))


def prepare(uv, duv_dx=None, duv_dy=None, *, lod=None, precision: str = "float32",
            device: str | None = "cpu") -> PreparedLookup:  # fmt: skip
    """``sample()``'s coordinates checked once, for repeated lookups: pass the result as ``uv``.

    Args:
        uv: float array (..., 2), as for :func:`sampling.sample` (NumPy, Warp or DLPack: the
            prepared lookups' results come back as that kind). Must be finite.
        duv_dx: float array (..., 2) ∂(u, v)/∂x, or None. Give both derivatives or neither.
        duv_dy: float array (..., 2) ∂(u, v)/∂y, or None.
        lod: explicit λbase (textureLod), a scalar or an array of shape ``uv.shape[:-1]``; not with
            the derivatives.
        precision: ``"float32"`` or ``"float64"``: the lookups' arithmetic (each lookup must ask for it).
        device: the Warp device of the lookups.

    Returns:
        A :class:`PreparedLookup`; ``sample(texture, sampler, prepared, stats=...)`` takes it in place
        of ``uv`` and gives what ``sample(texture, sampler, uv, duv_dx, duv_dy, lod=lod)`` gives.

    Raises:
        TypeError, ValueError: as :func:`sampling.sample` for the same arguments (the texture's size
        is checked against the derivatives by each lookup).
    """
    return _prepare(uv, duv_dx, duv_dy, lod, precision, device, _UV_NAMES, 2)


def prepare_cube(direction, ddir_dx=None, ddir_dy=None, *, lod=None, precision: str = "float32",
                 device: str | None = "cpu") -> PreparedLookup:  # fmt: skip
    """``sample_cube()``'s directions checked once, for repeated lookups: pass the result as ``direction``.

    Args:
        direction: float array (..., 3), any length, finite, as for :func:`sampling.sample_cube`.
        ddir_dx: float array (..., 3) ∂direction/∂x, or None. Give both or neither.
        ddir_dy: float array (..., 3) ∂direction/∂y, or None.
        lod: explicit λbase, scalar or shape ``direction.shape[:-1]``; not with the derivatives.
        precision: ``"float32"`` or ``"float64"``.
        device: the Warp device of the lookups.

    Returns:
        A :class:`PreparedLookup` that ``sample_cube(cube, sampler, prepared, ...)`` takes in place
        of ``direction``.

    Raises:
        TypeError, ValueError: as :func:`sampling.sample_cube` for the same arguments.
    """
    return _prepare(direction, ddir_dx, ddir_dy, lod, precision, device, _CUBE_NAMES, 3)
