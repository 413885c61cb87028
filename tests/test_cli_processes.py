"""``texsim`` under concurrent runs and signals: whole reports only, one line, exit 130 / 143, nothing left.

The runs that get a signal are subprocesses paused at a chosen point by a patched function (it
writes a "ready" file, then sleeps), so the signal lands exactly where it should; sizes are tiny.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from sampling import cli
from sampling._outdir import StagedFolder

TINY = ["--scene", "plane", "--size", "16x12", "--repeats", "1", "--truth-strata", "16"]

# The run's SIGINT is Python's KeyboardInterrupt, as for a terminal's foreground job, whatever this
# process inherited: a shell starts background jobs (and so pytest and its children) with SIGINT ignored.
# The "ready" file appears whole (written aside, then renamed): the test reads it as soon as it exists.
PAUSE = """
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.default_int_handler)
def say_ready(text=""):
    path = os.environ["TEXSIM_TEST_READY"]
    with open(path + ".part", "w") as fh:
        fh.write(text)
    os.replace(path + ".part", path)
def pause_after(real):
    def paused(*args, **kwargs):
        out = real(*args, **kwargs)
        say_ready()
        time.sleep(60)
        return out
    return paused
"""


def _start(tmp_path, patch: str, argv: list[str]) -> tuple[subprocess.Popen, str]:
    script = tmp_path / "run.py"
    run = "\nfrom sampling.cli import main\nsys.exit(main(sys.argv[1:]))\n"
    script.write_text(PAUSE + textwrap.dedent(patch) + run)
    ready = str(tmp_path / "ready")
    env = {**os.environ, "TEXSIM_TEST_READY": ready}
    proc = subprocess.Popen([sys.executable, str(script), *argv], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while not os.path.exists(ready):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"the run never reached the pause: {proc.communicate()}")
        time.sleep(0.05)
    return proc, ready


def _ended_with_one_line(proc, code: int, words: str) -> None:
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == code, (out, err)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.replace("\r", "\n").strip().splitlines()[-1] == f"texsim: {words}", err


def _an_old_report(folder) -> None:
    (folder / "images").mkdir(parents=True)
    (folder / "results.json").write_text('{"old": true}')
    (folder / "index.html").write_text("old page")
    (folder / "images" / "old_filter.png").write_bytes(b"old")


@pytest.mark.parametrize("sig,code,words", [(signal.SIGTERM, 143, "terminated (SIGTERM)"),
                                            (signal.SIGINT, 130, "interrupted")])  # fmt: skip
def test_a_signal_during_a_png_write_leaves_no_file(tmp_path, sig, code, words):
    out = tmp_path / "out"
    out.mkdir()
    patch = "import imageio.v3 as iio\niio.imwrite = pause_after(iio.imwrite)\n"
    proc, _ = _start(tmp_path, patch, ["render", "--scene", "plane", "--size", "8x6", "--out", str(out / "w.png")])
    assert len(os.listdir(out)) == 1  # the hidden temporary file, written, not yet renamed
    proc.send_signal(sig)
    _ended_with_one_line(proc, code, words)
    assert os.listdir(out) == []


def test_a_held_report_folder_refuses_a_second_run_and_a_terminated_run_changes_nothing(tmp_path, capsys):
    out = tmp_path / "rep"
    _an_old_report(out)
    before = sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))
    patch = "from sampling.report import writer\nwriter.write_index = pause_after(writer.write_index)\n"
    proc, _ = _start(tmp_path, patch, ["compare", *TINY, "--filters", "nearest", "--out", str(out)])
    # the first run has written its whole report (into its staging folder) and holds the lock
    assert cli.main(["compare", *TINY, "--filters", "bilinear", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"another texsim run (pid {proc.pid}" in err[0], err
    proc.send_signal(signal.SIGTERM)
    _ended_with_one_line(proc, 143, "terminated (SIGTERM)")
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == before
    assert (out / "results.json").read_text() == '{"old": true}'
    assert sorted(os.listdir(tmp_path)) == ["ready", "rep", "run.py"]  # no staging folder, no lock


def test_a_new_report_replaces_the_old_one_whole(tmp_path):
    out = tmp_path / "rep"
    _an_old_report(out)
    assert cli.main(["compare", *TINY, "--filters", "nearest", "--out", str(out)]) == 0
    report = json.loads((out / "results.json").read_text())
    assert [r["name"] for r in report["results"]] == ["nearest"]
    images = sorted(os.listdir(out / "images"))
    assert "old_filter.png" not in images and "nearest.png" in images
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_a_stale_lock_of_a_dead_run_is_taken_over(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out = tmp_path / "rep"
    (tmp_path / ".rep.lock").write_text(f"{dead.pid}\n")
    (tmp_path / ".rep.staging-left").mkdir()  # what a killed run leaves
    (tmp_path / ".rep.staging-left" / "truth.png").write_bytes(b"half")
    assert cli.main(["compare", *TINY, "--filters", "nearest", "--out", str(out)]) == 0
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_a_folder_with_other_files_is_not_replaced(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert cli.main(["compare", *TINY, "--filters", "nearest", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'notes.txt'" in err[0] and "--out" in err[0], err
    assert os.listdir(tmp_path) == ["notes.txt"]


def test_the_lock_is_exclusive_and_released(tmp_path):
    from sampling._outdir import FolderBusyError

    with StagedFolder(tmp_path / "rep") as held:
        with pytest.raises(FolderBusyError, match=f"pid {os.getpid()}"):
            StagedFolder(tmp_path / "rep").acquire()
        (tmp_path / "rep").mkdir()
        (tmp_path / "rep" / "results.json").write_text("old")
        with open(os.path.join(held.staging(), "results.json"), "w") as fh:
            fh.write("new")
        held.commit()
    assert (tmp_path / "rep" / "results.json").read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["rep"]


def test_ctrl_c_ends_the_score_workers_and_the_kernel_warmer(tmp_path):
    patch = """
    import json
    from sampling.report import runner
    runner.cached_modules = lambda: 0  # as with an empty kernel cache: the kernel warmer starts
    pids = []
    class Recorded(runner.KernelWarmer):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            pids.append(self._process.pid)
    def paused(configs, batches, truths, scorer, work, clock):
        pids.extend(scorer._pool._processes)
        say_ready(json.dumps(pids))
        time.sleep(60)
    runner.KernelWarmer = Recorded
    runner.scene_truths = lambda *args, **kwargs: (None, None)
    runner._render_configs = paused
    """
    # SSIM and FLIP (the score workers) run with the perceptual study
    argv = ["compare", *TINY, "--size", "200x200", "--filters", "nearest,bilinear,trilinear", "--study", "perceptual",
            "--out", str(tmp_path / "rep")]  # fmt: skip
    proc, ready = _start(tmp_path, patch, argv)
    with open(ready) as fh:
        pids = json.load(fh)
    assert len(pids) == 3, pids  # two score workers and the kernel warmer
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole process group
    _ended_with_one_line(proc, 130, "interrupted")
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert sorted(os.listdir(tmp_path)) == ["ready", "run.py"]
