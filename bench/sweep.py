"""Time against error over filters x resolutions x texture sizes x anisotropy: JSON plus a plot.

Usage: ``python bench/sweep.py [--scene plane] [--sizes 64x48,128x96] [--textures 256,1024]
[--filters trilinear,aniso,ewa,sat] [--repeats 3] [--out bench/sweep]``.

Every textured material of the scene gets the same procedural checkerboard rasterised at each
texture size; each (resolution, texture size) pair gets its own ground truth, and every filter is
timed (median of repeats, texture work only) and measured against it, so the plot shows how cost
grows with the work and what it buys.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from tqdm import tqdm

from sampling import Texture
from sampling.procedural import checkerboard
from sampling.report import run_comparison, select_configs
from sampling.scene.render import resolve_scene


def with_texture_size(scene, size: int):
    """The scene with every textured material on a size x size checkerboard."""
    return scene.with_texture(Texture(checkerboard(checks=8).raster(size, size), name=f"checker{size}"))


def sweep(scene_name: str, sizes, textures, filters: str, repeats: int) -> list[dict]:
    base = resolve_scene(scene_name)
    configs = select_configs(filters)
    rows = []
    for w, h in tqdm(sizes, desc="resolutions"):
        for t in tqdm(textures, desc="texture sizes", leave=False):
            cmp = run_comparison(with_texture_size(base, t), configs, size=(w, h), repeats=repeats, truth_max_strata=64)
            for r in cmp.runs:
                n = r.numbers
                rows.append({"width": w, "height": h, "texture": t, "name": n["name"], "family": n["family"],
                             "max_anisotropy": n["sampler"].get("max_anisotropy", 1.0), "time_s": n["time_s"],
                             "texels_per_pixel": n["texels_per_pixel"], "rmse": n["rmse"],
                             "rmse_gaussian": n["rmse_gaussian"]})  # fmt: skip
    return rows


def plot(rows: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = sorted({(r["width"], r["height"], r["texture"]) for r in rows})
    fig, axes = plt.subplots(1, len(groups), figsize=(5 * len(groups), 4.2), dpi=100, squeeze=False)
    for ax, (w, h, t) in zip(axes[0], groups, strict=True):
        sel = [r for r in rows if (r["width"], r["height"], r["texture"]) == (w, h, t)]
        for r in sel:
            ax.scatter(r["time_s"] * 1e3, r["rmse"], s=20)
            ax.annotate(r["name"], (r["time_s"] * 1e3, r["rmse"]), fontsize=6)
        ax.set_xscale("log")
        ax.set_title(f"{w}x{h} px, {t}² texture", fontsize=9)
        ax.set_xlabel("texture time per frame (ms)")
        ax.set_ylabel("RMSE (box truth)")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="plane")
    ap.add_argument("--sizes", default="64x48,128x96")
    ap.add_argument("--textures", default="256,1024")
    ap.add_argument("--filters", default="trilinear,aniso2-gl,aniso4-gl,aniso8-gl,aniso16-gl,ewa,sat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "sweep"))
    args = ap.parse_args()
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    textures = [int(t) for t in args.textures.split(",")]
    rows = sweep(args.scene, sizes, textures, args.filters, args.repeats)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "sweep.json"), "w") as fh:
        json.dump({"scene": args.scene, "rows": rows}, fh, indent=1)
    plot(rows, os.path.join(args.out, "sweep.png"))
    print(f"wrote {args.out}/sweep.json and sweep.png ({len(rows)} rows)", file=sys.stderr)


if __name__ == "__main__":
    main()
