"""Every case of sampling.stress stays within its bound; the runner itself can see an error."""

import dataclasses

import numpy as np
import pytest

from sampling import Sampler, Texture, stress

CASES = stress.stress_cases()


def test_case_names_are_unique_and_units_known():
    names = [c.name for c in CASES]
    assert len(names) == len(set(names))
    assert {c.unit for c in CASES} <= set(stress.UNITS)
    groups = {"grazing", "derivatives", "large_uv", "lod", "sizes", "aniso", "ewa", "sat", "cube"}
    assert {c.group for c in CASES} == groups


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_float32_stays_within_its_bound(case):
    result = stress.run_case(case)
    assert result.samples > 0
    assert np.isfinite(result.max_error)
    assert result.passed, f"{case.name}: {result.max_error:.3g} {case.unit} > bound {case.bound:.3g}"


def test_runner_sees_float32_rounding():
    """Not vacuous: bilinear float32 differs from float64 by a few ulp, so a bound of 0 must fail."""
    case = next(c for c in CASES if c.name == "grazing/45deg")
    result = stress.run_case(dataclasses.replace(case, bound=0.0))
    assert 0.5 <= result.max_error <= case.bound and not result.passed


def test_units():
    tex = Texture(np.full((2, 2), 0.75, np.float32))
    inp = stress.StressInputs(tex, Sampler(border_color=(0, 0, 0, 2.0)), np.zeros((1, 2), np.float32))
    assert stress.full_scale(inp) == 2.0
    assert stress.ulp(2.0) == 2.0**-22


def test_input_rounding_grows_with_uv_but_kernel_error_does_not():
    """The float32 rounding of uv itself moves the exact result by ~|uv|·W·2^-24 texels; the kernel adds no more."""
    by_mag = {}
    for c in CASES:
        if c.name.startswith("large_uv/repeat/"):
            r = stress.run_case(c)
            by_mag[float(c.name.rsplit("/", 1)[1])] = r
    assert by_mag[1e4].extra["input_q8"] > 10 * by_mag[1e2].extra["input_q8"]
    assert max(r.max_error for r in by_mag.values()) <= stress.BILINEAR_ULP


@pytest.mark.parametrize("group,guard", [("aniso", 500.0), ("ewa", 100.0)])
def test_footprint_filters_stay_near_their_measured_error(group, guard):
    """The derived footprint bounds are worst cases (10^3-10^5 ulp); measured today <= 250 ulp (aniso at
    grazing angles: probes spread along a long d) and <= 25 ulp (EWA). Guard regressions at 2-4x that."""
    worst = max(stress.run_case(c).max_error for c in CASES if c.group == group)
    assert worst <= guard
