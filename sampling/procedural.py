"""Procedural test textures with known continuous definitions.

Each texture is a function of continuous (u, v) in [0, 1)^2 (periodic with period 1), so the ground
truth can integrate the exact signal, and is rasterised to texel centres u = (i + 0.5) / W,
v = (j + 0.5) / H for sampling.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sampling._validate import positive_int

Signal = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Procedural:
    """A procedural texture: its continuous signal and its raster.

    Attributes:
        name: "checkerboard", "zoneplate" or "noise".
        signal: f(u, v) -> values of shape u.shape + (C,), float64, defined for all real u, v.
        channels: number of channels C.
        box_mean: where known in closed form, the mean of the signal over axis-aligned uv rectangles
            ``box_mean(u0, u1, v0, v1)`` -> shape u0.shape + (C,) (the exact box-filtered value).
    """

    name: str
    signal: Signal
    channels: int
    box_mean: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None

    def raster(self, width: int, height: int | None = None) -> np.ndarray:
        """Point-sample the signal at texel centres: float32 array (H, W, C)."""
        width = positive_int(width, "width")
        height = width if height is None else positive_int(height, "height")
        u = (np.arange(width) + 0.5) / width
        v = (np.arange(height) + 0.5) / height
        uu, vv = np.meshgrid(u, v)
        return self.signal(uu, vv).astype(np.float32)


def _finite(value: object, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not np.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")


def checkerboard(checks: int = 8, low: float = 0.0, high: float = 1.0) -> Procedural:
    """A checkerboard of ``checks`` x ``checks`` squares per unit square, grey (1 channel)."""
    checks = positive_int(checks, "checks")
    _finite(low, "low")
    _finite(high, "high")

    def f(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        parity = (np.floor(u * checks) + np.floor(v * checks)) % 2
        return (low + (high - low) * parity)[..., None]

    def box_mean(u0: np.ndarray, u1: np.ndarray, v0: np.ndarray, v1: np.ndarray) -> np.ndarray:
        parity = 0.5 - 0.5 * _square_wave_mean(u0, u1, checks) * _square_wave_mean(v0, v1, checks)
        return (low + (high - low) * parity)[..., None]

    return Procedural("checkerboard", f, 1, box_mean)


def _square_wave_mean(t0: np.ndarray, t1: np.ndarray, checks: int) -> np.ndarray:
    """Mean of s(t) = (-1)^floor(checks t) over [t0, t1] (its value at t0 where t0 == t1).

    The parity of a check is (1 - s(u) s(v)) / 2, and the integral of s is a triangle wave:
    int_0^t s = g(checks t) / checks, g(y) = m for m = y mod 2 < 1, else 2 - m.
    """
    t0, t1 = np.asarray(t0, float), np.asarray(t1, float)

    def g(y: np.ndarray) -> np.ndarray:
        m = np.mod(y, 2.0)
        return np.where(m < 1.0, m, 2.0 - m)

    span = t1 - t0
    point = np.where(np.mod(np.floor(t0 * checks), 2) == 0, 1.0, -1.0)
    safe = np.where(span == 0, 1.0, span)
    return np.where(span == 0, point, (g(checks * t1) - g(checks * t0)) / (checks * safe))


def zone_plate(k: float = 256.0) -> Procedural:
    """A zone plate 0.5 + 0.5 cos(pi k r^2), r the distance to the centre of the unit square.

    Its local frequency is k r cycles per unit, so it aliases wherever k r exceeds half the
    sampling rate. The unit square is tiled periodically (r taken within the tile).
    """
    _finite(k, "k")

    def f(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        du = u - np.floor(u) - 0.5
        dv = v - np.floor(v) - 0.5
        return (0.5 + 0.5 * np.cos(np.pi * k * (du * du + dv * dv)))[..., None]

    return Procedural("zoneplate", f, 1)


def noise(seed: int = 0, octaves: int = 6, channels: int = 3) -> Procedural:
    """Seeded periodic value noise: a sum of random-phase cosines, continuous and band-limited."""
    octaves = positive_int(octaves, "octaves")  # 0 octaves would divide by a zero norm
    channels = positive_int(channels, "channels")
    if channels > 4:
        raise ValueError(f"channels: expected 1..4, got {channels}")
    rng = np.random.default_rng(seed)
    terms = []
    for o in range(octaves):
        freq = 2**o
        for _ in range(4):
            kx, ky = rng.integers(-freq, freq + 1, size=2)
            terms.append((kx, ky, rng.uniform(0, 2 * np.pi, channels), 0.5**o))
    norm = sum(t[3] for t in terms)

    def f(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = np.zeros(u.shape + (channels,))
        for kx, ky, phase, amp in terms:
            out += amp * np.cos(2 * np.pi * (kx * u + ky * v)[..., None] + phase)
        return 0.5 + 0.5 * out / norm

    return Procedural("noise", f, channels)


PROCEDURALS: dict[str, Callable[[], Procedural]] = {
    "checkerboard": checkerboard,
    "zoneplate": zone_plate,
    "noise": noise,
}


def procedural(name: str, **params) -> Procedural:
    """Look up a procedural texture by name (``checkerboard``, ``zoneplate``, ``noise``)."""
    try:
        factory = PROCEDURALS[name]
    except KeyError:
        raise ValueError(f"name: unknown procedural texture {name!r}; valid: {sorted(PROCEDURALS)}") from None
    return factory(**params)
