"""Mesh scenes: load a 1 M-triangle .glb, build Warp's BVH, cast 640x400 primary rays with exact derivatives.

    python bench/mesh_load.py [--triangles 1000000] [--size 640x400] [--repeats 3]

The file is a uv sphere written here through pygltflib (positions, normals, uvs, uint32 indices, one
textured material). Kernels are warmed by a first small render; each repeat then loads the file
afresh (new scene, new BVH) and casts the rays. Reports the median and spread of each stage and of
the total (wall clock; CPU time too, for a loaded machine).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def write_sphere_glb(path: Path, n_triangles: int) -> int:
    """A uv sphere of about ``n_triangles`` triangles as a GLB; returns its triangle count."""
    import pygltflib

    n_lat = max(int(np.sqrt(n_triangles / 4)), 2)
    n_lon = 2 * n_lat
    u, v = np.meshgrid(np.linspace(0, 1, n_lon + 1), np.linspace(0, 1, n_lat + 1))
    phi, theta = 2 * np.pi * u, np.pi * v
    p = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)], -1).reshape(-1, 3)
    uv = np.stack([u * 8, v * 4], -1).reshape(-1, 2)
    j, i = np.meshgrid(np.arange(n_lat), np.arange(n_lon), indexing="ij")
    a = (j * (n_lon + 1) + i).ravel()
    b, c, d = a + 1, a + n_lon + 1, a + n_lon + 2
    tris = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)]).astype(np.uint32)
    parts = [p.astype(np.float32), p.astype(np.float32), uv.astype(np.float32), tris.reshape(-1)]
    blob, views, accessors = b"", [], []
    for k, arr in enumerate(parts):
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=arr.nbytes))
        kind = ("VEC3", "VEC3", "VEC2", "SCALAR")[k]
        comp = pygltflib.UNSIGNED_INT if k == 3 else pygltflib.FLOAT
        acc = pygltflib.Accessor(bufferView=k, componentType=comp, count=len(arr), type=kind)
        if k == 0:
            acc.min, acc.max = [-1.0] * 3, [1.0] * 3
        accessors.append(acc)
        blob += arr.tobytes()
    checker = ((np.indices((64, 64)).sum(0) // 8) % 2 * 200 + 30).astype(np.uint8)
    import io

    import imageio.v3 as iio

    png = io.BytesIO()
    iio.imwrite(png, np.stack([checker] * 3, -1), extension=".png")
    views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(png.getvalue())))
    blob += png.getvalue()
    gltf = pygltflib.GLTF2(
        scene=0, scenes=[pygltflib.Scene(nodes=[0])], nodes=[pygltflib.Node(mesh=0)],
        meshes=[pygltflib.Mesh(primitives=[pygltflib.Primitive(
            attributes=pygltflib.Attributes(POSITION=0, NORMAL=1, TEXCOORD_0=2), indices=3, material=0)])],
        materials=[pygltflib.Material(pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
            baseColorTexture=pygltflib.TextureInfo(index=0)))],
        textures=[pygltflib.Texture(source=0)], images=[pygltflib.Image(bufferView=4, mimeType="image/png")],
        buffers=[pygltflib.Buffer(byteLength=len(blob))], bufferViews=views, accessors=accessors,
    )  # fmt: skip
    gltf.set_binary_blob(blob)
    gltf.save_binary(str(path))
    return len(tris)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--size", default="640x400")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    w, h = (int(s) for s in args.size.lower().split("x"))

    from sampling.scene import Camera, cast_rays, load_scene

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sphere.glb"
        n = write_sphere_glb(path, args.triangles)
        camera = Camera((0.4, 0.6, 3.0), (0, 0, 0), resolution=(w, h))
        small = load_scene(path)
        cast_rays(small.with_resolution(8, 8), derivatives="exact")  # warm the kernels (compiled once)
        rows = []
        for _ in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            scene = load_scene(path)
            t1, c1 = time.perf_counter(), time.process_time()
            # cast_rays builds the BVH (a second thread) while it packs the triangle rows, then casts
            rays = cast_rays(dataclasses.replace(scene, camera=camera), derivatives="exact")
            t2, c2 = time.perf_counter(), time.process_time()
            rows.append((t1 - t0, t2 - t1, t2 - t0, c1 - c0, c2 - c1, c2 - c0))
            assert rays.hit.any()
        med = [statistics.median(c) for c in zip(*rows, strict=True)]
        spread = [max(c) - min(c) for c in zip(*rows, strict=True)]
        print(f"{n} triangles, {w}x{h} rays (exact derivatives), {args.repeats} repeats, median (spread) s:")
        names = ("load", "BVH + rows + rays", "total", "load CPU", "BVH + rays CPU", "total CPU")
        for name, m, s in zip(names, med, spread, strict=True):
            print(f"  {name:15s} {m:7.3f} ({s:.3f})")


if __name__ == "__main__":
    main()
