"""The noise-aware Pareto front on synthetic timings (no rendering)."""

import math

import numpy as np
import pytest

from sampling.report.pareto import Timing, cheapest_within, dominates, front_of_rows, noise_aware_front


def t(median, spread, error):
    return Timing(median, median - spread, median + spread, error)


def test_a_faster_run_inside_the_spread_does_not_dominate():
    slow_but_overlapping = t(1.05, 0.1, 0.20)
    fast = t(1.00, 0.1, 0.10)
    assert not dominates(fast, slow_but_overlapping)
    assert noise_aware_front([fast, slow_but_overlapping]) == [0, 1]


def test_faster_beyond_both_spreads_and_as_accurate_dominates():
    fast = t(1.0, 0.1, 0.10)
    slow = t(2.0, 0.1, 0.10)  # equal error: at least as accurate counts
    assert dominates(fast, slow) and not dominates(slow, fast)
    assert noise_aware_front([slow, fast]) == [1]


def test_a_less_accurate_faster_run_never_dominates():
    assert not dominates(t(1.0, 0.0, 0.2), t(5.0, 0.0, 0.1))
    assert noise_aware_front([t(1.0, 0.0, 0.2), t(5.0, 0.0, 0.1)]) == [0, 1]


def test_spreads_that_just_touch_do_not_decide():
    a = Timing(1.0, 0.9, 1.5, 0.1)
    b = Timing(2.0, 1.5, 2.5, 0.2)  # a.q3 == b.q1: not beyond the spread
    assert not dominates(a, b)
    assert not dominates(a, Timing(2.0, 1.5, 2.5, 0.2)) and dominates(a, Timing(2.0, 1.51, 2.5, 0.2))


def test_nan_errors_neither_dominate_nor_join_the_front():
    rows = [t(1.0, 0.0, math.nan), t(2.0, 0.0, 0.1)]
    assert noise_aware_front(rows) == [1]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_without_spread_the_rule_is_the_classic_front(seed):
    rng = np.random.default_rng(seed)
    times, errs = rng.random(30), rng.random(30)
    classic = [i for i in range(30) if not any(times[j] < times[i] and errs[j] <= errs[i] for j in range(30))]
    got = noise_aware_front([Timing(a, a, a, e) for a, e in zip(times, errs, strict=True)])
    assert sorted(got) == sorted(classic)
    assert [times[i] for i in got] == sorted(times[i] for i in got)


def test_wider_spreads_only_grow_the_front():
    rng = np.random.default_rng(5)
    times, errs = rng.random(40), rng.random(40)
    fronts = [
        set(noise_aware_front([t(a, s, e) for a, e in zip(times, errs, strict=True)])) for s in (0.0, 0.02, 0.1, 1.0)
    ]
    assert all(a <= b for a, b in zip(fronts, fronts[1:], strict=False))
    assert fronts[-1] == set(range(40))


def test_rows_fall_back_to_the_median_and_the_cheapest_within_tolerance():
    rows = [
        {"name": "a", "time_s": 1.0, "rmse": 0.100},
        {"name": "b", "time_s": 2.0, "time_s_q1": 1.9, "time_s_q3": 2.1, "rmse": 0.050},
        {"name": "c", "time_s": 3.0, "time_s_q1": 2.0, "time_s_q3": 4.0, "rmse": 0.049},
        {"name": "d", "time_s": 9.0, "rmse": 0.048},
    ]
    assert [rows[i]["name"] for i in front_of_rows(rows)] == ["a", "b", "c", "d"]
    rows[3]["rmse"] = 0.05
    assert "d" not in [rows[i]["name"] for i in front_of_rows(rows)]  # b is as accurate and clearly faster
    assert rows[cheapest_within(rows, tolerance=0.10)]["name"] == "b"
    assert rows[cheapest_within(rows, tolerance=1.5)]["name"] == "a"
    assert cheapest_within([], tolerance=0.1) is None
