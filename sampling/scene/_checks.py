"""Argument checks for scene objects: every message starts with the name of the offending field.

The loader prefixes the key path (``primitives[2].radius: ...``), so a message names the key in the
scene file as well as the argument of the Python constructor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def vector(name: str, value: object, length: int = 3) -> tuple[float, ...]:
    """A finite vector of ``length`` numbers, as a tuple of floats."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{name}: expected a list of {length} numbers, got {type(value).__name__}")
    if len(value) != length:
        raise ValueError(f"{name}: expected {length} numbers, got {len(value)}")
    return tuple(number(f"{name}[{k}]", v) for k, v in enumerate(value))


FLT_MAX = float(np.finfo(np.float32).max)


def number(name: str, value: object) -> float:
    """A finite real number (bools are rejected: ``true`` in a scene file is a mistake)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(value).__name__}")
    try:
        v = float(value)
    except OverflowError:  # an int past ±1.8e308
        digits = len(str(abs(int(value))))
        raise ValueError(f"{name}: an integer of {digits} digits is beyond the float range") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {value}")
    return v


def radiance(name: str, value: object) -> float:
    """A finite number that the renderer's float32 images can hold (|value| <= FLT_MAX)."""
    v = number(name, value)
    if abs(v) > FLT_MAX:
        raise ValueError(f"{name}: {v:g} is beyond the float32 range (±{FLT_MAX:g}) the renderer's images hold")
    return v


def positive(name: str, value: object) -> float:
    """A finite number > 0."""
    v = number(name, value)
    if not v > 0.0:
        raise ValueError(f"{name}: must be > 0, got {v}")
    return v


def positive_int(name: str, value: object) -> int:
    """An integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(value).__name__}")
    if value < 1:
        raise ValueError(f"{name}: must be >= 1, got {value}")
    return int(value)


def fmt(v: object) -> str:
    """A vector for an error message: ``[0, 1, 0.5]`` (no NumPy scalar reprs)."""
    return "[" + ", ".join(f"{float(c):g}" for c in np.ravel(v)) + "]"


def nonzero_vector(name: str, value: object) -> np.ndarray:
    """A finite non-zero 3-vector as float64."""
    v = np.asarray(vector(name, value), dtype=np.float64)
    if not np.linalg.norm(v) > 0.0:
        raise ValueError(f"{name}: must be a non-zero vector, got {fmt(v)}")
    return v


def color(name: str, value: object) -> tuple[float, float, float]:
    """A linear RGB colour: three finite numbers >= 0."""
    c = vector(name, value, 3)
    for k, v in enumerate(c):
        radiance(f"{name}[{k}]", v)
    if min(c) < 0.0:
        raise ValueError(f"{name}: colour components must be >= 0, got {c}")
    return c  # type: ignore[return-value]
