"""Wavefront .obj (with its .mtl) to scene parts, through trimesh.

trimesh reads the geometry, the uvs and each material's ``map_Kd`` image; OBJ has no sampler state,
so textures get texsim's default sampler (trilinear, repeat). OBJ's v axis points up (v = 0 is the
image's last row), texsim's down: v is flipped. Materials without a diffuse map are ``Diffuse``
with their ``Kd``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sampling.sampler import Sampler
from sampling.scene.materials import Diffuse, Textured
from sampling.scene.mesh import TriangleMesh, face_normals


def load_obj(path: Path) -> dict[str, Any]:
    """Read an .obj file into ``{"materials", "meshes", "camera": None, "caveats"}``.

    Raises:
        ValueError: a file trimesh can't read, or geometry that is not finite.
    """
    import trimesh

    from sampling.texture import Texture

    try:
        loaded = trimesh.load(str(path), process=False, maintain_order=True, force="scene")
    except Exception as exc:  # trimesh raises many types for malformed files
        raise ValueError(f"not a readable OBJ file: {exc}") from None
    materials: dict[str, Any] = {}
    positions, normals, uvs, tris, face_mat = [], [], [], [], []
    base = 0
    names: list[str] = []
    has_normals = True
    for gname, geom in loaded.geometry.items():
        if not isinstance(geom, trimesh.Trimesh) or len(geom.faces) == 0:
            continue
        v = np.asarray(geom.vertices, np.float64)
        f = np.asarray(geom.faces, np.int64)
        visual = geom.visual
        uv = getattr(visual, "uv", None)
        mat = getattr(visual, "material", None)
        image = getattr(mat, "image", None) if mat is not None else None
        name = f"{getattr(mat, 'name', None) or gname}"
        if name not in materials:
            if image is not None and uv is not None:
                materials[name] = Textured(Texture(np.asarray(image.convert("RGB")), color_space="srgb"), Sampler())
            else:
                kd = np.asarray(getattr(mat, "diffuse", [204, 204, 204, 255]), float)[:3] / 255.0
                materials[name] = Diffuse(tuple(kd))
            names.append(name)
        uv = np.zeros((len(v), 2)) if uv is None else np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
        n = np.asarray(geom.vertex_normals, np.float64) if _has_file_normals(geom) else None
        if n is None:
            has_normals = False
            n = np.zeros_like(v)
        keep = np.linalg.norm(face_normals(v, f), axis=1) > 0.0
        positions.append(v)
        normals.append(n)
        uvs.append(uv)
        tris.append(f[keep] + base)
        face_mat.append(np.full(int(keep.sum()), names.index(name), np.int32))
        base += len(v)
    if not tris or sum(len(t) for t in tris) == 0:
        raise ValueError("the file has no triangle")
    mesh = TriangleMesh(np.concatenate(positions), np.concatenate(tris), np.concatenate(uvs),
                        np.concatenate(normals) if has_normals else None, np.concatenate(face_mat), tuple(names),
                        source=str(path))  # fmt: skip
    return {"materials": materials, "meshes": (mesh,), "camera": None, "caveats": ()}


def _has_file_normals(geom) -> bool:
    """Whether the file gave vertex normals (trimesh keeps them in its cache when it read ``vn`` lines)."""
    return "vertex_normals" in getattr(geom, "_cache", {})
