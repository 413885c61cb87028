"""texsim sweep: tasks on a LocalCluster and on a separately started Dask scheduler, the Parquet rows,
resuming, failures, bad input, and the sweep report opened in Chromium."""

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest
from sweep_rows import results as _results
from sweep_rows import rows as _rows

from sampling.cli import main
from sampling.sweep.aggregate import corpus_front, summarise
from sampling.sweep.spec import SpecError, load_spec, with_flags

COMMON = ["--truth-strata", "16"]
SPEC = """scenes = ["plane"]
textures = ["tex/*.png"]
sizes = ["32x24"]
filters = ["bilinear", "trilinear"]
derivatives = ["exact"]
repeats = 2
"""


def _textures(folder, rng):
    import imageio.v3 as iio

    folder.mkdir()
    iio.imwrite(folder / "noise.png", (rng.random((64, 48, 3)) * 255).astype(np.uint8))
    stripes = ((np.arange(96)[None, :] // 3 + np.arange(80)[:, None] // 5) % 2 * 255).astype(np.uint8)
    iio.imwrite(folder / "stripes.png", np.repeat(stripes[..., None], 3, axis=-1))
    # a valid header and cut-off pixel data: it passes the check before the sweep and fails its task
    whole = (folder / "noise.png").read_bytes()
    (folder / "broken.png").write_bytes(whole[: len(whole) // 2])


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    _textures(root / "tex", np.random.default_rng(29))
    (root / "spec.toml").write_text(SPEC)
    out = root / "out"
    cwd = os.getcwd()
    os.chdir(root)
    try:
        code = main(["sweep", "spec.toml", "--workers", "2", "--out", str(out), *COMMON])
    finally:
        os.chdir(cwd)
    return root, out, code


def test_each_task_writes_its_rows_and_the_broken_texture_is_a_recorded_failure(swept):
    root, out, code = swept
    assert code == 1  # one failed task
    rows = _rows(out)
    assert len(_results(out)) == 2
    assert sorted((r["texture"], r["name"]) for r in rows) == [
        ("noise.png", "bilinear"), ("noise.png", "trilinear"), ("stripes.png", "bilinear"),
        ("stripes.png", "trilinear")]  # fmt: skip
    for r in rows:
        assert (r["scene"], r["width"], r["height"], r["repeats"]) == ("plane", 32, 24, 2)
        assert r["machine_host"] and r["machine_cpu"] and r["machine_threads"] == 1  # one thread per worker
        assert r["time_s_q1"] <= r["time_s"] <= r["time_s_q3"] and r["dram_bytes_per_pixel"] > 0
    failures = list((out / "failures").glob("*.json"))
    assert len(failures) == 1
    failure = json.loads(failures[0].read_text())
    assert failure["texture"] == "broken.png" and "broken.png" in failure["error"] and "\n" not in failure["error"]
    state = json.loads((out / "sweep.json").read_text())["tasks"]
    assert sorted(t["state"] for t in state) == ["done", "done", "failed"]


def test_rows_hold_every_per_configuration_figure_of_the_tasks_results_json(swept):
    _, out, _ = swept
    rows = _rows(out)
    for task_id in {r["task_id"] for r in rows}:
        report = json.loads((out / "reports" / task_id / "results.json").read_text())
        # the studies `texsim compare` runs for the task's command line (none): no perceptual scores
        assert report["settings"]["studies"] == [] and not any("flip" in r for r in report["results"])
        mine = {r["name"]: r for r in rows if r["task_id"] == task_id}
        assert set(mine) == {r["name"] for r in report["results"]}
        for entry in report["results"]:
            for key, value in entry.items():
                cell = mine[entry["name"]][key]
                if isinstance(value, (dict, list)):
                    assert json.loads(cell) == value, key
                elif isinstance(value, float):
                    np.testing.assert_allclose(cell, value, rtol=1e-12, err_msg=key)
                else:
                    assert cell == value, key


def test_a_rerun_skips_complete_tasks_and_resumes_a_missing_one_without_duplicates(swept, capfd):
    root, out, _ = swept
    files = _results(out)
    before = {f.name: f.stat().st_mtime_ns for f in files}
    files[0].unlink()  # as if the sweep had stopped before this task finished
    (out / "results" / f".{files[1].name}.tmpXYZ.parquet").write_bytes(b"half a file")  # a write cut short
    cwd = os.getcwd()
    os.chdir(root)
    try:
        capfd.readouterr()
        code = main(["sweep", "spec.toml", "--workers", "1", "--out", str(out), *COMMON])
    finally:
        os.chdir(cwd)
    err = capfd.readouterr().err
    assert code == 1 and "3 tasks, 1 already done, 2 to run" in err  # the missing one and the failed one
    after = {f.name: f.stat().st_mtime_ns for f in (out / "results").glob("*.parquet")}  # the half file is gone
    assert set(after) == set(before) and after[files[1].name] == before[files[1].name]
    rows = _rows(out)
    assert len(rows) == 4 and len({(r["task_id"], r["name"]) for r in rows}) == 4


def test_the_sweep_report_opens_in_chromium_sorts_and_links_each_textures_report(swept):
    chromium = shutil.which("chromium")
    assert chromium, "no chromium on this machine: apt-get install chromium (README)"
    from playwright.sync_api import sync_playwright

    _, out, _ = swept
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu"])
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.goto((out / "index.html").as_uri())
        page.wait_for_load_state("load")
        plots = page.evaluate("Array.from(document.querySelectorAll('figure.plot svg')).map(s => "
                              "[s.closest('section').id, s.getBoundingClientRect().width, "
                              "s.querySelectorAll('g > title').length])")  # fmt: skip
        first = "document.querySelector('#configs tbody tr td').textContent"
        names = [page.evaluate(first)]
        for _ in range(2):  # sort by the box RMSE, then the other way
            page.click("#configs thead th:nth-child(5)")
            names.append(page.evaluate(first))
        links = page.evaluate("Array.from(document.querySelectorAll('#tasks a')).map(a => a.getAttribute('href'))")
        text = page.inner_text("body")
        browser.close()
    assert not errors, errors
    # the box plots, then one front plot per truth, drawn inline at their size: a box per
    # configuration and figure, a point per configuration and a line per texture and the corpus's
    assert [(section, tips) for section, _, tips in plots] == [("distributions", 2 * 5)] + [("front", 2 + 2 + 1)] * 2
    assert all(w >= 600 for _, w, _ in plots), plots
    files = ("distributions.svg", "front_rmse.svg", "front_rmse_gaussian.svg")
    assert all((out / "images" / f).is_file() for f in files)
    assert names[1] == "trilinear" and names[2] == "bilinear"  # trilinear's error is lower on both textures
    assert len(links) == 2 and all((out / link).is_file() for link in links)
    assert "broken.png" in text and "failed" in text


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_sweep_runs_on_a_separately_started_dask_scheduler_and_worker(tmp_path):
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    quiet = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                                 **quiet)  # fmt: skip
    worker = None
    try:
        worker = subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard"],
                                  **quiet)  # fmt: skip
        out = tmp_path / "out"
        argv = ["sweep", "--scenes", "plane", "--textures", "procedural:checkerboard:64,procedural:noise:32",
                "--sizes", "24x16", "--filters", "trilinear", "--derivatives", "exact", "--repeats", "1",
                "--scheduler", address, "--timeout", "30", "--out", str(out), *COMMON]  # fmt: skip
        assert main(argv) == 0
        rows = _rows(out)
        assert sorted(r["texture"] for r in rows) == ["checkerboard:64", "noise:32"]
        assert (out / "index.html").is_file()
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                proc.terminate()
        for proc in (worker, scheduler):
            if proc is not None:
                proc.wait(timeout=30)


@pytest.mark.parametrize(
    "spec, extra, message",
    [
        ('{"scenes": ["plane"], "filtres": ["bilinear"]}', [], "unknown key 'filtres'"),
        ('{"sizes": ["32x24"]}', [], "scenes: missing"),
        ('{"scenes": ["plane"], "filters": ["bilinear", "nosuch"]}', [], "filters: unknown filter 'nosuch'"),
        ('{"scenes": ["plane"], "derivatives": ["exactly"]}', [], "derivatives: unknown LOD source"),
        ('{"scenes": ["nosuch.json"]}', [], "nosuch.json: scene file not found"),
        ('{"scenes": ["plane"], "sizes": ["32by24"]}', [], "sizes: expected WxH"),
        ('{"scenes": ["plane"], "textures": ["none/*.png"]}', [], "textures: 'none/*.png' matches no file"),
        ('{"scenes": ["plane"], "textures": ["notimage.png"]}', [], "notimage.png: not a readable image"),
        ('{"scenes": ["plane"], "repeats": 0}', [], "repeats: expected an integer >= 1"),
        ('{"scenes": ["plane"]', [], "is not valid JSON"),
    ],
)
def test_bad_input_is_one_line_naming_the_field_exit_2_and_nothing_started(tmp_path, capfd, spec, extra, message):
    (tmp_path / "spec.json").write_text(spec)
    (tmp_path / "notimage.png").write_text("not a picture")
    out = tmp_path / "out"
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["sweep", "spec.json", "--out", str(out), *extra]) == 2
    finally:
        os.chdir(cwd)
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_a_scheduler_that_does_not_answer_or_an_out_with_foreign_files_is_refused(tmp_path, capfd):
    out = tmp_path / "out"
    start = time.perf_counter()
    argv = ["sweep", "--scenes", "plane", "--sizes", "8x8", "--filters", "bilinear", "--derivatives", "exact"]
    assert main([*argv, "--scheduler", f"tcp://127.0.0.1:{_free_port()}", "--timeout", "1", "--out", str(out)]) == 2
    assert time.perf_counter() - start < 20
    err = capfd.readouterr().err.strip().splitlines()
    assert "--scheduler: no Dask scheduler answered at tcp://127.0.0.1:" in err[-1] and not out.exists()
    out.mkdir()
    (out / "holiday.jpg").write_bytes(b"x")
    assert main([*argv, "--out", str(out)]) == 2
    assert "--out:" in capfd.readouterr().err and sorted(os.listdir(out)) == ["holiday.jpg"]
    (out / ".texsim-sweep").write_text("")
    assert main([*argv, "--out", str(out)]) == 2
    assert f"{out / 'holiday.jpg'} is not a sweep's file" in capfd.readouterr().err


def test_spec_flags_replace_the_specs_axes_and_lists_may_be_comma_separated(tmp_path):
    (tmp_path / "s.toml").write_text('scenes = ["plane", "spheres"]\nfilters = "bilinear, trilinear"\n')
    spec = with_flags(load_spec(str(tmp_path / "s.toml")), {"scenes": "default", "sizes": "8x8,16x16"})
    assert spec.scenes == ["default"] and spec.filters == ["bilinear", "trilinear"] and spec.sizes == ["8x8", "16x16"]
    with pytest.raises(SpecError, match="scenes: empty"):
        with_flags(spec, {"scenes": " , "})


def test_summaries_give_quartiles_cases_and_the_front_of_the_corpus_medians():
    rng = np.random.default_rng(3)
    rows = []
    for k in range(5):
        for name, err, t in (("slow-good", 0.01, 2e-3), ("fast-bad", 0.1, 1e-3), ("slow-bad", 0.2, 3e-3)):
            e = err * (1 + 0.1 * k) + rng.uniform(0, 1e-4)
            rows.append({"task_id": f"t{k}", "texture": f"x{k % 2}", "name": name, "family": "f", "rmse": e,
                         "rmse_gaussian": e, "time_s": t, "time_s_q1": 0.99 * t, "time_s_q3": 1.01 * t})  # fmt: skip
    summaries = summarise(rows)
    good = summaries[0]
    assert good.name == "slow-good" and good.tasks == 5
    np.testing.assert_allclose(good.stats["rmse"][2], sorted(r["rmse"] for r in rows if r["name"] == "slow-good")[2])
    assert good.cases == {"best": "t0", "median": "t2", "worst": "t4"}
    assert corpus_front(summaries) == ["fast-bad", "slow-good"]


def test_a_sweep_stopped_by_sigint_resumes_where_it_stopped_without_a_row_lost_or_duplicated(tmp_path):
    import signal

    out = tmp_path / "out"
    textures = ",".join(f"procedural:{n}:{s}" for n in ("checkerboard", "noise") for s in (16, 32, 48))
    argv = ["sweep", "--scenes", "plane", "--textures", textures, "--sizes", "16x16", "--filters", "bilinear",
            "--derivatives", "exact", "--repeats", "1", "--reports", "--out", str(out), *COMMON]  # fmt: skip
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    # A shell that starts pytest in the background has it ignore SIGINT, and a child keeps that:
    # the sweep gets Ctrl-C's default disposition back, as a terminal would give it.
    proc = subprocess.Popen([sys.executable, "-m", "sampling.cli", *argv, "--workers", "1"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while not (out / "results").is_dir() or not _results(out):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
    kept = {f.name: f.stat().st_mtime_ns for f in _results(out)}
    assert 1 <= len(kept) < 6, kept
    assert main([*argv, "--workers", "1"]) == 0
    rows = _rows(out)
    assert len(rows) == 6 and len({r["task_id"] for r in rows}) == 6
    assert all((out / "results" / name).stat().st_mtime_ns == ns for name, ns in kept.items())


def test_the_local_cluster_takes_the_sweeps_dask_settings_except_those_the_user_set():
    import dask.config

    from sampling.sweep.engine import dask_client

    with dask.config.set({"distributed.worker.profile.interval": "20ms"}), dask_client(None, 1, 10.0) as client:
        worker = client.run(lambda: (dask.config.get("distributed.worker.profile.interval"),
                                     dask.config.get("distributed.admin.tick.interval")))  # fmt: skip
        scheduler = client.run_on_scheduler(lambda dask_scheduler: {
            k: dask_scheduler.periodic_callbacks[k].callback_time for k in ("tick", "monitor")})  # fmt: skip
        saturation = client.run_on_scheduler(lambda dask_scheduler: dask_scheduler.WORKER_SATURATION)
    assert list(worker.values()) == [("20ms", "500ms")]  # the user's profile rate kept, the tick the sweep's
    assert scheduler == {"tick": 500, "monitor": 2000} and saturation == 1.0  # milliseconds


def test_a_small_sweep_writes_its_reports_as_it_runs_and_keeps_only_the_cases_the_index_links(tmp_path, monkeypatch):
    """Five tasks of one configuration: the three cases' reports, written in the one pass (no second run)."""
    from sampling.commands import sweep as sweep_command

    def no_second_pass(*args, **kwargs):
        raise AssertionError("the sweep ran tasks again for their reports")

    monkeypatch.setattr(sweep_command, "_run_reports", no_second_pass)
    out = tmp_path / "out"
    textures = ",".join(f"procedural:{n}:{s}" for n, s in (("checkerboard", 16), ("checkerboard", 48), ("noise", 16),
                                                            ("noise", 32), ("noise", 48)))  # fmt: skip
    assert main(["sweep", "--scenes", "plane", "--textures", textures, "--sizes", "16x16", "--filters", "bilinear",
                 "--derivatives", "exact", "--repeats", "1", "--workers", "1", "--out", str(out), *COMMON]) == 0
    rows = _rows(out)
    assert len({r["task_id"] for r in rows}) == 5
    (cases,) = [s.cases for s in summarise(rows)]
    assert sorted(p.name for p in (out / "reports").iterdir()) == sorted(set(cases.values()))
    index = (out / "index.html").read_text()
    for task_id in cases.values():
        assert f"reports/{task_id}/index.html" in index
