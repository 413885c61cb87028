"""Before / after in one process: an older commit's ``sampling`` (as ``oldsampling``, bench/simd/oldtree.py)
and this tree's, the same public ``sample()`` calls timed round-robin, colours compared.

Usage: ``python bench/simd/same_process.py [--old 576587e] [--repeats 9] [--threads 2] [--all]``.

Cases: bilinear and trilinear on the rotated walk (isotropic, 1.5 texels per pixel), aniso16-gl on the
rotated walk (N = 1 probe) and on bench_filters' grazing plane (anisotropy 6-11), trilinear on the
plane. Prints median and quartiles in Msamples/s, after / before, and the largest colour difference
between the two versions (0 when the change is bit-exact).
"""

import argparse
import os
import statistics
import sys

import numpy as np
from common import CLOCK, interleaved, quartiles

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import bench_filters  # noqa: E402
import oldtree  # noqa: E402
import workloads  # noqa: E402

CASES = {
    "bilinear rotated": ("rotated", dict(min_filter="linear", mag_filter="linear"), False),
    "trilinear rotated": ("rotated", dict(min_filter="linear_mipmap_linear"), True),
    "aniso16-gl rotated": ("rotated", dict(max_anisotropy=16), True),
    "aniso16-gl plane": ("plane", dict(max_anisotropy=16), True),
    "trilinear plane": ("plane", dict(min_filter="linear_mipmap_linear"), True),
}
# The other lookup paths, for a before / after of the whole pipeline (``--all``).
MORE_CASES = {
    "textureLod trilinear rotated": ("rotated", dict(min_filter="linear_mipmap_linear"), "lod"),
    "ewa plane": ("plane", dict(min_filter="ewa", max_anisotropy=16), True),
    "sat rotated": ("rotated", dict(min_filter="sat"), True),
    "llvmpipe trilinear rotated": ("rotated", dict(min_filter="linear_mipmap_linear", profile="llvmpipe"), True),
    "softpipe aniso16 plane": ("plane", dict(max_anisotropy=16, profile="softpipe"), True),
    "bilinear axis": ("axis", dict(min_filter="linear", mag_filter="linear"), False),
    "trilinear axis": ("axis", dict(min_filter="linear_mipmap_linear"), True),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--old", default="576587e")
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--all", action="store_true", help="also every other lookup path (MORE_CASES)")
    args = ap.parse_args()
    cases = {**CASES, **MORE_CASES} if args.all else CASES
    os.environ["TEXSIM_THREADS"] = str(args.threads)
    import sampling
    from sampling._warp import init_warp

    init_warp()
    old = oldtree.load_old(args.old)
    data = workloads.texture_data()
    textures = {"before": old.Texture(data), "after": sampling.Texture(data)}
    pkgs = {"before": old, "after": sampling}
    fns, results = {}, {}
    for case, (pat, kw, grads) in cases.items():
        if args.only and case not in args.only:
            continue
        uv, dx, dy = bench_filters.lookups(pat)
        for tree, pkg in pkgs.items():
            s = pkg.Sampler(**kw)
            tex = textures[tree]
            extra = (dx, dy) if grads is True else ()
            lod = {"lod": 0.585} if grads == "lod" else {}

            def run(pkg=pkg, tex=tex, s=s, uv=uv, extra=extra, lod=lod, key=(case, tree)):
                results[key] = pkg.sample(tex, s, uv, *extra, **lod)

            fns[f"{case} | {tree}"] = run
    rates = interleaved(fns, args.repeats)
    print(f"threads {args.threads}, repeats {args.repeats}, load {os.getloadavg()[0]:.1f}")
    unit = "Ms per CPU-s" if CLOCK == "cpu" else "Ms/s"
    print(f"| lookup | before ({unit}) | after ({unit}) | after / before | max colour difference |")
    print("|---|---|---|---|---|")
    for case in cases:
        if (case, "before") not in results:
            continue
        cells = []
        for tree in ("before", "after"):
            q1, m, q3 = quartiles(rates[f"{case} | {tree}"])
            d = 1 if m >= 10 else 2
            cells.append(f"{m:.{d}f} [{q1:.{d}f}-{q3:.{d}f}]")
        b = statistics.median(rates[f"{case} | before"])
        a = statistics.median(rates[f"{case} | after"])
        diff = float(np.max(np.abs(results[(case, "after")] - results[(case, "before")])))
        print(f"| {case} | {cells[0]} | {cells[1]} | {a / b:.2f}x | {diff:.3g} |", flush=True)


if __name__ == "__main__":
    main()
