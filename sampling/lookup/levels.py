"""Which mip levels a lookup reads: one rule per filter, from the largest λ of the lookup.

GL 4.6 §8.14.3: NEAREST_MIPMAP reads level ceil(λ + 1/2) − 1, LINEAR_MIPMAP levels floor(λ) and
floor(λ) + 1 (one level once frac(λ) = 0 or λ >= q). A profile's rounding knobs may round λ the
other way, so a profiled lookup builds one level more than floor(λ) + 1 covers.
"""

from __future__ import annotations

import numpy as np

from sampling.kernels.types import MAX_TEXTURE_LOD_BIAS
from sampling.sampler import Sampler


def clamped_bias(sampler: Sampler) -> float:
    """The sampler's bias clamped to ±MAX_TEXTURE_LOD_BIAS (GL 4.6 eq. 8.6)."""
    return float(np.clip(sampler.lod_bias, -MAX_TEXTURE_LOD_BIAS, MAX_TEXTURE_LOD_BIAS))


def levels_needed(sampler: Sampler, lam_max: float, q: int, exact: bool = True) -> int:
    """How many levels (from 0) a lookup reads when its largest λ is ``lam_max``.

    ``exact``: GL's level rules; False covers every rounding a profile may apply.
    """
    f = sampler.min_filter
    if not f.uses_mipmaps or not lam_max > 0.0:
        return 1
    lam_max = min(lam_max, q + 1.0)  # an infinite max_lod (allowed, as in GL) must not reach int()
    if not exact:
        return min(int(np.floor(min(lam_max, q))) + 1, q) + 1
    if f.blends_levels:
        if lam_max >= q:
            return q + 1
        d1 = int(np.floor(lam_max))
        return d1 + (2 if lam_max > d1 else 1)
    return min(max(int(np.ceil(lam_max + 0.5)) - 1, 0), q) + 1


def levels_for(sampler: Sampler, lam_base: np.ndarray, bias: float, q: int, *, exact: bool = True,
               finite_only: bool = False) -> int:  # fmt: skip
    """Levels a lookup reads given its λbase values, rounding λbase + bias as the kernel does.

    ``finite_only``: leave non-finite λbase out (cube lookups: the zero direction reads nothing).
    """
    if lam_base.size == 0 or not sampler.uses_mipmaps:
        return 1
    finite = lam_base[np.isfinite(lam_base)] if finite_only else lam_base
    if finite.size == 0:
        return 1
    dtype = lam_base.dtype.type
    lam_max = float(np.clip(dtype(np.max(finite)) + dtype(bias), sampler.min_lod, sampler.max_lod))
    return levels_needed(sampler, lam_max, q, exact)
