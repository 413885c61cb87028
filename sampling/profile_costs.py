"""What implementation profiles save and cost: one lookup run under several profiles, against ``spec``."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from sampling.profiles import PROFILES, SPEC, Profile, resolve
from sampling.sample import sample


@dataclass(frozen=True)
class ProfileCost:
    """What one profile saves and costs on one workload (a row of the report's profile section).

    Attributes:
        profile: the profile's name.
        max_err_spec: max abs difference from the ``spec`` profile's result.
        mean_err_spec: mean abs difference from ``spec``.
        max_err_truth: max abs difference from the ground truth (NaN when none was given).
        mean_err_truth: mean abs difference from the ground truth (NaN when none was given).
        texels: texel reads per sample (mean); the taps a knob such as brilinear saves.
        levels: mip levels read per sample (mean).
        seconds: best wall time of the lookup over the repeats.
    """

    profile: str
    max_err_spec: float
    mean_err_spec: float
    max_err_truth: float
    mean_err_truth: float
    texels: float
    levels: float
    seconds: float


def compare_profiles(texture, sampler, uv, duv_dx=None, duv_dy=None, *, lod=None, profiles=tuple(PROFILES),
                     ground_truth: np.ndarray | None = None, repeats: int = 3) -> list[ProfileCost]:
    """Run one lookup under several profiles and measure each against ``spec`` and the ground truth.

    Args:
        texture: as for ``sampling.sample``.
        sampler: the sampler state; its own profile is replaced by each of ``profiles``.
        uv: as for ``sampling.sample``.
        duv_dx: as for ``sampling.sample``.
        duv_dy: as for ``sampling.sample``.
        lod: as for ``sampling.sample``.
        profiles: names or :class:`Profile` objects.
        ground_truth: optional reference colours of the result's shape (e.g. a supersampled render).
        repeats: timing repeats (the best is kept; the first call also compiles).

    Returns:
        One :class:`ProfileCost` per profile, in order.
    """
    def run(prof: Profile):
        s = dataclasses.replace(sampler, profile=prof)
        best = float("inf")
        for _ in range(max(1, repeats)):
            t0 = time.perf_counter()
            colours, st = sample(texture, s, uv, duv_dx, duv_dy, lod=lod, stats=True)
            best = min(best, time.perf_counter() - t0)
        return colours.astype(np.float64), st, best

    spec_colours = run(SPEC)[0]
    rows = []
    for p in profiles:
        prof = resolve(p)
        colours, st, seconds = run(prof)
        err = np.abs(colours - spec_colours)
        if ground_truth is None:
            truth_max = truth_mean = float("nan")
        else:
            e = np.abs(colours - np.asarray(ground_truth, dtype=np.float64))
            truth_max, truth_mean = float(e.max()), float(e.mean())
        rows.append(ProfileCost(prof.name, float(err.max()), float(err.mean()), truth_max, truth_mean,
                                float(st.texels.mean()), float(st.levels.mean()), seconds))
    return rows
