"""``texsim render``: render a scene to an image file."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from sampling import _memory
from sampling._console import collect_warnings, print_warning
from sampling.cli import UsageError

DEFAULT_OUT = "render.png"
MAX_SIDE = 65536
"""Largest image width or height (past it, even one row of buffers outgrows what images are for)."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``texsim render``."""
    p = sub.add_parser(
        "render",
        help="render a scene (embedded or from a file) to an image",
        description="Render a scene with exact ray differentials and write the image. "
        "Embedded scenes: plane, spheres, default, mesh.",
    )
    p.add_argument(
        "--scene",
        default="default",
        metavar="NAME|FILE",
        help="embedded scene name or a .json/.toml, .gltf/.glb or .obj scene file (default: default)",
    )
    p.add_argument(
        "--filter",
        default=None,
        metavar="FILTER",
        help="override every textured material's filter: nearest, bilinear, trilinear, "
        "the GL *_mipmap_* names, aniso<N>[-vulkan|-ellipse], ewa, sat, "
        "stochastic-<bilinear|bspline|gaussian|ewa>[-lod]",
    )
    p.add_argument(
        "--size",
        default=None,
        metavar="WxH",
        help="image size, width x height in pixels; the x may be written X (default: the scene camera's)",
    )
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help=f"output image: .png (8-bit sRGB), .exr or .npy (linear float32); default {DEFAULT_OUT} in the "
        "current folder (the full path is printed)",
    )
    p.add_argument(
        "--derivatives",
        default="exact",
        choices=("exact", "coarse", "fine", "cone", "cone_aniso"),
        help="exact ray differentials, GPU-style 2x2-quad differences (coarse/fine), or ray cones (cone/cone_aniso)",
    )
    add_camera_argument(p)
    p.add_argument("--precision", default="float32", choices=("float32", "float64"))
    p.add_argument("--device", default="cpu", help="Warp device: cpu or cuda:0")
    p.add_argument("--spp", type=int, default=1, help="a stochastic filter's estimates per pixel (default 1)")
    p.add_argument("--seed", type=int, default=None, help="a stochastic filter's seed (default 0)")
    p.add_argument("--noise", default="white", choices=("white", "blue"), help="a stochastic filter's noise")
    p.set_defaults(run=run)


def _stochastic(filter: str | None) -> bool:
    """True for a stochastic ``--filter``; a deterministic one with --spp, --seed or --noise is an error."""
    return bool(filter) and filter.strip().lower().startswith("stochastic-")


def parse_size(text: str | None) -> tuple[int, int] | None:
    """``"640x480"`` (or ``"640X480"``, spaces allowed around the x) -> (640, 480); None stays None.

    Raises:
        UsageError: naming --size.
    """
    if text is None:
        return None
    m = re.fullmatch(r"\s*(\d{1,12})\s*[xX]\s*(\d{1,12})\s*", text)
    if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise UsageError(f"--size: expected WxH with positive integers (e.g. 640x480), got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if max(w, h) > MAX_SIDE:
        raise UsageError(f"--size: {w}x{h}: each side must be at most {MAX_SIDE} pixels")
    return w, h


def add_camera_argument(p: argparse.ArgumentParser) -> None:
    """``--camera``, shared by the commands that render a scene."""
    p.add_argument(
        "--camera",
        default=None,
        metavar="PX,PY,PZ,LX,LY,LZ[,FOV]",
        help="replace the scene's camera (a file's own, or the framing of a mesh without one): eye position, "
        "the point it looks at, and optionally the vertical field of view in degrees (default 45); up is +y",
    )


def parse_camera(text: str | None, scene):
    """``--camera``'s value applied to ``scene`` (None: the scene as it is), keeping its resolution.

    Raises:
        UsageError: naming --camera, for anything but 6 or 7 finite numbers or a camera that cannot look
            (position equal to look_at, a view along +y, a field of view outside (0, 180)).
    """
    if text is None:
        return scene
    import dataclasses
    import math

    from sampling.scene.camera import Camera

    parts = [p.strip() for p in text.split(",")]
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        numbers = []
    if len(numbers) not in (6, 7) or not all(math.isfinite(v) for v in numbers):
        raise UsageError(f"--camera: expected 6 or 7 finite numbers PX,PY,PZ,LX,LY,LZ[,FOV], got {text!r}")
    fov = numbers[6] if len(numbers) == 7 else 45.0
    try:
        camera = Camera(tuple(numbers[:3]), tuple(numbers[3:6]), fov_y=fov, resolution=scene.camera.resolution)
    except ValueError as exc:
        raise UsageError(f"--camera: {exc}") from None
    return dataclasses.replace(scene, camera=camera)


def run(args: argparse.Namespace) -> int:
    """Validate every argument and the scene, render, then write the image (nothing on failure)."""
    from sampling.lookup.stochastic import stochastic_options
    from sampling.sampler import Sampler
    from sampling.scene import SceneError, load_scene, render, sampler_overrides, write_image
    from sampling.scene.output import check_output_path

    size = parse_size(args.size)
    if not _stochastic(args.filter):
        for name, value, default in (("spp", args.spp, 1), ("seed", args.seed, None), ("noise", args.noise, "white")):
            if value != default:
                raise UsageError(f"--{name}: only stochastic filters take it (--filter stochastic-<kind>), "
                                 f"got {value!r}")  # fmt: skip
    if args.out is not None and not args.out.strip():
        raise UsageError(f"--out: expected an image file name, got {args.out!r} (leave --out out for {DEFAULT_OUT})")
    try:
        out = check_output_path(DEFAULT_OUT if args.out is None else args.out)
    except ValueError as exc:
        raise UsageError(f"--{exc}") from None
    try:
        overrides = sampler_overrides(args.filter)
    except ValueError as exc:
        raise UsageError(f"--{exc}") from None
    if _stochastic(args.filter):  # checked before the scene loads, as the flags they are
        try:
            stochastic_options(Sampler(**overrides), args.seed, args.spp, args.noise)
        except ValueError as exc:
            raise UsageError(f"--{exc}") from None
    if args.device != "cpu":
        import warp as wp

        from sampling._warp import init_warp

        init_warp(args.device)
        if args.device not in {d.alias for d in wp.get_devices()}:
            raise UsageError(f"--device: {args.device!r} is not available; have {[d.alias for d in wp.get_devices()]}")
    try:
        scene = load_scene(args.scene)
    except SceneError as exc:
        raise UsageError(f"--scene: {exc}") from None
    scene = parse_camera(args.camera, scene)
    w, h = size or scene.camera.resolution
    try:  # the scene's textures are built by now; the render's buffers are not
        _memory.check(f"render --size {w}x{h}", _memory.render_bytes(w, h) + scene.mesh_bytes())
    except MemoryError as exc:
        raise UsageError(str(exc)) from None
    with collect_warnings(print_warning):
        try:
            result = render(
                scene,
                filter=args.filter,
                size=size,
                derivatives=args.derivatives,
                precision=args.precision,
                device=args.device,
                progress=sys.stderr.isatty(),
                **({"seed": args.seed, "spp": args.spp, "noise": args.noise} if _stochastic(args.filter) else {}),
            )
        except ValueError as exc:  # what only the render finds (e.g. a profile that cannot run a filter)
            raise UsageError(f"rendering scene {scene.name!r} failed: {exc}") from None
    write_image(out, result.image)
    h, w = result.image.shape[:2]
    textured = sum(n for name, n in result.shaded.items() if name in result.stats)
    where = Path(out).resolve()
    print(
        f"wrote {where} ({w}x{h}, scene {result.scene.name}, {result.timings['total']:.2f} s; "
        f"{textured} textured pixels of {w * h})"
        + ("" if args.out is not None else f"; no --out given, so {DEFAULT_OUT} in the current folder")
    )
    return 0
