"""The report's time axis and console: recorded lookups replayed, interleaved timings, progress, warnings.

Nothing here is timed: clocks are injected, and only structure and bookkeeping are checked.
"""

import itertools
import os
import warnings

import numpy as np
import pytest

from sampling.report import select_configs
from sampling.report.progress import WorkProgress
from sampling.report.replay import record_lookups, replay_frame
from sampling.report.replay_timing import time_replays
from sampling.report.runner import OVERHEAD_LOOKUPS, run_comparison
from sampling.report.timing import Spread, interleaved, same_work_agrees, spread
from sampling.scene import render
from sampling.scene.render import resolve_scene


def counting_clock(step=1.0):
    ticks = itertools.count()
    return lambda: next(ticks) * step


@pytest.fixture(scope="module")
def small_default():
    scene = resolve_scene("default").with_resolution(32, 20)
    base = render(scene, filter="bilinear")
    return scene, base


def test_spread_quartiles_bracket_the_median():
    rng = np.random.default_rng(4)
    for n in (1, 2, 5, 8):
        s = spread(list(rng.uniform(1.0, 2.0, n)))
        assert s.min <= s.q1 <= s.median <= s.q3 and s.samples == n
    assert spread([3.0, 1.0, 2.0]) == Spread(2.0, 1.5, 2.5, 1.0, 3)
    with pytest.raises(ValueError, match="samples"):
        spread([])


def test_same_work_agrees_within_spread_or_tolerance():
    a = Spread(1.00, 0.95, 1.05, 0.9, 5)
    assert same_work_agrees(a, Spread(1.08, 1.07, 1.09, 1.0, 5))  # 8 % apart
    assert same_work_agrees(a, Spread(1.3, 1.0, 1.5, 1.0, 5))  # 30 % apart, but inside a 0.5 spread
    assert not same_work_agrees(a, Spread(1.3, 1.29, 1.31, 1.2, 5))


def test_interleaved_runs_every_item_once_per_round_in_order():
    calls, seen = [], []
    clocks = (counting_clock(), counting_clock(0.25))
    wall, cpu = interleaved(["a", "b", "c"], calls.append, 3, clocks=clocks, after_each=lambda *rk: seen.append(rk))
    assert calls == ["a", "b", "c"] * 3
    assert seen == [(r, k) for r in range(3) for k in range(3)]
    assert wall == [[1.0] * 3] * 3  # each timing spans one tick of each injected clock
    assert cpu == [[0.25] * 3] * 3


def test_no_garbage_collection_runs_inside_a_timing_and_the_collector_comes_back_on():
    import gc

    states = []
    with pytest.raises(RuntimeError):
        interleaved(["a", "b"], lambda item: states.append(gc.isenabled()) or (item == "b" and _raise()), 1)
    assert states == [False, False]
    assert gc.isenabled()  # restored, after an item that raised too


def _raise():
    raise RuntimeError("an item that fails")


def test_replayed_frame_is_the_render(small_default):
    scene, base = small_default
    batches = record_lookups(base)
    assert sum(b.lookups for b in batches) == base.image.shape[0] * base.image.shape[1]
    for config in select_configs("trilinear,aniso4-gl,cube-clamped,profile-hw8"):
        frame = replay_frame(batches, config.sampler, config.seamless)
        ref = render(scene, filter=config.sampler, seamless=config.seamless)
        np.testing.assert_array_equal(frame.image, ref.image, err_msg=config.name)
        np.testing.assert_array_equal(frame.texels, ref.texels, err_msg=config.name)
        np.testing.assert_array_equal(frame.probes, ref.probes, err_msg=config.name)
        np.testing.assert_array_equal(frame.lod, ref.lod, err_msg=config.name)


def test_tiny_batches_keep_the_first_lookups_of_each_material(small_default):
    _, base = small_default
    full, tiny = record_lookups(base), record_lookups(base, limit=OVERHEAD_LOOKUPS)
    assert [b.name for b in tiny] == [b.name for b in full]
    for f, t in zip(full, tiny, strict=True):
        assert t.lookups == min(OVERHEAD_LOOKUPS, f.lookups)
        np.testing.assert_array_equal(t.request.pixels, f.request.pixels[: t.lookups])


def test_time_replays_structure_with_an_injected_clock(small_default):
    _, base = small_default
    configs = select_configs("nearest,trilinear")
    batches, tiny = record_lookups(base), record_lookups(base, limit=4)
    rows = time_replays(configs, batches, tiny, repeats=3, clock=counting_clock(0.5), cpu_clock=counting_clock(2.0))
    lookups = sum(b.lookups for b in batches)
    for row in rows:
        # every material's batch is one tick of each clock; the tiny batches together are one tick
        assert row["time_s"] == pytest.approx(2.0 * len(batches))
        assert row["time_s_min"] <= row["time_s_q1"] <= row["time_s"] <= row["time_s_q3"]
        assert row["overhead_s"] == pytest.approx(2.0)
        assert row["lookups"] == lookups
        assert row["ns_per_pixel"] == pytest.approx((row["time_s"] - row["overhead_s"]) / lookups * 1e9)
        assert set(row["time_s_by_material"]) == {b.name for b in batches}
        assert row["wall_s_q1"] <= row["wall_s"] <= row["wall_s_q3"]
        assert row["wall_s"] == pytest.approx(0.5 * len(batches))


def test_work_progress_counts_seconds_of_work():
    clock = counting_clock(2.0)
    updates = []
    work = WorkProgress(lambda w: updates.append(w.label), clock=clock)
    work.plan("truth", 10.0)
    work.plan("filters", 4.0)
    assert work.total_s == 14.0 and work.done_s == 0.0
    work.start("truth")
    work.fraction(0.5)
    assert work.done_s == 5.0 and work.remaining_s == 9.0
    assert work.finish() == 2.0  # one tick: the truth was cached
    assert work.total_s == 6.0 and work.done_s == 2.0
    work.plan("filters", 1.0)  # re-estimated from what was measured
    work.start("filters")
    work.fraction(2.0)  # clamped
    assert work.done_s == 3.0 and work.remaining_s == 0.0
    work.finish()
    assert work.durations() == {"truth": 2.0, "filters": 2.0}
    assert "truth" in updates and "filters" in updates
    with pytest.raises(ValueError, match="finished"):
        work.plan("truth", 1.0)
    with pytest.raises(KeyError, match="planned"):
        work.start("nothing")


def test_collect_warnings_shows_each_message_once_on_one_line():
    from sampling._console import collect_warnings

    echoed = []
    for _ in range(2):  # a second block sees the same warnings again (no once-per-location registry)
        with collect_warnings(echoed.append) as caught:
            for _ in range(3):
                warnings.warn("cube maps have no SAT\n   filter", stacklevel=1)
            warnings.warn("another", RuntimeWarning, stacklevel=1)
        assert caught == ["cube maps have no SAT filter", "another"]
    assert echoed == caught * 2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning), collect_warnings(echoed.append):
            warnings.warn("errors stay errors", stacklevel=1)


def test_warp_driver_notice_is_dropped_and_other_output_kept(capfd):
    from sampling import _warp

    class FakeWarp:
        @staticmethod
        def init():
            os.write(2, b"Warp CUDA warning: Could not find or load the NVIDIA CUDA driver. GPU execution will "
                        b"not be available.\nsomething else\n")  # fmt: skip

    _warp._init_without_driver_notice(FakeWarp)
    err = capfd.readouterr().err
    assert "CUDA driver" not in err and "something else" in err
    assert _warp.wants_cuda("cuda:0") and _warp.wants_cuda("CUDA") and not _warp.wants_cuda("cpu")
    assert not _warp.wants_cuda(None)


def test_score_workers_match_the_inline_scores():
    from sampling.report.metrics import ScoreWorkers, flip, ssim

    rng = np.random.default_rng(7)
    truth = rng.uniform(0, 1, (24, 32, 3))
    image = np.clip(truth + rng.normal(0, 0.05, truth.shape), 0, 1)
    with ScoreWorkers(0) as inline, ScoreWorkers(1) as pool:
        for scorer in (inline, pool):
            scorer.submit("a", image, truth)
        got, want = pool.result("a"), inline.result("a")
        assert pool.done() == 1.0
    assert got[:2] == want[:2]
    np.testing.assert_array_equal(got[2], want[2])
    # float32 inputs move the scores far less than any two filters differ
    assert want[0] == pytest.approx(ssim(image, truth), abs=1e-5)
    assert want[1] == pytest.approx(flip(image, truth)[0], abs=1e-5)


def test_run_comparison_collects_warnings_and_the_command():
    configs = select_configs("trilinear,sat")
    cmp = run_comparison("default", configs, size=(24, 16), repeats=2, truth_max_strata=16,
                         on_warning=lambda text: None, command="texsim compare --size 24x16")  # fmt: skip
    assert cmp.command == "texsim compare --size 24x16"
    assert sum("no SAT filter" in w for w in cmp.warnings) == 1
    assert all("\n" not in w for w in cmp.warnings)
    keys = {"time_s", "time_s_min", "time_s_q1", "time_s_q3", "ns_per_pixel", "overhead_s", "compile_s", "lookups",
            "wall_s", "wall_s_q1", "wall_s_q3"}  # fmt: skip
    for r in cmp.runs:
        assert keys <= set(r.numbers)
        assert r.numbers["lookups"] == 24 * 16
        assert r.flip_map is not None and r.flip_map.shape == (16, 24)
    assert cmp.settings["timing"]["lookups"] == 24 * 16


def test_kernel_warmer_runs_the_lookups_and_stops():
    import multiprocessing
    import pickle
    import threading

    from sampling.report.workers import KernelWarmer, scene_pickle, warm_kernels

    scene = resolve_scene("plane").with_resolution(16, 12)
    data = scene_pickle(scene)
    assert pickle.loads(data).camera.resolution == (16, 12)
    stop, stopper = multiprocessing.Pipe(duplex=False)
    configs = [(c.sampler, c.seamless) for c in select_configs("trilinear,nearest")]
    warm_kernels(data, configs, "cpu", stop)  # in this process: it must simply run through
    stopper.close()
    warm_kernels(data, configs, "cpu", stop)  # stopped: returns after the base render
    assert scene_pickle(threading.Lock()) is None
    warmer = KernelWarmer(data, select_configs("trilinear,nearest"), "cpu")
    pid = warmer._process.pid
    warmer.stop(timeout_s=0.5)
    assert warmer._process is None  # joined, closed and dropped with its pipe
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    warmer.stop()  # a second stop is harmless


def test_floor_replay_reads_the_inputs_and_writes_constants(small_default):
    from sampling.lookup.floor import floor_lookups

    _, base = small_default
    batches = record_lookups(base)
    with floor_lookups():
        frame = replay_frame(batches, {}, True)
    lit = np.isin(base.rays.material_id, [base.scene.material_names.index(b.name) for b in batches
                                          if b.request.material.kind in ("textured", "mirror")])  # fmt: skip
    lit |= base.rays.prim_id < 0  # the environment background is a cube lookup too
    assert np.all(frame.image[lit] == 0.0) and np.all(frame.texels[lit] == 0) and np.all(frame.probes[lit] == 1)
    assert np.isfinite(frame.lod[lit]).all()  # written: outputs start poisoned under the tests
    normal = replay_frame(batches, {}, True)
    assert normal.image[lit].any()  # outside the floor the same batches filter again
    configs = select_configs("nearest,trilinear")
    floor = {}
    rows = time_replays(configs, batches, record_lookups(base, limit=4), repeats=3, clock=counting_clock(0.5),
                        cpu_clock=counting_clock(2.0), floor_out=floor)  # fmt: skip
    assert floor["floor_s"] == pytest.approx(2.0) and floor["floor_s_q1"] <= floor["floor_s"] <= floor["floor_s_q3"]
    assert rows[0]["time_s"] == pytest.approx(2.0 * len(batches))  # the floor item leaves the rows as they were
