"""``texsim compare``: render a scene with every filter and write the comparison report."""

from __future__ import annotations

import argparse
import os
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``texsim compare``."""
    p = sub.add_parser("compare", help="compare every filter against a supersampled ground truth (HTML/JSON report)")
    p.add_argument("--scene", default="default", help="default, plane, spheres, or a scene file (JSON/TOML)")
    p.add_argument(
        "--texture", default=None, help="an image file replacing the textures of the scene's textured materials"
    )
    p.add_argument("--filters", default="all", help="comma-separated filter names or families, or 'all'")
    p.add_argument("--size", default="160x112", help="image size WxH (default 160x112)")
    p.add_argument("--repeats", type=int, default=3, help="timed renders per filter after a warm-up (median)")
    p.add_argument("--device", default="cpu", help="Warp device: cpu or cuda:0")
    p.add_argument("--out", default="report", help="output folder (default ./report)")
    p.add_argument("--truth-strata", type=int, default=96, help="cap of the ground truth's strata per axis")
    p.set_defaults(run=run)


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` → (W, H), both >= 1."""
    from sampling.cli import UsageError

    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise UsageError(f"--size: expected WxH such as 192x128, got {text!r}") from None
    if w < 1 or h < 1:
        raise UsageError(f"--size: width and height must be >= 1, got {text!r}")
    return w, h


def check_out_dir(path: str) -> None:
    """Fail before any work when ``path`` cannot be created or written."""
    from sampling.cli import UsageError

    probe = os.path.abspath(path)
    while not os.path.exists(probe):
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    if not os.path.isdir(probe) or not os.access(probe, os.W_OK | os.X_OK):
        raise UsageError(f"--out: {path!r} is not writable ({probe} is not a writable folder)")


def prepare(args: argparse.Namespace):
    """Validate every argument and load the scene (no rendering); raise UsageError on bad input."""
    from sampling.cli import UsageError
    from sampling.report import select_configs
    from sampling.scene import SceneError
    from sampling.scene.render import resolve_scene

    size = parse_size(args.size)
    if args.repeats < 1:
        raise UsageError(f"--repeats: must be >= 1, got {args.repeats}")
    if args.truth_strata < 16:
        raise UsageError(f"--truth-strata: must be >= 16, got {args.truth_strata}")
    try:
        configs = select_configs(args.filters)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    import warp as wp

    from sampling._warp import init_warp

    init_warp()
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
    if args.texture is not None:
        from sampling import Texture

        try:
            texture = Texture.from_file(args.texture)
        except (OSError, ValueError) as exc:
            raise UsageError(f"--texture: {exc}") from None
        scene = scene.with_texture(texture)
    return scene.with_resolution(*size), configs


def print_table(report: dict) -> None:
    """A compact results table on stdout."""
    print(f"{'filter':22s} {'time ms':>9s} {'texels/px':>9s} {'RMSE':>8s} {'PSNR':>7s} {'SSIM':>6s} {'FLIP':>6s}")
    for r in report["results"]:
        print(
            f"{r['name']:22s} {r['time_s'] * 1e3:9.2f} {r['texels_per_pixel']:9.1f} {r['rmse']:8.4f} "
            f"{r['psnr'] if isinstance(r['psnr'], str) else round(r['psnr'], 2):>7} {r['ssim']:6.3f} {r['flip']:6.3f}"
        )


def run(args: argparse.Namespace) -> int:
    """Run the comparison and write the report."""
    from tqdm import tqdm

    from sampling.report import run_comparison, write_report

    scene, configs = prepare(args)
    steps = ["geometry", "ground truth (box)", "ground truth (gaussian)"] + [c.name for c in configs]
    with tqdm(total=len(steps), desc="texsim compare", unit="step", file=sys.stderr) as bar:
        seen = []

        def progress(label: str) -> None:
            if seen:
                bar.update(1)
            seen.append(label)
            bar.set_postfix_str(label)

        cmp = run_comparison(
            scene,
            configs,
            repeats=args.repeats,
            device=args.device,
            truth_max_strata=args.truth_strata,
            progress=progress,
        )
        bar.update(1)
        report = write_report(cmp, args.out)
    print_table(report)
    print(f"report: {os.path.join(args.out, 'index.html')}")
    return 0
