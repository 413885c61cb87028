"""A sweep's tasks: one ``texsim compare`` each, built on the client and run on a Dask worker.

A task is the compare command line it stands for (scene, texture, size, configurations, repeats,
truth and cache settings), parsed by compare's own parser and run through compare's own
``prepare`` and :func:`sampling.report.run_comparison`, so a sweep's comparison is exactly the one
``texsim compare`` would make. Its id is a hash of everything that decides its results, file
contents included, so a rerun of the same SPEC finds the tasks it finished.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import tempfile
import time
from dataclasses import asdict, dataclass, field

from sampling.sweep.spec import PROCEDURAL_PREFIX


@dataclass(frozen=True)
class Task:
    """One comparison of a sweep.

    Attributes:
        scene: an embedded scene name or a scene file's absolute path.
        texture: an image file's absolute path, ``procedural:NAME:SIZE``, or None (the scene's own).
        width, height: image size in pixels.
        filters, derivatives: compare's ``--filters`` and ``--derivatives`` values.
        configs: the configuration names those give, in report order (one result row each).
        repeats, truth_strata, cache, device, truth_cache: compare's options of the same names.
        fingerprint: contents' digests of the scene file and texture file ("" for embedded/procedural).
    """

    scene: str
    texture: str | None
    width: int
    height: int
    filters: str
    derivatives: str
    configs: tuple[str, ...]
    repeats: int
    truth_strata: int = 64
    cache: str = "32K,128,2,tiled,rgba8"
    device: str = "cpu"
    truth_cache: bool = True
    fingerprint: str = ""

    @property
    def id(self) -> str:
        """Hex digest of every field that decides the task's results (20 characters)."""
        fields = asdict(self)
        return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()[:20]

    @property
    def texture_label(self) -> str:
        """The texture as the report names it: the file's name, the procedural name, or ``scene``."""
        if self.texture is None:
            return "scene"
        if self.texture.startswith(PROCEDURAL_PREFIX):
            return self.texture[len(PROCEDURAL_PREFIX) :]
        return os.path.basename(self.texture)

    @property
    def scene_label(self) -> str:
        """The scene as the report names it (a file's stem)."""
        return os.path.splitext(os.path.basename(self.scene))[0]

    def axes(self) -> dict:
        """The task's axes, the columns every one of its rows carries."""
        return {
            "task_id": self.id, "scene": self.scene_label, "scene_source": self.scene,
            "texture": self.texture_label, "texture_source": self.texture or "", "width": self.width,
            "height": self.height, "filters_spec": self.filters, "derivatives_spec": self.derivatives,
            "repeats": self.repeats, "truth_strata": self.truth_strata, "cache_spec": self.cache,
        }  # fmt: skip

    def compare_argv(self, out: str | None = None) -> list[str]:
        """The ``texsim compare`` arguments this task runs (with ``--out`` where given)."""
        argv = ["compare", "--scene", self.scene, "--size", f"{self.width}x{self.height}", "--filters", self.filters,
                "--derivatives", self.derivatives, "--repeats", str(self.repeats), "--truth-strata",
                str(self.truth_strata), "--cache", self.cache, "--device", self.device]  # fmt: skip
        if self.texture is not None and not self.texture.startswith(PROCEDURAL_PREFIX):
            argv += ["--texture", self.texture]
        if not self.truth_cache:
            argv.append("--no-truth-cache")
        return argv if out is None else [*argv, "--out", out]


def file_digest(path: str) -> str:
    """SHA-256 of a file's bytes (16 hex characters)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:16]


@dataclass
class TaskResult:
    """What a worker sends back for one task.

    Attributes:
        task_id: the task's id.
        ok: whether the comparison ran.
        error: the one-line error of a failed task ("" when ok).
        rows: one dict per configuration (results.json's figures, the axes, the machine).
        seconds: the task's wall-clock seconds on the worker.
        report_files: the comparison report's files (path relative to its folder -> bytes), when asked for.
    """

    task_id: str
    ok: bool
    error: str = ""
    rows: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    report_files: dict[str, bytes] | None = None


def one_line(exc: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _worker_threads() -> int | None:
    """Threads Dask gave the worker this runs on (None outside a worker)."""
    try:
        from distributed import get_worker

        return int(get_worker().state.nthreads)
    except (ImportError, ValueError, AttributeError):
        return None


def run_task(task: Task, report: bool = False) -> TaskResult:
    """Run one task's comparison (on a Dask worker); never raises for the comparison's own failures.

    Args:
        task: the task.
        report: also write its comparison report and send its files back.
    """
    threads = _worker_threads()
    if threads is not None and "TEXSIM_THREADS" not in os.environ:
        os.environ["TEXSIM_THREADS"] = str(threads)  # texsim's lookups use exactly the cores Dask gave
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="texsim-sweep-") as scratch:
            rows, files = _compare(task, os.path.join(scratch, "report"), report)
    except Exception as exc:  # noqa: BLE001 - a failed task is recorded, the sweep goes on
        return TaskResult(task.id, False, one_line(exc), seconds=time.perf_counter() - t0)
    return TaskResult(task.id, True, rows=rows, seconds=time.perf_counter() - t0, report_files=files)


def _compare(task: Task, out: str, report: bool) -> tuple[list[dict], dict[str, bytes] | None]:
    from sampling.cli import build_parser
    from sampling.commands import compare
    from sampling.report import run_comparison, write_report
    from sampling.report.machine import machine_info
    from sampling.report.writer import truth_details

    args = build_parser().parse_args(task.compare_argv(out))
    args.argv = task.compare_argv()
    scene, configs = compare.prepare(args)
    if task.texture is not None and task.texture.startswith(PROCEDURAL_PREFIX):
        scene = _with_procedural(scene, task.texture, args.cache_model.texel_format)
    if tuple(c.name for c in configs) != task.configs:
        raise RuntimeError("the worker's texsim names other configurations than the client's: install the same one")
    warned: list[str] = []
    cmp = run_comparison(scene, configs, repeats=args.repeats, device=args.device, truth_max_strata=args.truth_strata,
                         truth_cache=args.truth_cache, on_warning=warned.append,
                         command=compare.command_line(args.argv), cache_model=args.cache_model,
                         studies=args.studies)  # fmt: skip
    machine = machine_info(args.device, cmp.versions)
    truth = truth_details(cmp)
    common = {**task.axes(), "machine_host": platform.node(), "machine_cpu": machine["cpu"],
              "machine_logical_cpus": machine["logical_cpus"], "machine_threads": machine["texsim_threads"],
              "machine_os": machine["os"], "device": machine["device_name"], "texsim_version": cmp.versions["texsim"],
              "warp_version": cmp.versions["warp"], "time_kind": cmp.settings["timing"]["time_kind"],
              "load_average": cmp.settings["timing"]["load_average"], "truth_seconds": cmp.settings["truth_seconds"],
              "truth_cached": bool(truth["cached"]), "truth_samples": truth["samples"],
              "warnings": "\n".join(warned), "finished_at": time.time()}  # fmt: skip
    rows = [{**common, **{k: _cell(v) for k, v in run.numbers.items()}} for run in cmp.runs]
    files = None
    if report:
        write_report(cmp, out)
        files = {}
        for folder, _, names in os.walk(out):
            for name in names:
                path = os.path.join(folder, name)
                with open(path, "rb") as fh:
                    files[os.path.relpath(path, out)] = fh.read()
    return rows, files


def _with_procedural(scene, spec: str, texel_format: str):
    """``scene`` with a procedural texture (``procedural:NAME:SIZE``) on its textured materials."""
    from sampling import Texture
    from sampling.procedural import procedural

    name, size = spec[len(PROCEDURAL_PREFIX) :].split(":")
    texture = Texture(procedural(name).raster(int(size)), name=f"{name}{size}")
    scene = scene.with_texture(texture)
    return scene.with_texel_format(texel_format) if texel_format in ("bc1", "bc7") else scene


def _cell(value):
    """A results.json value as one Parquet cell: numbers and strings as they are, the rest as JSON."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value
    try:
        import numpy as np

        if isinstance(value, np.generic):
            return value.item()
    except ImportError:  # pragma: no cover
        pass
    return json.dumps(value, sort_keys=True, default=str)
