"""Cube-map lookups against 2D lookups per sample, on the default scene's own lookups, in one process.

The sky's recorded lookups (``sample_cube``) and the checker's (``sample``), for nearest and
trilinear, through the public calls and through prepared inputs (``sampling.prepare`` /
``prepare_cube``: checked once, the form the report's timed replays use), timed round-robin on this
process's CPU time (the shared machine's load does not lengthen it). Prints ns per sample, median
[q1-q3], and the cube / 2D ratio of each round, median [q1-q3]; the bound is 1.5x.

With ``--old COMMIT`` an older tree (bench/simd/oldtree.py) runs the same public calls beside this
one: its times, and whether the colours and stats are the same bit for bit.

Usage: ``python bench/cube_cost.py [--repeats 9] [--threads 2] [--old 3b337b2]``; exits 1 when a
ratio's median exceeds 1.5 or an old-tree result differs.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "simd"))

BOUND = 1.5
FILTERS = {
    "nearest": dict(min_filter="nearest", mag_filter="nearest"),
    "trilinear": dict(min_filter="linear_mipmap_linear", mag_filter="linear"),
}


def _requests():
    from sampling.report.replay import record_lookups
    from sampling.scene import render
    from sampling.scene.render import resolve_scene

    base = render(resolve_scene("default"), filter="bilinear")
    batches = {b.name: b.request for b in record_lookups(base)}
    return batches["background"], batches["checker"]


def _same(a, b) -> bool:
    (ca, sa), (cb, sb) = a, b
    fields = ("lod", "probes", "texels", "levels")
    return np.array_equal(ca, cb) and all(np.array_equal(getattr(sa, f), getattr(sb, f)) for f in fields)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--old", default=None, help="an older commit to time beside this tree and compare bit for bit")
    args = ap.parse_args()
    os.environ["TEXSIM_THREADS"] = str(args.threads)
    import sampling
    from sampling._warp import init_warp
    from sampling.report.timing import spread
    from sampling.scene.environment_shading import lighting_for

    init_warp()
    sky, checker = _requests()
    cube = lighting_for(sky.scene.environment).environment
    texture = checker.material.texture
    cube_args = [sky.buffer(k) for k in ("direction", "ddir_dx", "ddir_dy")]
    tex_args = [checker.buffer(k) for k in ("uv", "duv_dx", "duv_dy")]
    prepared_cube = sampling.prepare_cube(*cube_args)
    prepared_2d = sampling.prepare(*tex_args)
    trees = {"new": (sampling, cube, texture)}
    if args.old:
        import oldtree

        old = oldtree.load_old(args.old)
        trees["old"] = (old, old.CubeMap(np.stack([cube.level(0)[f] for f in range(6)])), old.Texture(texture.data))
    results, calls = {}, {}
    for fname, kw in FILTERS.items():
        for tree, (pkg, c, t) in trees.items():
            s = pkg.Sampler(**kw)
            calls[(fname, tree, "cube")] = lambda pkg=pkg, c=c, s=s, k=(fname, tree): results.__setitem__(
                k, pkg.sample_cube(c, s, *cube_args, stats=True))
            calls[(fname, tree, "2d")] = lambda pkg=pkg, t=t, s=s: pkg.sample(t, s, *tex_args, stats=True)
        s = sampling.Sampler(**kw)
        calls[(fname, "prepared", "cube")] = lambda s=s: sampling.sample_cube(cube, s, prepared_cube, stats=True)
        calls[(fname, "prepared", "2d")] = lambda s=s: sampling.sample(texture, s, prepared_2d, stats=True)
    sizes = {"cube": len(cube_args[0]), "2d": len(tex_args[0])}
    for call in calls.values():
        call()  # compiles and builds the levels, untimed
    times = {key: [] for key in calls}
    for _ in range(args.repeats):
        for key, call in calls.items():
            t0 = time.process_time()
            call()
            times[key].append((time.process_time() - t0) / sizes[key[2]] * 1e9)
    print(f"threads {args.threads}, repeats {args.repeats}, load {os.getloadavg()[0]:.1f}; CPU ns per sample, "
          f"sky {sizes['cube']} lookups, checker {sizes['2d']}")  # fmt: skip
    print("| filter | calls | cube ns | 2D ns | cube / 2D |")
    print("|---|---|---|---|---|")
    failed = False
    for fname in FILTERS:
        for tree in (*trees, "prepared"):
            cube_t, flat_t = times[(fname, tree, "cube")], times[(fname, tree, "2d")]
            ratio = spread([a / b for a, b in zip(cube_t, flat_t, strict=True)])
            c, f = spread(cube_t), spread(flat_t)
            if tree != "old":
                failed |= ratio.median > BOUND
            cells = [f"{x.median:.1f} [{x.q1:.1f}-{x.q3:.1f}]" for x in (c, f)]
            print(f"| {fname} | {tree} | {' | '.join(cells)} | {ratio.median:.2f}x [{ratio.q1:.2f}-{ratio.q3:.2f}] |")
        if args.old:
            same = _same(results[(fname, "new")], results[(fname, "old")])
            failed |= not same
            print(f"{fname}: sky colours and stats {'bit-identical to' if same else 'DIFFER from'} {args.old}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
