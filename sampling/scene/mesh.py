"""Triangle meshes in a scene: world-space triangles with corner uvs and normals, packed for the ray caster.

A ``TriangleMesh`` holds what the loaders (``sampling.scene.gltf``, ``sampling.scene.obj``) read,
transforms applied. ``pack_geometry`` turns a scene's analytic primitives and its meshes into the
kernel's parameter rows (analytic rows first, then one ``TRIANGLE`` row per triangle) plus a
``wp.Mesh`` (Warp's BVH) of the triangles, which ``closest_hit`` queries; a scene without meshes packs
exactly as before and its kernels are built without the triangle kind.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from sampling.kernels import surfaces

MESH_BYTES_PER_TRIANGLE = surfaces.TRIANGLE_WIDTH * 8 * 2 + 12 + 3 * 2 * 32 + 8
"""Up-front estimate of a render's memory per triangle: the float64 rows and their kernel copy, the
float32 index triple, Warp's BVH (about two 32-byte nodes per triangle, for the tree and its build)
and the material id."""
MESH_BYTES_PER_VERTEX = 3 * 8 * 3 + 12
"""Per vertex: positions, normals and uvs in float64 as loaded, and the BVH's float32 points."""


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """Triangles in world space, each with one material.

    Attributes:
        positions: float64 (V, 3) world-space vertex positions.
        triangles: int32 (T, 3) vertex indices, every index < V; triangles of zero area are dropped
            by the loaders (no ray can hit them).
        uv: float64 (V, 2) texture coordinates of the material's texture (its ``texCoord`` set,
            with its texture transform applied); v = 0 is the image's first row.
        normals: float64 (V, 3) unit shading normals, or None (each triangle flat).
        face_material: int32 (T,) index into ``materials`` per triangle.
        materials: the scene material names the triangles use.
        source: the file the mesh came from (for messages and reports).
        digest: a SHA-256 of the file's contents and the load options: the truth cache's key.
    """

    positions: np.ndarray
    triangles: np.ndarray
    uv: np.ndarray
    normals: np.ndarray | None
    face_material: np.ndarray
    materials: tuple[str, ...]
    source: str = ""
    digest: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "_packed", {})  # the kernel rows, built once (not a field: not in the digest)
        object.__setattr__(self, "positions", np.ascontiguousarray(self.positions, np.float64).reshape(-1, 3))
        object.__setattr__(self, "triangles", np.ascontiguousarray(self.triangles, np.int32).reshape(-1, 3))
        object.__setattr__(self, "uv", np.ascontiguousarray(self.uv, np.float64).reshape(-1, 2))
        if self.normals is not None:
            object.__setattr__(self, "normals", np.ascontiguousarray(self.normals, np.float64).reshape(-1, 3))
        object.__setattr__(self, "face_material", np.ascontiguousarray(self.face_material, np.int32).reshape(-1))
        object.__setattr__(self, "materials", tuple(self.materials))
        n_v, n_t = len(self.positions), len(self.triangles)
        if n_t == 0:
            raise ValueError("triangles: the mesh has no triangle")
        if self.triangles.min() < 0 or self.triangles.max() >= n_v:
            raise ValueError(f"triangles: vertex indices must lie in [0, {n_v}), got {self.triangles.min()}.."
                             f"{self.triangles.max()}")  # fmt: skip
        if len(self.uv) != n_v or (self.normals is not None and len(self.normals) != n_v):
            raise ValueError(f"uv: expected one row per vertex ({n_v})")
        if len(self.face_material) != n_t or self.face_material.min() < 0 or \
                self.face_material.max() >= len(self.materials):  # fmt: skip
            raise ValueError("face_material: one index into materials per triangle")
        for name, a in (("positions", self.positions), ("uv", self.uv), ("normals", self.normals)):
            if a is not None and not np.isfinite(a).all():
                raise ValueError(f"{name}: must be finite (NaN or inf found)")
        if not self.digest:
            h = hashlib.sha256()
            for a in (self.positions, self.triangles, self.uv, self.normals, self.face_material):
                h.update(b"-" if a is None else a.tobytes())
            h.update(repr(self.materials).encode())
            object.__setattr__(self, "digest", h.hexdigest())

    @property
    def n_triangles(self) -> int:
        """Number of triangles."""
        return len(self.triangles)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi): the axis-aligned bounding box of the vertices the triangles use."""
        used = np.zeros(len(self.positions), bool)
        used[self.triangles.ravel()] = True
        pts = self.positions[used]
        return pts.min(axis=0), pts.max(axis=0)

    def rows(self) -> np.ndarray:
        """The triangles' kernel rows, float64 (T, TRIANGLE_WIDTH) (layout in ``surfaces._triangle_kind``)."""
        if "rows" not in self._packed:
            self._packed["rows"] = triangle_rows(self.positions, self.triangles, self.uv, self.normals)
        return self._packed["rows"]


def face_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Unnormalised (T, 3) normals (p1 - p0) x (p2 - p0): twice each triangle's area, along its normal."""
    p0 = positions[triangles[:, 0]]
    a, b = positions[triangles[:, 1]] - p0, positions[triangles[:, 2]] - p0
    # the cross product written out: np.cross on (T, 3) rows is several times slower
    return np.stack([a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
                     a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)  # fmt: skip


def triangle_rows(positions: np.ndarray, triangles: np.ndarray, uv: np.ndarray, normals: np.ndarray | None):
    """Kernel rows of triangles: corner p0, edges, curvature, the uv matrix and the corner normals.

    The curvature of a triangle (the ray cones' surface spread) is the mean over its three edges of
    (n_j - n_i).(p_j - p_i) / |p_j - p_i|^2 with unit corner normals, the normal curvature along the
    edge that the interpolated normals describe (1/r on a tessellated sphere, 0 on a flat triangle),
    taken toward n0's side; flat triangles (no normals) have 0.
    """
    corners = [positions[triangles[:, c]] for c in range(3)]
    t = [uv[triangles[:, c]] for c in range(3)]
    rows = np.empty((len(triangles), surfaces.TRIANGLE_WIDTH))
    rows[:, 0:3] = corners[0]
    np.subtract(corners[1], corners[0], out=rows[:, 3:6])
    np.subtract(corners[2], corners[0], out=rows[:, 6:9])
    rows[:, 9] = 0.0
    np.subtract(t[1][:, 0], t[0][:, 0], out=rows[:, 10])
    np.subtract(t[2][:, 0], t[0][:, 0], out=rows[:, 11])
    rows[:, 12] = t[0][:, 0]
    np.subtract(t[1][:, 1], t[0][:, 1], out=rows[:, 13])
    np.subtract(t[2][:, 1], t[0][:, 1], out=rows[:, 14])
    rows[:, 15] = t[0][:, 1]
    if normals is None:
        fn = face_normals(positions, triangles)
        fn /= np.sqrt(np.einsum("ij,ij->i", fn, fn))[:, None]
        n = [fn, fn, fn]
    else:
        unit = normals / np.maximum(np.sqrt(np.einsum("ij,ij->i", normals, normals)), 1e-300)[:, None]
        n = [unit[triangles[:, c]] for c in range(3)]
        k = rows[:, 9]
        for i, j in ((0, 1), (1, 2), (2, 0)):
            dp = corners[j] - corners[i]
            k += np.einsum("ij,ij->i", n[j] - n[i], dp) / np.einsum("ij,ij->i", dp, dp)
        k /= 3.0
    rows[:, 16:19] = n[0]
    np.subtract(n[1], n[0], out=rows[:, 19:22])
    np.subtract(n[2], n[0], out=rows[:, 22:25])
    return rows


@dataclass
class PackedGeometry:
    """A scene's geometry as the ray-casting kernels take it.

    Attributes:
        kinds: int32 (R,) kind id per row (R >= 1: padded when the scene is empty).
        params: float64 (R, width) rows: the analytic primitives, then every mesh's triangles.
        prim_material: int32 (R,) material id per row.
        n_prims: number of analytic primitives (rows ``n_prims..`` are triangles).
        mesh: the ``wp.Mesh`` of the triangles (face f is row ``n_prims + f``), or None.
        triangles: whether the scene has triangles (the kernels' ``triangles`` flag).
    """

    kinds: np.ndarray
    params: np.ndarray
    prim_material: np.ndarray
    n_prims: int
    mesh: object | None
    triangles: bool

    @property
    def mesh_id(self) -> int:
        """The ``wp.Mesh`` id for the kernels' ``mesh`` argument (0 without triangles)."""
        return int(self.mesh.id) if self.mesh is not None else 0


def pack_geometry(scene, device) -> PackedGeometry:
    """Pack ``scene``'s primitives and meshes for ``sampling.kernels.raycast`` on ``device``."""
    from sampling.scene.primitives import pack_primitives

    index = {name: k for k, name in enumerate(scene.material_names)}
    kinds, params = pack_primitives(list(scene.primitives))
    prim_material = np.array([index[p.material] for p in scene.primitives], np.int32)
    n_prims = len(scene.primitives)
    meshes = tuple(getattr(scene, "meshes", ()))
    if not meshes:
        if n_prims == 0:  # pad: Warp arrays can't be empty; n_prims = 0 means they are never read
            kinds, params = np.zeros(1, np.int32), np.zeros((1, surfaces.PARAM_WIDTH))
            prim_material = np.zeros(1, np.int32)
        return PackedGeometry(kinds, params, prim_material, n_prims, None, False)
    from concurrent.futures import ThreadPoolExecutor

    # Warp builds the BVH in native code without the GIL: on a second core while NumPy packs the rows.
    on_cpu = str(device).startswith("cpu")
    with ThreadPoolExecutor(1) as pool:
        bvh = pool.submit(warp_mesh, meshes, device) if on_cpu else None
        rows = np.zeros((n_prims, surfaces.TRIANGLE_WIDTH))
        rows[:, : surfaces.PARAM_WIDTH] = params
        tri_rows = [m.rows() for m in meshes]
        tri_material = [np.array([index[n] for n in m.materials], np.int32)[m.face_material] for m in meshes]
        n_tri = sum(len(r) for r in tri_rows)
        kinds = np.concatenate([kinds, np.full(n_tri, surfaces.TRIANGLE, np.int32)])
        # one mesh and no analytic primitive (a glTF scene): its rows are the parameters, no copy
        params = tri_rows[0] if n_prims == 0 and len(tri_rows) == 1 else np.concatenate([rows, *tri_rows])
        prim_material = np.concatenate([prim_material, *tri_material])
        mesh = bvh.result() if on_cpu else warp_mesh(meshes, device)
    return PackedGeometry(kinds, params, prim_material, n_prims, mesh, True)


_WARP_MESHES: dict = {}


def warp_mesh(meshes: tuple[TriangleMesh, ...], device):
    """The ``wp.Mesh`` (BVH) of the meshes' triangles concatenated, float32, cached for the last scene."""
    import warp as wp

    key = (tuple(id(m) for m in meshes), str(device))
    hit = _WARP_MESHES.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], meshes, strict=True)):
        return hit[1]
    points, indices, base = [], [], 0
    for m in meshes:
        points.append(m.positions)
        indices.append(m.triangles.astype(np.int64) + base)
        base += len(m.positions)
    pts = wp.array(np.concatenate(points).astype(np.float32), dtype=wp.vec3, device=device)
    idx = wp.array(np.concatenate(indices).astype(np.int32).reshape(-1), dtype=wp.int32, device=device)
    # the median split builds about 1.6x faster than Warp's default on the CPU (1 M triangles: 0.8 s
    # against 1.3 s CPU time), and primary rays are a small part of a render
    mesh = wp.Mesh(points=pts, indices=idx, bvh_constructor="median")
    _WARP_MESHES.clear()  # one scene's BVH at a time: a 1 M-triangle tree is ~100 MB
    _WARP_MESHES[key] = (meshes, mesh)
    return mesh


def mesh_bytes(n_triangles: int, n_vertices: int) -> int:
    """The up-front memory estimate of a mesh of this size (see ``MESH_BYTES_PER_TRIANGLE``)."""
    return int(n_triangles) * MESH_BYTES_PER_TRIANGLE + int(n_vertices) * MESH_BYTES_PER_VERTEX
