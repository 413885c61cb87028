"""Ground truth: supersampled integration of level 0 over each pixel's true footprint.

``reference(source, uv_fn, shape, pixel_filter=...)`` integrates the texture's level 0, reconstructed
bilinearly (GL LINEAR with the sampler's wrap modes, written here in float64 NumPy, independent of the
kernels), or a procedural texture's continuous signal, over each pixel's pixel filter, with
stratified jittered sub-pixel samples evaluated from the exact mapping ``uv_fn(x, y)`` (never from a
linearised Jacobian). Accumulation is float64.

Pixel filters (pixel (i, j) covers [i, i+1) x [j, j+1) of screen space, centre (i+1/2, j+1/2)):

- ``"box"``: the pixel's square, uniform weight;
- ``"gaussian"``: radius 1 pixel around the centre, w(r) = exp(-alpha r^2) - exp(-alpha), alpha = 2,
  0 for r >= 1 (the EWA weight); the estimate is sum(w f) / sum(w).

Sample counts per pixel: an ``nx`` x ``ny`` grid of strata over the filter's support, with
``n = max(samples, ceil(samples_per_texel * extent))`` per axis, ``extent`` the length in level-0
texels of the support's image along that screen axis (measured at the support's edges through the
exact mapping). So at least ``samples`` x ``samples`` (default 16 x 16) and at least
``samples_per_texel`` (default 2) samples per texel of footprint along each axis.

Convergence: ``replicates`` independent jitterings of the same strata (default 4); the result is their
mean and ``stderr`` the standard error of that mean (std / sqrt(replicates), max over channels). With
``target_error``, pixels above it are recomputed with twice the strata per axis until they reach it or
``max_rounds`` is spent (``converged`` says which did).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .procedural import Procedural

UVFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]
GAUSSIAN_ALPHA = 2.0
WRAPS = ("repeat", "clamp_to_edge", "mirrored_repeat", "clamp_to_border", "mirror_clamp_to_edge")
_CHUNK_SAMPLES = 1 << 18  # samples per batch: bounds memory (a scene truth holds ~260 B of ray buffers per sample)


@dataclass(frozen=True)
class Reference:
    """A converged ground-truth image.

    Attributes:
        image: (H, W, C) float64, linear.
        stderr: (H, W) float64, standard error of each pixel's estimate (max over channels).
        samples: (H, W, 2) int, strata per axis (nx, ny) each pixel used (per replicate).
        converged: (H, W) bool, stderr <= target_error (all True without a target).
    """

    image: np.ndarray
    stderr: np.ndarray
    samples: np.ndarray
    converged: np.ndarray


def wrap_index(i: np.ndarray, n: int, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """GL 4.6 Table 8.20 wrap of integer texel indices: (index in [0, n), inside-mask for border)."""
    if mode == "repeat":
        return np.mod(i, n), None
    if mode == "clamp_to_edge":
        return np.clip(i, 0, n - 1), None
    if mode == "clamp_to_border":
        return np.clip(i, 0, n - 1), (i >= 0) & (i < n)
    mirror = lambda a: np.where(a >= 0, a, -(1 + a))  # noqa: E731
    if mode == "mirrored_repeat":
        return (n - 1) - mirror(np.mod(i, 2 * n) - n), None
    if mode == "mirror_clamp_to_edge":
        return np.clip(mirror(i), 0, n - 1), None
    raise ValueError(f"wrap: unknown wrap mode {mode!r}; valid: {list(WRAPS)}")


def _one_period(u: np.ndarray, mode: str) -> np.ndarray:
    """A coordinate addressing the same texels as ``u`` under ``mode``, small enough for int64 indices.

    |u|·W beyond 9.2e18 overflowed the int64 texel index. Reducing is exact in float64: u − floor(u)
    (and u − 2·floor(u/2)) of any float is representable, and every |u| > 2 of a clamping mode
    clamps to the same edge (or border) texels as ±2.
    """
    if mode == "repeat":
        return u - np.floor(u)
    if mode == "mirrored_repeat":
        return u - 2.0 * np.floor(u * 0.5)
    return np.clip(u, -2.0, 2.0)


def bilinear_level0(level0: np.ndarray, uv: np.ndarray, wrap=("repeat", "repeat"), border=None) -> np.ndarray:
    """GL LINEAR on level 0 in float64: (N, 2) uv -> (N, C) values."""
    h, w, c = level0.shape
    border = np.zeros(c) if border is None else np.asarray(border, float)[:c]
    x = _one_period(uv[:, 0], wrap[0]) * w - 0.5
    y = _one_period(uv[:, 1], wrap[1]) * h - 0.5
    i0 = np.floor(x).astype(np.int64)
    j0 = np.floor(y).astype(np.int64)
    a = (x - i0)[:, None]
    b = (y - j0)[:, None]
    out = np.zeros((uv.shape[0], c))
    for di, wi in ((0, 1 - a), (1, a)):
        ii, mi = wrap_index(i0 + di, w, wrap[0])
        for dj, wj in ((0, 1 - b), (1, b)):
            jj, mj = wrap_index(j0 + dj, h, wrap[1])
            texel = level0[jj, ii]
            inside = np.ones(ii.shape, bool) if mi is None else mi
            inside = inside if mj is None else inside & mj
            texel = np.where(inside[:, None], texel, border)
            out += wi * wj * texel
    return out


def _level0(source) -> np.ndarray:
    """Level 0 of a Texture (or an (H, W[, C]) array) as linear float64 (H, W, C)."""
    arr = np.asarray(getattr(source, "data", source), dtype=np.float64)  # Texture.data: linear level 0
    if arr.ndim == 2:
        arr = arr[..., None]
    if arr.ndim != 3 or arr.size == 0:
        raise ValueError(f"source: expected a Texture, a Procedural or an (H, W[, C]) array, got {arr.shape}")
    return arr


def _support(pixel_filter: str) -> tuple[float, float]:
    """(start offset from the pixel's corner, width) of the filter support, in pixels."""
    return (0.0, 1.0) if pixel_filter == "box" else (0.5 - 1.0, 2.0)


def _strata(uv_fn, shape, pixel_filter, texel_size, samples, samples_per_texel) -> np.ndarray:
    """Strata per axis (nx, ny) for each pixel from the exact image of its support's edges."""
    start, width = _support(pixel_filter)
    hgt, wid = shape
    ys, xs = np.meshgrid(np.arange(hgt, dtype=float), np.arange(wid, dtype=float), indexing="ij")
    x0, y0 = xs + start, ys + start
    x1, y1 = x0 + width, y0 + width
    scale = np.asarray(texel_size, float)

    def length(xa, ya, xb, yb):
        return np.linalg.norm((uv_fn(xb, yb) - uv_fn(xa, ya)) * scale, axis=-1)

    ext_x = np.maximum(length(x0, y0, x1, y0), length(x0, y1, x1, y1))
    ext_y = np.maximum(length(x0, y0, x0, y1), length(x1, y0, x1, y1))
    n = np.stack([ext_x, ext_y], axis=-1)
    n = np.where(np.isfinite(n), n, 0.0)
    return np.maximum(samples, np.ceil(samples_per_texel * n)).astype(np.int64)


def _estimate(evaluate_xy, pixels, nxy, pixel_filter, replicates, rng):
    """Per-replicate estimates for pixels (P, 2) [x, y] sharing one stratum count nxy: (R, P, C)."""
    nx, ny = int(nxy[0]), int(nxy[1])
    start, width = _support(pixel_filter)
    gx, gy = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float), indexing="xy")
    gx, gy = gx.ravel(), gy.ravel()
    per_pixel = nx * ny
    results = []
    for _ in range(replicates):
        chunks = []
        step = max(1, _CHUNK_SAMPLES // per_pixel)
        for k in range(0, len(pixels), step):
            p = pixels[k : k + step]
            jx = rng.random((len(p), per_pixel))
            jy = rng.random((len(p), per_pixel))
            ox = (gx + jx) / nx * width + start  # offsets from the pixel corner
            oy = (gy + jy) / ny * width + start
            x = p[:, 0:1] + ox
            y = p[:, 1:2] + oy
            f = evaluate_xy(x.ravel(), y.ravel()).reshape(len(p), per_pixel, -1)
            if pixel_filter == "box":
                chunks.append(f.mean(axis=1))
            else:
                r2 = (ox - 0.5) ** 2 + (oy - 0.5) ** 2
                wgt = np.maximum(np.exp(-GAUSSIAN_ALPHA * r2) - np.exp(-GAUSSIAN_ALPHA), 0.0)
                chunks.append(np.einsum("ps,psc->pc", wgt, f) / wgt.sum(axis=1)[:, None])
        results.append(np.concatenate(chunks))
    return np.stack(results)


def _integer(value: object, name: str, lowest: int, what: str = "") -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer{what}, got {value!r}")
    if value < lowest:
        raise ValueError(f"{name}: expected an integer >= {lowest}{what}, got {value}")
    return int(value)


def _positive_real(value: object, name: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a number > 0, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
    return float(value)


def _pair(value: object, name: str) -> tuple:
    if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)) or len(value) != 2:
        raise TypeError(f"{name}: expected a pair, got {value!r}")
    return tuple(value)


def _check_reference_args(uv_fn, shape, pixel_filter, samples, samples_per_texel, replicates, target_error,
                          max_rounds, wrap, border_color, seed, signal_size) -> None:  # fmt: skip
    """The checks of :func:`reference`'s arguments; every message starts with the argument's name."""
    if not callable(uv_fn):
        raise TypeError(f"uv_fn: expected a function (x, y) -> uv, got {type(uv_fn).__name__}")
    for v in _pair(shape, "shape"):
        _integer(v, "shape", 1, " (height, width)")
    if pixel_filter not in ("box", "gaussian"):
        raise ValueError(f"pixel_filter: expected 'box' or 'gaussian', got {pixel_filter!r}")
    _integer(samples, "samples", 16, " (strata per axis: at least 16 are required)")
    _positive_real(samples_per_texel, "samples_per_texel")
    _integer(replicates, "replicates", 2, " (at least 2 are needed for a standard error)")
    if target_error is not None:
        _positive_real(target_error, "target_error")
    _integer(max_rounds, "max_rounds", 1)
    for mode in _pair(wrap, "wrap"):
        if mode not in WRAPS:
            raise ValueError(f"wrap: unknown wrap mode {mode!r}; valid: {list(WRAPS)}")
    if border_color is not None:
        from sampling import _validate

        border = _validate.coordinate_array(border_color, "border_color", last_dim=None, dtype=np.float64)
        if border.ndim != 1 or not 1 <= border.size <= 4:
            raise ValueError(f"border_color: expected 1 to 4 numbers (one per channel), got {border_color!r}")
    _integer(seed, "seed", 0)
    for v in _pair(signal_size, "signal_size"):
        _integer(v, "signal_size", 1, " (width, height)")


def reference(
    source,
    uv_fn: UVFunction,
    shape: tuple[int, int],
    *,
    pixel_filter: str = "box",
    samples: int = 16,
    samples_per_texel: float = 2.0,
    replicates: int = 4,
    target_error: float | None = None,
    max_rounds: int = 3,
    wrap: tuple[str, str] = ("repeat", "repeat"),
    border_color=None,
    seed: int = 0,
    signal_size: tuple[int, int] = (256, 256),
) -> Reference:
    """Integrate level 0 (or a continuous signal) over each pixel's pixel filter; see the module doc.

    Args:
        source: a ``sampling.Texture`` or an (H, W[, C]) array of linear level-0 texels (bilinear
            reconstruction), or a :class:`sampling.procedural.Procedural` (its continuous signal).
        uv_fn: exact mapping from screen position (float64 arrays x, y; pixel (i, j) covers
            [i, i+1) x [j, j+1)) to normalised uv, shape x.shape + (2,).
        shape: (height, width) of the image in pixels.
        pixel_filter: "box" or "gaussian".
        samples: minimum strata per axis (>= 16 as the project requires).
        samples_per_texel: minimum strata per level-0 texel of footprint along each axis.
        replicates: independent jitterings (>= 2) used for the standard error.
        target_error: if given, raise strata (x2 per axis per round) until stderr <= target_error.
        max_rounds: most refinement rounds with ``target_error``.
        wrap: (wrap_u, wrap_v) for the bilinear reconstruction, GL names.
        border_color: the border colour for ``clamp_to_border``.
        seed: RNG seed of the jitter.
        signal_size: for a Procedural source, the (width, height) raster its texels are counted in
            for the samples-per-texel rule.

    Returns:
        A :class:`Reference`.
    """
    _check_reference_args(uv_fn, shape, pixel_filter, samples, samples_per_texel, replicates, target_error,
                          max_rounds, wrap, border_color, seed, signal_size)  # fmt: skip
    if isinstance(source, Procedural):
        texel_size = signal_size

        def evaluate(uv):
            return source.signal(uv[:, 0], uv[:, 1])
    else:
        level0 = _level0(source)
        texel_size = (level0.shape[1], level0.shape[0])

        def evaluate(uv):
            return bilinear_level0(level0, uv, wrap, border_color)

    nxy = _strata(uv_fn, shape, pixel_filter, texel_size, samples, samples_per_texel)
    return integrate(
        lambda x, y: evaluate(uv_fn(x, y).reshape(-1, 2)), nxy, pixel_filter=pixel_filter, replicates=replicates,
        target_error=target_error, max_rounds=max_rounds, seed=seed,
    )


def integrate(
    evaluate_xy: Callable[[np.ndarray, np.ndarray], np.ndarray],
    strata: np.ndarray,
    *,
    pixel_filter: str = "box",
    replicates: int = 4,
    target_error: float | None = None,
    max_rounds: int = 3,
    seed: int = 0,
) -> Reference:
    """The integrator under :func:`reference`, for any signal of screen position (e.g. a whole scene).

    Args:
        evaluate_xy: f(x, y) -> (N, C) float64 values at N screen positions (flat float64 arrays).
        strata: (H, W, 2) int strata per axis (nx, ny) for each pixel (the image's shape is its shape).
        pixel_filter: "box" or "gaussian", as for :func:`reference`.
        replicates: independent jitterings (>= 2) for the standard error.
        target_error: if given, double the strata of pixels above it, round by round.
        max_rounds: most refinement rounds.
        seed: RNG seed of the jitter.
    """
    rng = np.random.default_rng(seed)
    hgt, wid = strata.shape[:2]
    ys, xs = np.meshgrid(np.arange(hgt), np.arange(wid), indexing="ij")
    corners = np.stack([xs, ys], axis=-1).reshape(-1, 2).astype(float)
    flat_n = strata.reshape(-1, 2).astype(np.int64).copy()
    image = stderr = None
    todo = np.arange(hgt * wid)
    for _round in range(max_rounds + 1):
        keys, inverse = np.unique(flat_n[todo], axis=0, return_inverse=True)
        for k, key in enumerate(keys):
            idx = todo[inverse.ravel() == k]
            est = _estimate(evaluate_xy, corners[idx], key, pixel_filter, replicates, rng)
            if image is None:
                image = np.full((hgt * wid, est.shape[-1]), np.nan)
                stderr = np.full(hgt * wid, np.nan)
            image[idx] = est.mean(axis=0)
            stderr[idx] = (est.std(axis=0, ddof=1) / np.sqrt(replicates)).max(axis=-1)
        if target_error is None:
            break
        todo = np.flatnonzero(stderr > target_error)
        if todo.size == 0 or _round == max_rounds:
            break
        flat_n[todo] *= 2
    converged = np.ones(hgt * wid, bool) if target_error is None else stderr <= target_error
    return Reference(
        image.reshape(hgt, wid, -1), stderr.reshape(hgt, wid), flat_n.reshape(hgt, wid, 2),
        converged.reshape(hgt, wid),
    )


@dataclass(frozen=True)
class TiltedPlane:
    """Closed-form perspective ground plane, for truths and tests that need no scene module.

    A pinhole camera at height 1 over the plane y = -1 looks down so that, along the centre column,
    the angle between the view ray and the plane's normal goes from ``near_angle`` (bottom row) to
    ``far_angle`` (top row), degrees. uv = R(rotation) (p_x, p_z) / tile + offset, p the hit point,
    R a rotation of the texture on the plane by ``rotation`` degrees (0: footprints aligned with the
    texture's axes); the texture repeats every ``tile`` world units. Screen x grows right, y grows
    down, pixel (i, j) covers [i, i+1) x [j, j+1).
    """

    width: int = 64
    height: int = 64
    near_angle: float = 80.0
    far_angle: float = 85.0
    tile: float = 2.0
    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name}: expected an integer >= 1, got {value!r}")
        if not 0.0 <= self.near_angle < self.far_angle < 90.0:  # 90°: the horizon, rays never hit
            raise ValueError(
                "near_angle, far_angle: expected 0 <= near_angle < far_angle < 90, "
                f"got {self.near_angle}, {self.far_angle}"
            )
        if not (np.isfinite(self.tile) and self.tile > 0):
            raise ValueError(f"tile: expected a finite number > 0, got {self.tile!r}")
        if not (np.isfinite(self.rotation) and np.isfinite(self.offset).all() and len(self.offset) == 2):
            raise ValueError(f"rotation, offset: expected finite values, got {self.rotation!r}, {self.offset!r}")

    def _to_uv(self, px: np.ndarray, pz: np.ndarray) -> np.ndarray:
        c, s = np.cos(np.radians(self.rotation)), np.sin(np.radians(self.rotation))
        return np.stack([c * px - s * pz, s * px + c * pz], axis=-1) / self.tile

    def _rays(self, x: np.ndarray, y: np.ndarray):
        lo, hi = np.radians(90.0 - self.far_angle), np.radians(90.0 - self.near_angle)
        pitch = 0.5 * (lo + hi)  # elevation below the horizon of the optical axis
        half = np.tan(0.5 * (hi - lo))
        k = 2.0 * half / self.height  # tan-space units per pixel (square pixels)
        sx = (np.asarray(x, float) - 0.5 * self.width) * k
        sy = (0.5 * self.height - np.asarray(y, float)) * k
        forward = np.array([0.0, -np.sin(pitch), np.cos(pitch)])
        up = np.array([0.0, np.cos(pitch), np.sin(pitch)])
        d = forward + sx[..., None] * np.array([1.0, 0.0, 0.0]) + sy[..., None] * up
        return d, k * np.array([1.0, 0.0, 0.0]), -k * up

    def uv(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Exact uv at screen positions: x.shape + (2,)."""
        d, _, _ = self._rays(x, y)
        p = d / -d[..., 1:2]
        return self._to_uv(p[..., 0], p[..., 2]) + np.asarray(self.offset)

    def derivatives(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exact (duv_dx, duv_dy) at screen positions (analytic derivative of :meth:`uv`)."""
        d, dd_dx, dd_dy = self._rays(x, y)
        out = []
        for dd in (dd_dx, dd_dy):
            # p = -d / d_y  =>  dp = -dd / d_y + d * dd_y / d_y^2
            dp = -dd / d[..., 1:2] + d * dd[1] / d[..., 1:2] ** 2
            out.append(self._to_uv(dp[..., 0], dp[..., 2]))
        return out[0], out[1]

    def pixel_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Screen positions of the pixel centres, each (height, width)."""
        return np.meshgrid(np.arange(self.width) + 0.5, np.arange(self.height) + 0.5, indexing="xy")
