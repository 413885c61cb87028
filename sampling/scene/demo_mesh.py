"""The embedded ``mesh`` scene: a glTF 2.0 file generated here (``python -m sampling.scene.demo_mesh``).

What analytic scenes can't show: a tessellated uv sphere whose u = 0/1 seam splits its texture
(vertices duplicated along the seam, as exporters write them), a long floor of thin triangles seen
at grazing angles, a ``KHR_texture_transform`` on the floor (scaled, rotated, offset uvs), two
samplers (floor: REPEAT + LINEAR_MIPMAP_LINEAR; sphere: MIRRORED_REPEAT/CLAMP_TO_EDGE +
LINEAR_MIPMAP_NEAREST), a node hierarchy with a quaternion and a matrix, and a perspective camera.
Everything is embedded (base64 data URIs), deterministic, and well under 1 MB.
"""

from __future__ import annotations

import base64
import io
import json
import math
from pathlib import Path

import numpy as np

OUTPUT = Path(__file__).parent / "data" / "mesh.gltf"


def _png(pixels: np.ndarray) -> str:
    import imageio.v3 as iio

    buf = io.BytesIO()
    iio.imwrite(buf, pixels, extension=".png")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def _textures() -> tuple[np.ndarray, np.ndarray]:
    """(floor, sphere) 8-bit sRGB textures: a checker with fine lines, and bands with a grid."""
    n = 256
    y, x = np.mgrid[0:n, 0:n] / n
    checker = ((np.floor(x * 8) + np.floor(y * 8)) % 2)
    lines = ((np.abs((x * 32) % 1 - 0.5) > 0.45) | (np.abs((y * 32) % 1 - 0.5) > 0.45)).astype(float)
    floor = np.stack([0.15 + 0.7 * checker, 0.2 + 0.6 * checker * (1 - 0.5 * lines), 0.25 + 0.5 * lines], -1)
    bands = 0.5 + 0.5 * np.sin(2 * math.pi * 6 * x)
    grid = ((np.abs((x * 16) % 1 - 0.5) > 0.44) | (np.abs((y * 8) % 1 - 0.5) > 0.44)).astype(float)
    sphere = np.stack([0.9 * bands, 0.3 + 0.4 * y, 0.9 * (1 - bands) * (1 - grid) + grid], -1)
    return (np.clip(floor, 0, 1) * 255 + 0.5).astype(np.uint8), (np.clip(sphere, 0, 1) * 255 + 0.5).astype(np.uint8)


def _sphere(n_lon: int = 48, n_lat: int = 24):
    """A uv sphere of radius 1: (positions, normals, uvs, indices), the seam's vertices duplicated."""
    lon = np.linspace(0.0, 1.0, n_lon + 1)
    lat = np.linspace(0.0, 1.0, n_lat + 1)
    u, v = np.meshgrid(lon, lat)
    phi, theta = 2 * math.pi * u, math.pi * v
    p = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)], -1).reshape(-1, 3)
    uv = np.stack([u, v], -1).reshape(-1, 2)
    idx = []
    for j in range(n_lat):
        for i in range(n_lon):
            a = j * (n_lon + 1) + i
            b, c, d = a + 1, a + n_lon + 1, a + n_lon + 2
            if j > 0:
                idx.append((a, c, b))
            if j < n_lat - 1:
                idx.append((b, c, d))
    return p, p.copy(), uv, np.array(idx, np.uint16)


def _floor(n_x: int = 4, n_z: int = 40):
    """A 12 x 60 floor in y = 0 split into long thin triangles (grazing from the camera)."""
    x = np.linspace(-6.0, 6.0, n_x + 1)
    z = np.linspace(-56.0, 4.0, n_z + 1)
    gx, gz = np.meshgrid(x, z)
    p = np.stack([gx, np.zeros_like(gx), gz], -1).reshape(-1, 3)
    uv = np.stack([(gx + 6) / 12, (gz + 56) / 60 * 5], -1).reshape(-1, 2)
    idx = []
    for j in range(n_z):
        for i in range(n_x):
            a = j * (n_x + 1) + i
            idx += [(a, a + n_x + 1, a + 1), (a + 1, a + n_x + 1, a + n_x + 2)]
    return p, np.tile([0.0, 1.0, 0.0], (len(p), 1)), uv, np.array(idx, np.uint16)


def build() -> dict:
    """The glTF JSON document (a dict) of the embedded mesh scene."""
    blob = bytearray()
    views, accessors = [], []

    def add(array: np.ndarray, component: int, kind: str, target: int | None, bounds: bool = False) -> int:
        data = np.ascontiguousarray(array).tobytes()
        while len(blob) % 4:
            blob.append(0)
        view = {"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)}
        if target:
            view["target"] = target
        blob.extend(data)
        views.append(view)
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": int(array.shape[0]), "type": kind}
        if bounds:
            acc["min"] = [float(c) for c in array.min(axis=0)]
            acc["max"] = [float(c) for c in array.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    meshes = []
    for material, (p, n, uv, idx) in ((0, _floor()), (1, _sphere())):
        attrs = {"POSITION": add(p.astype(np.float32), 5126, "VEC3", 34962, True),
                 "NORMAL": add(n.astype(np.float32), 5126, "VEC3", 34962),
                 "TEXCOORD_0": add(uv.astype(np.float32), 5126, "VEC2", 34962)}  # fmt: skip
        ind = add(idx.reshape(-1), 5123, "SCALAR", 34963)
        meshes.append({"primitives": [{"attributes": attrs, "indices": ind, "material": material, "mode": 4}]})
    floor_tex, sphere_tex = _textures()
    half = math.radians(-16.0) / 2  # the camera pitched down about x
    return {
        "asset": {"version": "2.0", "generator": "texsim sampling.scene.demo_mesh"},
        "extensionsUsed": ["KHR_texture_transform"],
        "scene": 0,
        "scenes": [{"nodes": [0, 3]}],
        "nodes": [
            {"name": "world", "children": [1, 2]},
            {"name": "floor", "mesh": 0},
            {"name": "globe", "mesh": 1, "translation": [0.0, 1.1, -4.0], "scale": [1.3, 1.3, 1.3],
             "rotation": [0.0, math.sin(math.radians(-70) / 2), 0.0, math.cos(math.radians(-70) / 2)]},
            {"name": "camera", "camera": 0, "translation": [0.0, 2.6, 4.2],
             "rotation": [math.sin(half), 0.0, 0.0, math.cos(half)]},
        ],
        "cameras": [{"type": "perspective", "perspective": {"yfov": math.radians(50.0), "aspectRatio": 1.6,
                                                             "znear": 0.05}}],
        "meshes": meshes,
        "materials": [
            {"name": "floor", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "extensions": {
                "KHR_texture_transform": {"offset": [0.1, 0.25], "rotation": 0.35, "scale": [3.0, 2.0]}}},
                "metallicFactor": 0.0}},
            {"name": "globe", "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 1}, "baseColorFactor": [1.0, 0.95, 0.9, 1.0], "metallicFactor": 0.0}},
        ],
        "textures": [{"sampler": 0, "source": 0}, {"sampler": 1, "source": 1}],
        "samplers": [{"wrapS": 10497, "wrapT": 10497, "magFilter": 9729, "minFilter": 9987},
                     {"wrapS": 33648, "wrapT": 33071, "magFilter": 9729, "minFilter": 9985}],
        "images": [{"uri": _png(floor_tex)}, {"uri": _png(sphere_tex)}],
        "buffers": [{"byteLength": len(blob),
                     "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()}],
        "bufferViews": views,
        "accessors": accessors,
    }


def text() -> str:
    """The file's text (deterministic: the committed data/mesh.gltf is exactly this)."""
    return json.dumps(build(), indent=1) + "\n"


if __name__ == "__main__":
    OUTPUT.write_text(text())
    print(f"wrote {OUTPUT} ({OUTPUT.stat().st_size} bytes)")
