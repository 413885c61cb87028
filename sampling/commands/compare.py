"""``texsim compare``: render a scene with every filter and write the comparison report."""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys
import time

from sampling import _memory
from sampling._files import check_writable_folder, not_regular
from sampling._outdir import FolderBusyError, StagedFolder
from sampling._warp import init_warp
from sampling.cli import UsageError
from sampling.commands.render import add_camera_argument, parse_camera, parse_size  # as texsim render's
from sampling.cost import CacheModel

DEFAULT_SIZE = "640x400"


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``texsim compare``."""
    p = sub.add_parser("compare", help="compare every filter against a supersampled ground truth (HTML/JSON report)")
    p.add_argument("--scene", default="default",
                   help="default, plane, spheres, mesh, or a scene file (JSON/TOML, glTF/GLB, OBJ)")
    add_camera_argument(p)
    p.add_argument(
        "--texture", default=None, help="an image file replacing the textures of the scene's textured materials"
    )
    p.add_argument(
        "--filters", default=None,
        help="comma-separated filter names or families, or 'all' (default: the default set, plus what "
        "each --study adds)",
    )  # fmt: skip
    p.add_argument(
        "--study", default=None, metavar="NAME[,NAME]",
        help=f"deeper studies to run besides the default set: {', '.join(_study_names())} (docs/usage.md)",
    )  # fmt: skip
    p.add_argument("--all", dest="all_studies", action="store_true", help="run every study")
    p.add_argument("--verbose", action="store_true", help="also print each warning and the results table")
    p.add_argument(
        "--derivatives", default="default", metavar="SOURCES",
        help="LOD sources each chosen filter runs under, comma-separated from exact, coarse, fine, cone, "
        "cone_aniso (default: exact; with --study lod-sources: exact, fine, cone and cone_aniso for trilinear "
        "and aniso16-gl)",
    )  # fmt: skip
    p.add_argument(
        "--size",
        default=DEFAULT_SIZE,
        metavar="WxH",
        help=f"image size, width x height in pixels; the x may be written X (default {DEFAULT_SIZE})",
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=None,
        help="timed replays of the scene's texture lookups per filter, interleaved across filters "
        f"(default {_default_repeats()}; median and quartiles reported)",
    )
    p.add_argument("--device", default="cpu", help="Warp device: cpu or cuda:0")
    p.add_argument("--out", default="report", help="output folder (default ./report)")
    p.add_argument(
        "--truth-strata", type=int, default=64,
        help="cap of the ground truth's strata per axis over a pixel (default 64; docs/truth.md)",
    )  # fmt: skip
    p.add_argument(
        "--no-truth-cache", dest="truth_cache", action="store_false",
        help="compute the ground truth even if it is cached, and do not store it",
    )  # fmt: skip
    p.add_argument(
        "--cache", default="32K,128,2,tiled,rgba8", metavar="SIZE,LINE,WAYS,LAYOUT,FORMAT",
        help="texture-cache model of the memory traffic: bytes, line bytes, ways, linear|tiled|morton, "
        "rgba64f|rgba32f|rgba16f|rgba8|bc1|bc7; with bc1 or bc7 the scene's textures are also encoded in that format, "
        "so the errors include the compression's (default 32K,128,2,tiled,rgba8; docs/cost.md)",
    )  # fmt: skip
    p.set_defaults(run=run)


def _study_names() -> list[str]:
    from sampling.report.configs import studies

    return list(studies())


def _default_repeats() -> int:
    from sampling.report.runner import DEFAULT_REPEATS

    return DEFAULT_REPEATS


def check_out_dir(path: str) -> None:
    """Fail before any work when ``path`` is not a folder or cannot be created or written."""
    what = not_regular(path)
    if what is not None and what != "a folder":
        raise UsageError(f"--out: {path!r} is {what}, not a folder")
    probe = os.path.abspath(path)
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe):
        raise UsageError(f"--out: {path!r} is not writable ({probe} is not a folder)")
    try:
        check_writable_folder(probe)
    except ValueError as exc:
        raise UsageError(f"--out: {path!r} is not writable: {exc}") from None


def prepare(args: argparse.Namespace):
    """Validate every argument and load the scene (no rendering); raise UsageError on bad input."""
    from sampling.report import select_configs
    from sampling.report.configs import default_configs, parse_sources, parse_studies, with_lod_sources
    from sampling.scene import SceneError
    from sampling.scene.render import resolve_scene

    size = parse_size(args.size)
    if args.repeats is None:
        args.repeats = _default_repeats()
    if args.repeats < 1:
        raise UsageError(f"--repeats: must be >= 1, got {args.repeats}")
    if args.truth_strata < 16:
        raise UsageError(f"--truth-strata: must be >= 16, got {args.truth_strata}")

    try:
        args.cache_model = CacheModel.parse(args.cache or "32K")
    except ValueError as exc:
        raise UsageError(f"--cache: {str(exc).removeprefix('spec: ')}") from None
    try:
        args.studies = parse_studies(args.study, args.all_studies)
        chosen = default_configs(args.studies) if args.filters is None else select_configs(args.filters)
        sources = parse_sources(args.derivatives)
        if sources is None and "lod-sources" not in args.studies:
            sources = ("exact",)
        configs = with_lod_sources(chosen, sources)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    from sampling.report.cost import check_priced_models

    try:
        check_priced_models(args.cache_model, configs)
    except ValueError as exc:
        raise UsageError(f"--cache: {exc}") from None
    import warp as wp

    init_warp(args.device)
    try:
        wp.get_device(args.device)
    except Exception:
        raise UsageError(
            f"--device: no such Warp device {args.device!r}; available: {', '.join(d.alias for d in wp.get_devices())}"
        ) from None
    check_out_dir(args.out)
    try:
        scene = resolve_scene(args.scene)
    except (SceneError, OSError, ValueError) as exc:
        raise UsageError(f"--scene: {exc}") from None
    scene = parse_camera(args.camera, scene)
    if args.texture is not None:
        from sampling import Texture

        try:
            _memory.check_image_file(args.texture)
            texture = Texture.from_file(args.texture)
        except (OSError, ValueError, MemoryError) as exc:
            raise UsageError(f"--texture: {exc}") from None
        scene = scene.with_texture(texture)
    if args.cache_model.texel_format in ("bc1", "bc7"):  # the textures as a GPU would sample them in that format
        try:
            scene = scene.with_texel_format(args.cache_model.texel_format)
        except ValueError as exc:
            raise UsageError(f"--cache: {exc}") from None
    # Each LOD source besides exact keeps a base render and its recorded lookups: about two filters'
    # worth of memory per pixel (RENDER_BYTES_PER_PIXEL against COMPARE_BYTES_PER_PIXEL_PER_FILTER).
    extra_sources = len({c.derivatives for c in configs} - {"exact"})
    try:
        _memory.check(f"compare --size {size[0]}x{size[1]} with {len(configs)} filters",
                      _memory.compare_bytes(*size, len(configs) + 2 * extra_sources) + scene.mesh_bytes())  # fmt: skip
    except MemoryError as exc:
        raise UsageError(str(exc)) from None
    return scene.with_resolution(*size), configs


def _cell(value, width: int, digits: int, scale: float = 1.0) -> str:
    """A number right-aligned in ``width`` with ``digits`` decimals; what is not a finite number as itself."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        text = "n/a" if value is None else str(value)
        return f"{text:>{width}}"
    return f"{value * scale:{width}.{digits}f}"


def print_table(report: dict) -> None:
    """A compact results table on stdout (a missing or non-finite number shows as ``n/a``/``nan``/``inf``)."""
    print(
        f"{'filter':22s} {'CPU ms':>9s} {'q1-q3 ms':>13s} {'texels/px':>9s} {'RMSE':>8s} {'PSNR':>7s} "
        f"{'SSIM':>6s} {'FLIP':>6s}"
    )
    for r in report["results"]:
        quartiles = f"{_cell(r.get('time_s_q1'), 0, 2, 1e3)}-{_cell(r.get('time_s_q3'), 0, 2, 1e3)}"
        print(
            f"{str(r.get('name')):22s} {_cell(r.get('time_s'), 9, 2, 1e3)} {quartiles:>13s} "
            f"{_cell(r.get('texels_per_pixel'), 9, 1)} {_cell(r.get('rmse'), 8, 4)} {_cell(r.get('psnr'), 7, 2)} "
            f"{_cell(r.get('ssim'), 6, 3)} {_cell(r.get('flip'), 6, 3)}"
        )


def run(args: argparse.Namespace) -> int:
    """Run the comparison and write the report (whole, in place of ``--out``, or not at all)."""
    scene, configs = prepare(args)
    folder = StagedFolder(args.out)
    try:  # held from before the work to the swap: a second run into the same folder is refused
        folder.acquire()
    except FolderBusyError as exc:
        raise UsageError(f"--out: {exc}") from None
    t0 = time.perf_counter()
    try:
        report = _compare(args, scene, configs, folder)
    finally:
        folder.release()
    if args.verbose:
        print_table(report)
    print(summary_line(report, time.perf_counter() - t0))
    print(f"report: {os.path.join(args.out, 'index.html')}")
    return 0


def summary_line(report: dict, seconds: float) -> str:
    """The run in one line: what ran, how long it took, the pick, and how many caveats the report holds."""
    s = report["settings"]
    words = [f"{len(report['results'])} configurations at {s['width']}x{s['height']} in {seconds:.1f} s"]
    pick = (report.get("good_enough") or {}).get("box")
    rows = {r["name"]: r for r in report["results"]}
    if pick:
        r, key = rows[pick["name"]], s["timing"].get("rank_key", "time_s")
        words.append(f"cheapest within {100 * pick['tolerance']:.0f} % of the best error: {pick['name']} "
                     f"({_cell(r.get(key), 0, 3, 1e3).strip()} ms, RMSE {_cell(r.get('rmse'), 0, 4).strip()}); "
                     f"most accurate: {pick['best']}")  # fmt: skip
    if report["warnings"]:
        words.append(f"{len(report['warnings'])} caveat(s) in the report")
    return "texsim compare: " + "; ".join(words)


def _compare(args: argparse.Namespace, scene, configs, folder) -> dict:
    """The comparison, its report written into ``folder``'s staging folder and swapped in."""
    from tqdm import tqdm

    from sampling.report import run_comparison, write_report
    from sampling.report.progress import WorkProgress

    fmt = "{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}"
    with tqdm(total=1000, desc="texsim compare", bar_format=fmt, file=sys.stderr) as bar:
        shown = {"label": None, "at": 0.0}

        def show(work: WorkProgress) -> None:
            now = time.monotonic()
            if work.label == shown["label"] and now - shown["at"] < 0.25:
                return  # a redraw per timed replay would flood a log file
            shown.update(label=work.label, at=now)
            bar.n = int(1000 * work.done_s / work.total_s) if work.total_s > 0 else 0
            bar.set_postfix_str(f"~{work.remaining_s:.0f} s left, {work.label or '...'}", refresh=False)
            bar.refresh()

        work = WorkProgress(show)
        work.plan("report", REPORT_S_PER_IMAGE * len(configs))
        cmp = run_comparison(
            scene,
            configs,
            repeats=args.repeats,
            device=args.device,
            truth_max_strata=args.truth_strata,
            truth_cache=args.truth_cache,
            progress=work,
            # Warnings go to the report's caveats; the console shows them only when asked.
            on_warning=(lambda text: bar.write(f"warning: {text}", file=sys.stderr)) if args.verbose else _quiet,
            command=command_line(args.argv),
            cache_model=args.cache_model,
            studies=args.studies,
        )
        work.start("report")
        report = write_report(cmp, folder.staging())
        folder.commit()
        work.finish()
        if os.environ.get("TEXSIM_STAGES"):  # development aid: where the time went
            bar.write("stages (s): " + ", ".join(f"{k} {v:.2f}" for k, v in work.durations().items()), file=sys.stderr)
            c = report["settings"]["compile"]
            bar.write(f"compile: {c['modules']} modules compiled, {c['seconds']:.2f} s (up front on "
                      f"{c['processes']} process(es) {c['compile_stage_s']:.2f} s, in the renders "
                      f"{c['renders_s']:.2f} s)", file=sys.stderr)  # fmt: skip
    return report


def _quiet(text: str) -> None:
    """A warning kept for the report only."""


REPORT_S_PER_IMAGE = 0.2
"""Estimated seconds of report writing per filter (images, maps, crops), for the progress bar."""


def command_line(argv: list[str]) -> str:
    """The command line as the user could type it again: ``texsim`` and the arguments, quoted."""
    return "texsim " + shlex.join(argv)
