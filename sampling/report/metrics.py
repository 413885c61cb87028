"""Image error metrics against the ground truth, in linear light unless said otherwise.

Reports measure errors on :func:`display_range` images: linear values clamped to [0, 1], what a
display shows. An HDR environment's sun (radiance ~10^4) would otherwise make a handful of
mirror pixels the whole RMSE and hide every filter's difference everywhere else.

RMSE and PSNR are computed here (they are one line each); SSIM comes from scikit-image and FLIP
from NVIDIA's flip-evaluator, both maintained implementations of published metrics, so texsim
does not carry its own versions of them.
"""

from __future__ import annotations

import math

import numpy as np

from sampling.texture import linear_to_srgb


def display_range(image: np.ndarray) -> np.ndarray:
    """Linear values clamped to the displayable [0, 1], float64."""
    return np.clip(np.asarray(image, np.float64), 0.0, 1.0)


def rmse(image: np.ndarray, truth: np.ndarray, mask: np.ndarray | None = None) -> float:
    """Root-mean-square error over the pixels in ``mask`` (all by default), linear."""
    d = np.asarray(image, np.float64) - np.asarray(truth, np.float64)
    if mask is not None:
        d = d[mask]
    return float(np.sqrt(np.mean(d * d))) if d.size else 0.0


def psnr(image: np.ndarray, truth: np.ndarray, mask: np.ndarray | None = None, peak: float = 1.0) -> float:
    """Peak signal-to-noise ratio in dB (peak 1.0, linear); inf for identical images."""
    e = rmse(image, truth, mask)
    return math.inf if e == 0.0 else 20.0 * math.log10(peak / e)


def ssim(image: np.ndarray, truth: np.ndarray) -> float:
    """Mean structural similarity (scikit-image), on the sRGB-encoded images, as people see them."""
    from skimage.metrics import structural_similarity

    a = linear_to_srgb(image)
    b = linear_to_srgb(truth)
    win = min(7, *a.shape[:2])
    win -= 1 - win % 2  # odd window that fits small images
    if win < 3:
        return 1.0 if np.allclose(a, b) else 0.0
    return float(structural_similarity(b, a, channel_axis=-1, data_range=1.0, win_size=win))


def flip(image: np.ndarray, truth: np.ndarray) -> tuple[float, np.ndarray]:
    """Mean FLIP error (flip-evaluator, LDR, sRGB inputs) and the per-pixel FLIP map (H, W)."""
    import flip_evaluator

    ref = linear_to_srgb(truth).astype(np.float32)
    test = linear_to_srgb(image).astype(np.float32)
    error_map, mean, _ = flip_evaluator.evaluate(ref, test, "LDR", inputsRGB=True, applyMagma=False)
    error_map = np.asarray(error_map, np.float32)
    if error_map.ndim == 3:
        error_map = error_map[..., 0]
    return float(mean), error_map
