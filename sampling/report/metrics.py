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
import os
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import numpy as np

from sampling._console import thread_only_progress_lock
from sampling.texture import linear_to_srgb


def display_range(image: np.ndarray) -> np.ndarray:
    """Linear values clamped to the displayable [0, 1], float64."""
    return np.clip(np.asarray(image, np.float64), 0.0, 1.0)


def rmse(image: np.ndarray, truth: np.ndarray) -> float:
    """Root-mean-square error over every pixel and channel, linear."""
    d = np.asarray(image, np.float64) - np.asarray(truth, np.float64)
    return float(np.sqrt(np.mean(d * d))) if d.size else 0.0


def psnr(image: np.ndarray, truth: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB (peak 1.0, linear); inf for identical images."""
    e = rmse(image, truth)
    return math.inf if e == 0.0 else 20.0 * math.log10(1.0 / e)


def ssim(image: np.ndarray, truth: np.ndarray) -> float:
    """Mean structural similarity (scikit-image), on the sRGB-encoded images, as people see them."""
    return _ssim_srgb(_srgb32(image), _srgb32(truth))


def flip(image: np.ndarray, truth: np.ndarray) -> tuple[float, np.ndarray]:
    """Mean FLIP error (flip-evaluator, LDR, sRGB inputs) and the per-pixel FLIP map (H, W)."""
    return _flip_srgb(_srgb32(image), _srgb32(truth))


def perceptual_scores(image: np.ndarray, truth: np.ndarray) -> tuple[float, float, np.ndarray]:
    """(SSIM, mean FLIP, FLIP map) of ``image`` against ``truth``, both sRGB-encoded once."""
    a, b = _srgb32(image), _truth_srgb32(truth)
    mean, error_map = _flip_srgb(a, b)
    return _ssim_srgb(a, b), mean, error_map


_TRUTH_SRGB: dict[bytes, np.ndarray] = {}


def _truth_srgb32(truth: np.ndarray) -> np.ndarray:
    # A report scores every filter against the same truth: its encoding (~35 ms at 640x400) is
    # kept, keyed by a digest of its bytes (~2 ms), for the next filter on the same process.
    import hashlib

    key = (
        hashlib.blake2b(np.ascontiguousarray(truth).view(np.uint8), digest_size=16).digest() + str(truth.shape).encode()
    )
    cached = _TRUTH_SRGB.get(key)
    if cached is None:
        _TRUTH_SRGB.clear()  # one truth at a time (box); the Gaussian one is not scored perceptually
        cached = _TRUTH_SRGB[key] = _srgb32(truth)
    return cached


def _srgb32(image: np.ndarray) -> np.ndarray:
    # float32 halves SSIM's filtering time; its mean moves by ~1e-6, far below any filter's difference.
    return linear_to_srgb(image).astype(np.float32)


def _ssim_srgb(a: np.ndarray, b: np.ndarray) -> float:
    from skimage.metrics import structural_similarity

    win = min(7, *a.shape[:2])
    win -= 1 - win % 2  # odd window that fits small images
    if win < 3:
        return 1.0 if np.allclose(a, b) else 0.0
    return float(structural_similarity(b, a, channel_axis=-1, data_range=1.0, win_size=win))


def _flip_srgb(test: np.ndarray, ref: np.ndarray) -> tuple[float, np.ndarray]:
    import flip_evaluator

    error_map, mean, _ = flip_evaluator.evaluate(ref, test, "LDR", inputsRGB=True, applyMagma=False)
    error_map = np.asarray(error_map, np.float32)
    if error_map.ndim == 3:
        error_map = error_map[..., 0]
    return float(mean), error_map


class ScoreWorkers:
    """SSIM and FLIP of many images against their truths, computed beside the caller.

    FLIP's implementation runs on one thread and holds the GIL (about 0.4 s for 640x400 here), so a
    report's 27 filters would spend longer in FLIP than in all their renders; worker processes
    score the images while the caller renders the next ones. With ``workers=0`` every score is
    computed at once in the caller (for small images a process's start costs more than it saves).

    Args:
        workers: worker processes (0: none).
    """

    def __init__(self, workers: int = 0):
        self._pool = None
        self._pending: dict[str, Any] = {}
        self._images: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        if workers > 0:
            from concurrent.futures import ProcessPoolExecutor

            from sampling.report.workers import end_with_parent, main_module_hidden, spawn_context

            self._pool = ProcessPoolExecutor(workers, mp_context=spawn_context(), initializer=end_with_parent,
                                             initargs=(os.getpid(),))
            with main_module_hidden():
                for _ in range(workers):  # start the workers (and their imports) now, while the caller works
                    self._pool.submit(_warm_up)

    def submit(self, key: str, image: np.ndarray, truth: np.ndarray) -> None:
        """Score display-range ``image`` against ``truth`` under ``key`` (both sent as float32)."""
        image, truth = image.astype(np.float32), truth.astype(np.float32)
        if self._pool is not None:
            try:
                self._pending[key] = self._pool.submit(perceptual_scores, image, truth)
                self._images[key] = (image, truth)
                return
            except BrokenProcessPool:
                self._pool = None
        self._pending[key] = perceptual_scores(image, truth)

    def result(self, key: str) -> tuple[float, float, np.ndarray]:
        """(SSIM, mean FLIP, FLIP map) of the image submitted under ``key`` (waits for it)."""
        value = self._pending[key]
        if isinstance(value, tuple):
            return value
        try:
            return value.result()
        except BrokenProcessPool:  # a worker could not start or died: score here instead
            self._pending[key] = perceptual_scores(*self._images[key])
            return self._pending[key]

    def done(self) -> float:
        """Share in [0, 1] of the submitted images already scored."""
        if not self._pending:
            return 1.0
        return sum(isinstance(v, tuple) or v.done() for v in self._pending.values()) / len(self._pending)

    def close(self) -> None:
        """Stop the workers (after the scores still pending)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._images.clear()

    def __enter__(self) -> ScoreWorkers:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _warm_up() -> None:
    thread_only_progress_lock()
    import flip_evaluator  # noqa: F401
    import skimage.metrics  # noqa: F401
