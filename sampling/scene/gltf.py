"""glTF 2.0 (.gltf with embedded or external buffers and images, .glb) to a ``Scene``, through pygltflib.

pygltflib reads the file's JSON and GLB chunks and decodes data URIs; this module turns its objects
into texsim's: accessors into arrays (every offset, stride, count and componentType checked against
the spec before a byte is read), the default scene's node hierarchy (matrix or TRS, quaternions
x, y, z, w) into world-space triangles (strips and fans converted, as glTF 2.0 §3.7.2.1 orders them),
``baseColorTexture`` x ``baseColorFactor`` into ``Textured`` materials with the texture's sampler
(wrapS/wrapT/magFilter/minFilter, glTF's defaults when absent) and ``KHR_texture_transform``
(applied to the uvs: they are affine, so per-vertex application is exact), the first perspective
camera. Every error names the file and the glTF field: ``model.gltf: accessors[2].byteOffset: ...``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from sampling import _memory
from sampling.sampler import Sampler
from sampling.scene.camera import Camera
from sampling.scene.materials import Diffuse, Textured
from sampling.scene.mesh import TriangleMesh, face_normals, mesh_bytes

# glTF 2.0 §3.6.2.2: componentType -> dtype; §5.1.1: type -> components.
_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_TYPE_SIZE = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
# Which componentTypes each attribute may have (§3.7.2.1); uvs may be normalized integers.
_ALLOWED = {"POSITION": ({5126}, "VEC3"), "NORMAL": ({5126}, "VEC3"),
            "TEXCOORD": ({5126, 5121, 5123}, "VEC2"), "indices": ({5121, 5123, 5125}, "SCALAR")}  # fmt: skip
_WRAPS = {10497: "repeat", 33071: "clamp_to_edge", 33648: "mirrored_repeat"}
_MAG = {9728: "nearest", 9729: "linear"}
_MIN = {9728: "nearest", 9729: "linear", 9984: "nearest_mipmap_nearest", 9985: "linear_mipmap_nearest",
        9986: "nearest_mipmap_linear", 9987: "linear_mipmap_linear"}  # fmt: skip
SUPPORTED_REQUIRED = ("KHR_texture_transform", "KHR_materials_emissive_strength")
"""``extensionsRequired`` entries texsim honours (the others are refused by name)."""
_TRIANGLE_MODES = (4, 5, 6)


class GltfError(ValueError):
    """A field of a glTF file that can't be used: ``key`` is its JSON path."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        super().__init__(message)


def load_gltf(path: Path, *, allowed_dir: Path | None = None) -> dict[str, Any]:
    """Read a .gltf/.glb file into the parts of a ``Scene``: camera (or None), materials, meshes, caveats.

    Args:
        path: the file.
        allowed_dir: the folder external uris must stay inside (default: the file's folder).

    Raises:
        GltfError: naming the field for anything texsim can't read.
    """
    import pygltflib

    data = path.read_bytes()
    try:
        gltf = pygltflib.GLTF2.load_from_bytes(data) if data[:4] == b"glTF" else pygltflib.GLTF2.from_json(data)
    except Exception as exc:  # pygltflib raises what its JSON and dataclass decoders raise
        first = str(exc).splitlines()[0] if str(exc) else repr(exc)
        raise GltfError("", f"not a readable glTF 2.0 file: {first}") from None
    try:
        return _Reader(gltf, path, allowed_dir or path.parent).scene_parts()
    except (TypeError, AttributeError, KeyError, IndexError, OverflowError) as exc:
        # a value of the wrong JSON type where the checks above expect a number, list or object
        raise GltfError("", f"malformed glTF structure ({type(exc).__name__}: {exc})") from None


class _Reader:
    def __init__(self, gltf, path: Path, allowed_dir: Path) -> None:
        self.g, self.path, self.allowed_dir = gltf, path, allowed_dir.resolve()
        self._buffers: dict[int, bytes] = {}
        self.caveats: list[str] = []
        version = str(getattr(gltf.asset, "version", "") or "")
        if version.split(".")[0] != "2":
            raise GltfError("asset.version", f"glTF version {version!r} is not supported (texsim reads 2.x)")
        for k, ext in enumerate(gltf.extensionsRequired or []):
            if ext not in SUPPORTED_REQUIRED:
                raise GltfError(f"extensionsRequired[{k}]", f"{ext} is required but texsim can't decode it "
                                f"(supported: {', '.join(SUPPORTED_REQUIRED)})")  # fmt: skip

    # ---- buffers and accessors
    def _uri_bytes(self, key: str, uri: str) -> bytes:
        if uri.startswith("data:"):
            from urllib.request import urlopen

            try:  # the standard library's RFC 2397 decoder (pygltflib's knows only octet-stream buffers)
                with urlopen(uri) as response:  # noqa: S310 (a data: URL, never a network one)
                    return response.read()
            except (OSError, ValueError) as exc:
                raise GltfError(key, f"bad data uri: {exc}") from None
        from urllib.parse import unquote

        target = (self.path.parent / unquote(uri)).resolve()
        if not target.is_relative_to(self.allowed_dir):
            raise GltfError(key, f"{uri!r} points outside the scene's folder {self.allowed_dir} (not read)")
        if not target.is_file():
            raise GltfError(key, f"file not found: {target}")
        return target.read_bytes()

    def buffer(self, index: int) -> bytes:
        if index not in self._buffers:
            key = f"buffers[{index}]"
            if not 0 <= index < len(self.g.buffers):
                raise GltfError(key, "no such buffer")
            buf = self.g.buffers[index]
            if buf.uri is None:
                blob = self.g.binary_blob()
                if blob is None:
                    raise GltfError(f"{key}.uri", "missing (and the file has no GLB binary chunk)")
                data = bytes(blob)
            else:
                data = self._uri_bytes(f"{key}.uri", buf.uri)
            if len(data) < (buf.byteLength or 0):
                raise GltfError(f"{key}.byteLength", f"{buf.byteLength} bytes declared, {len(data)} present")
            self._buffers[index] = data
        return self._buffers[index]

    def view_bytes(self, index: int, key: str) -> tuple[bytes, int, int | None]:
        """(buffer bytes, start offset, byteStride) of bufferView ``index``, its range checked."""
        if not 0 <= index < len(self.g.bufferViews):
            raise GltfError(key, f"bufferView {index} does not exist")
        view = self.g.bufferViews[index]
        data = self.buffer(view.buffer)
        start = view.byteOffset or 0
        if start < 0 or start + view.byteLength > len(data):
            raise GltfError(f"bufferViews[{index}].byteLength", f"offset {start} + length {view.byteLength} runs "
                            f"past buffer {view.buffer} ({len(data)} bytes)")  # fmt: skip
        return data[start : start + view.byteLength], start, view.byteStride

    def accessor(self, index: Any, semantic: str) -> np.ndarray:
        """Accessor ``index`` as float64 (count, components) (or int64 for indices), checked."""
        key = f"accessors[{index}]"
        if not isinstance(index, int) or not 0 <= index < len(self.g.accessors):
            raise GltfError(key, "no such accessor")
        acc = self.g.accessors[index]
        allowed, want_type = _ALLOWED["TEXCOORD" if semantic.startswith("TEXCOORD") else semantic]
        if acc.componentType not in allowed:
            raise GltfError(f"{key}.componentType", f"{acc.componentType} is not allowed for {semantic} "
                            f"(allowed: {sorted(allowed)})")  # fmt: skip
        if acc.type != want_type:
            raise GltfError(f"{key}.type", f"{semantic} needs {want_type}, got {acc.type!r}")
        if acc.sparse is not None:
            raise GltfError(f"{key}.sparse", "sparse accessors are not supported")
        dtype = np.dtype(_COMPONENTS[acc.componentType]).newbyteorder("<")
        comps = _TYPE_SIZE[acc.type]
        count = acc.count
        if not isinstance(count, int) or count < 1:
            raise GltfError(f"{key}.count", f"must be >= 1, got {count!r}")
        if acc.bufferView is None:
            raise GltfError(f"{key}.bufferView", "missing (accessors without data are not supported)")
        data, _, stride = self.view_bytes(acc.bufferView, f"{key}.bufferView")
        offset = acc.byteOffset or 0
        elem = dtype.itemsize * comps
        stride = stride or elem
        if stride < elem:
            raise GltfError(f"bufferViews[{acc.bufferView}].byteStride", f"{stride} is less than one element ({elem})")
        if offset < 0 or offset % dtype.itemsize:
            raise GltfError(f"{key}.byteOffset", f"{offset} is not a multiple of the component size")
        end = offset + stride * (count - 1) + elem
        if end > len(data):
            raise GltfError(f"{key}.byteOffset", f"offset {offset} + stride {stride} x count {count} needs {end} "
                            f"bytes, bufferView {acc.bufferView} has {len(data)}")  # fmt: skip
        raw = np.ndarray((count, comps), dtype, buffer=data, offset=offset, strides=(stride, dtype.itemsize))
        if semantic == "indices":
            return raw[:, 0].astype(np.int64)
        out = raw.astype(np.float64)
        if acc.normalized and acc.componentType != 5126:
            out /= float(np.iinfo(dtype).max)
        if not np.isfinite(out).all():
            bad = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
            raise GltfError(key, f"{semantic}: NaN or inf at element {bad}")
        return out

    # ---- textures and materials
    def texture(self, index: int, key: str, factor: np.ndarray):
        from sampling.texture import Texture

        if not isinstance(index, int) or not 0 <= index < len(self.g.textures):
            raise GltfError(f"{key}.index", f"texture {index!r} does not exist")
        tex = self.g.textures[index]
        if tex.source is None or not 0 <= tex.source < len(self.g.images):
            raise GltfError(f"textures[{index}].source", f"image {tex.source!r} does not exist")
        image = self.g.images[tex.source]
        ikey = f"images[{tex.source}]"
        if image.uri is not None:
            data = self._uri_bytes(f"{ikey}.uri", image.uri)
        elif image.bufferView is not None:
            data = self.view_bytes(image.bufferView, f"{ikey}.bufferView")[0]
        else:
            raise GltfError(ikey, "neither a uri nor a bufferView")
        pixels = decode_image(data, f"{ikey}")
        linear = Texture(pixels, color_space="srgb").data  # baseColorTexture is sRGB (glTF §3.9.2)
        channels = min(linear.shape[2], 4)
        scale = np.ones(channels)
        scale[: min(channels, 4)] = factor[:channels] if channels >= 3 else factor[0]
        return Texture(linear[..., :channels] * scale, color_space="linear", name=f"{self.path.name}:{ikey}"), \
            self.sampler(tex.sampler)  # fmt: skip

    def sampler(self, index: int | None) -> Sampler:
        if index is None:  # glTF: no sampler means repeat wrapping and auto filtering: texsim's trilinear
            return Sampler()
        key = f"samplers[{index}]"
        if not 0 <= index < len(self.g.samplers):
            raise GltfError(key, "no such sampler")
        s = self.g.samplers[index]
        fields = {}
        for name, value, table, field in (("wrapS", s.wrapS, _WRAPS, "wrap_u"), ("wrapT", s.wrapT, _WRAPS, "wrap_v"),
                                          ("magFilter", s.magFilter, _MAG, "mag_filter"),
                                          ("minFilter", s.minFilter, _MIN, "min_filter")):  # fmt: skip
            if value is None:
                continue
            if value not in table:
                raise GltfError(f"{key}.{name}", f"{value} is not a glTF {name} value ({sorted(table)})")
            fields[field] = table[value]
        return Sampler(**fields)

    def materials(self) -> tuple[dict[str, Any], list[dict]]:
        """Scene materials by name and, per glTF material, its name, texCoord set and uv transform."""
        out: dict[str, Any] = {}
        info: list[dict] = []
        unmodelled: dict[str, list[str]] = {}
        for k, m in enumerate(self.g.materials or []):
            name = f"{m.name or 'material'}#{k}"
            pbr = m.pbrMetallicRoughness
            factor = np.asarray((pbr.baseColorFactor if pbr and pbr.baseColorFactor else [1, 1, 1, 1]), float)
            if factor.shape != (4,) or not np.isfinite(factor).all():
                raise GltfError(f"materials[{k}].pbrMetallicRoughness.baseColorFactor", "expected 4 finite numbers")
            tinfo = pbr.baseColorTexture if pbr else None
            entry = {"name": name, "texcoord": None, "transform": np.eye(3)}
            if tinfo is not None:
                key = f"materials[{k}].pbrMetallicRoughness.baseColorTexture"
                texture, sampler = self.texture(tinfo.index, key, factor)
                out[name] = Textured(texture, sampler)
                entry["texcoord"] = tinfo.texCoord or 0
                ext = (tinfo.extensions or {}).get("KHR_texture_transform")
                if ext is not None:
                    entry["transform"] = texture_transform(ext, f"{key}.extensions.KHR_texture_transform")
                    entry["texcoord"] = ext.get("texCoord", entry["texcoord"])
            else:
                out[name] = Diffuse(tuple(float(c) for c in factor[:3]))
            for field, present in (("metallic-roughness", pbr is not None and pbr.metallicRoughnessTexture),
                                   ("normal map", m.normalTexture), ("occlusion", m.occlusionTexture),
                                   ("emissive", m.emissiveTexture or any(m.emissiveFactor or [])),
                                   ("alpha " + str(m.alphaMode), m.alphaMode not in (None, "OPAQUE"))):  # fmt: skip
                if present:
                    unmodelled.setdefault(field, []).append(name)
            info.append(entry)
        for field, names in unmodelled.items():
            self.caveats.append(f"{self.path.name}: {field} not modelled (base colour only) in {', '.join(names)}")
        return out, info

    # ---- geometry
    def node_matrices(self) -> list[tuple[int, np.ndarray]]:
        """(node index, world matrix) of every node of the default scene, depth first."""
        scenes = self.g.scenes or []
        if not scenes:
            roots = list(range(len(self.g.nodes)))
        else:
            s = self.g.scene or 0
            if not 0 <= s < len(scenes):
                raise GltfError("scene", f"scene {s} does not exist")
            roots = list(scenes[s].nodes or [])
        out, stack, seen = [], [(r, np.eye(4), f"scenes[{self.g.scene or 0}].nodes") for r in roots], set()
        while stack:
            n, parent, key = stack.pop()
            if not isinstance(n, int) or not 0 <= n < len(self.g.nodes):
                raise GltfError(key, f"node {n!r} does not exist")
            if n in seen:
                raise GltfError(f"nodes[{n}]", "the node hierarchy has a cycle or a shared child")
            seen.add(n)
            world = parent @ local_matrix(self.g.nodes[n], f"nodes[{n}]")
            out.append((n, world))
            stack.extend((c, world, f"nodes[{n}].children") for c in reversed(self.g.nodes[n].children or []))
        return out

    def scene_parts(self) -> dict[str, Any]:
        materials, info = self.materials()
        default_name = None
        positions, normals, uvs, tris, face_mat = [], [], [], [], []
        base = 0
        has_normals = True
        estimate_tris = estimate_verts = 0
        nodes = self.node_matrices()
        for n, _world in nodes:
            mesh_index = self.g.nodes[n].mesh
            if mesh_index is None:
                continue
            if not 0 <= mesh_index < len(self.g.meshes):
                raise GltfError(f"nodes[{n}].mesh", f"mesh {mesh_index} does not exist")
            for p, prim in enumerate(self.g.meshes[mesh_index].primitives):
                if (prim.mode if prim.mode is not None else 4) not in _TRIANGLE_MODES:
                    continue
                pos_acc = prim.attributes.POSITION
                if pos_acc is None:
                    raise GltfError(f"meshes[{mesh_index}].primitives[{p}].attributes.POSITION", "missing")
                acc = self.g.accessors[pos_acc] if 0 <= pos_acc < len(self.g.accessors) else None
                count = acc.count if acc is not None else 0
                estimate_verts += count
                estimate_tris += (self.g.accessors[prim.indices].count if prim.indices is not None and
                                  0 <= prim.indices < len(self.g.accessors) else count) // 3 + 1  # fmt: skip
        try:
            _memory.check(f"the meshes of {self.path.name} ({estimate_tris} triangles)",
                          mesh_bytes(estimate_tris, estimate_verts))  # fmt: skip
        except MemoryError as exc:
            raise GltfError("meshes", str(exc)) from None
        for n, world in nodes:
            mesh_index = self.g.nodes[n].mesh
            if mesh_index is None:
                continue
            for p, prim in enumerate(self.g.meshes[mesh_index].primitives):
                key = f"meshes[{mesh_index}].primitives[{p}]"
                mode = prim.mode if prim.mode is not None else 4
                if mode not in _TRIANGLE_MODES:
                    self.caveats.append(f"{self.path.name}: {key}: points and lines (mode {mode}) are not rendered")
                    continue
                pos = self.accessor(prim.attributes.POSITION, "POSITION")
                count = len(pos)
                if prim.indices is not None:
                    idx = self.accessor(prim.indices, "indices")
                    if idx.size and (idx.min() < 0 or idx.max() >= count):
                        raise GltfError(f"{key}.indices", f"index {int(idx.max())} out of range for {count} vertices")
                else:
                    idx = np.arange(count)
                tri = triangulate(idx, mode)
                if prim.material is None:
                    mat_name = default_name = default_name or "default"
                    materials.setdefault(mat_name, Diffuse())
                    texcoord, transform = None, np.eye(3)
                else:
                    if not 0 <= prim.material < len(info):
                        raise GltfError(f"{key}.material", f"material {prim.material} does not exist")
                    mi = info[prim.material]
                    mat_name, texcoord, transform = mi["name"], mi["texcoord"], mi["transform"]
                uv = np.zeros((count, 2))
                if texcoord is not None:
                    acc = getattr(prim.attributes, f"TEXCOORD_{texcoord}", None)
                    if acc is None:
                        raise GltfError(f"{key}.attributes.TEXCOORD_{texcoord}",
                                        f"missing: material {mat_name!r} is textured through TEXCOORD_{texcoord}")
                    uv = self.accessor(acc, f"TEXCOORD_{texcoord}")
                    if len(uv) != count:
                        raise GltfError(f"accessors[{acc}].count", f"{len(uv)} uvs for {count} positions")
                    uv = uv @ transform[:2, :2].T + transform[:2, 2]
                identity = np.array_equal(world, np.eye(4))  # most files: no transform to apply
                wpos = pos if identity else pos @ world[:3, :3].T + world[:3, 3]
                if prim.attributes.NORMAL is not None:
                    nrm = self.accessor(prim.attributes.NORMAL, "NORMAL")
                    if len(nrm) != count:
                        raise GltfError(f"accessors[{prim.attributes.NORMAL}].count", "one normal per position needed")
                    if not identity:  # the inverse transpose, then unit length again
                        nrm = nrm @ np.linalg.inv(world[:3, :3])
                        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
                    normals.append(nrm)
                else:
                    has_normals = False
                    normals.append(np.zeros((count, 3)))
                keep = np.linalg.norm(face_normals(wpos, tri), axis=1) > 0.0
                positions.append(wpos)
                uvs.append(uv)
                tris.append(tri[keep] + base)
                face_mat.append((mat_name, int(keep.sum())))
                base += count
        if not tris or sum(len(t) for t in tris) == 0:
            raise GltfError("meshes", "the default scene has no triangle")
        names = tuple(dict.fromkeys(name for name, _ in face_mat))
        fm = np.concatenate([np.full(c, names.index(name), np.int32) for name, c in face_mat])
        used = {name for name, _ in face_mat}
        mesh = TriangleMesh(np.concatenate(positions), np.concatenate(tris), np.concatenate(uvs),
                            np.concatenate(normals) if has_normals else None, fm, names,
                            source=str(self.path))  # fmt: skip
        return {"materials": {k: v for k, v in materials.items() if k in used}, "meshes": (mesh,),
                "camera": self.camera(nodes), "caveats": tuple(self.caveats)}  # fmt: skip

    def camera(self, nodes) -> dict | None:
        """The first camera's node pose and field of view, or None when the file has none."""
        for n, world in nodes:
            c = self.g.nodes[n].camera
            if c is None:
                continue
            if not 0 <= c < len(self.g.cameras or []):
                raise GltfError(f"nodes[{n}].camera", f"camera {c} does not exist")
            cam = self.g.cameras[c]
            if cam.type != "perspective" or cam.perspective is None:
                self.caveats.append(f"{self.path.name}: cameras[{c}] is {cam.type}; framed automatically instead")
                return None
            yfov = math.degrees(float(cam.perspective.yfov))
            aspect = cam.perspective.aspectRatio
            eye = world[:3, 3]
            forward = -world[:3, 2]
            up = world[:3, 1]
            if not 0 < yfov < 180 or np.linalg.norm(forward) == 0:
                raise GltfError(f"cameras[{c}].perspective.yfov", f"{cam.perspective.yfov} is not in (0, pi)")
            height = 512
            width = int(round(height * aspect)) if aspect else height
            return {"position": tuple(eye), "look_at": tuple(eye + forward / np.linalg.norm(forward)),
                    "up": tuple(up), "fov_y": yfov, "resolution": (max(width, 1), height)}  # fmt: skip
        return None


def local_matrix(node, key: str) -> np.ndarray:
    """A node's local 4x4 matrix: ``matrix`` (column-major) or T R S (glTF §3.5.3)."""
    if node.matrix is not None:
        m = np.asarray(node.matrix, float)
        if m.shape != (16,) or not np.isfinite(m).all():
            raise GltfError(f"{key}.matrix", "expected 16 finite numbers")
        return m.reshape(4, 4).T
    t = np.asarray(node.translation if node.translation is not None else [0, 0, 0], float)
    q = np.asarray(node.rotation if node.rotation is not None else [0, 0, 0, 1], float)
    s = np.asarray(node.scale if node.scale is not None else [1, 1, 1], float)
    for name, v, n in (("translation", t, 3), ("rotation", q, 4), ("scale", s, 3)):
        if v.shape != (n,) or not np.isfinite(v).all():
            raise GltfError(f"{key}.{name}", f"expected {n} finite numbers")
    x, y, z, w = q / max(np.linalg.norm(q), 1e-300)
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])  # fmt: skip
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m


def triangulate(idx: np.ndarray, mode: int) -> np.ndarray:
    """Triangles (n, 3) of a TRIANGLES (4), TRIANGLE_STRIP (5) or TRIANGLE_FAN (6) index list."""
    if mode == 4:
        return idx[: len(idx) // 3 * 3].reshape(-1, 3)
    k = np.arange(max(len(idx) - 2, 0))
    if mode == 5:  # strip: triangle i is (i, i+1, i+2), odd ones reversed to keep the winding
        a, b = np.where(k % 2 == 0, k, k + 1), np.where(k % 2 == 0, k + 1, k)
        return np.stack([idx[a], idx[b], idx[k + 2]], axis=1)
    return np.stack([np.full(len(k), idx[0]), idx[k + 1], idx[k + 2]], axis=1)


def texture_transform(ext: Any, key: str) -> np.ndarray:
    """KHR_texture_transform's 3x3 uv matrix T(offset) R(rotation) S(scale)."""
    if not isinstance(ext, dict):
        raise GltfError(key, "expected an object")
    try:
        off = np.asarray(ext.get("offset", [0, 0]), float)
        rot = float(ext.get("rotation", 0.0))
        scale = np.asarray(ext.get("scale", [1, 1]), float)
    except (TypeError, ValueError):
        raise GltfError(key, "offset, scale: 2 numbers; rotation: a number") from None
    if off.shape != (2,) or scale.shape != (2,) or not np.isfinite([*off, rot, *scale]).all():
        raise GltfError(key, "offset, scale: 2 finite numbers; rotation: a finite number")
    c, s = math.cos(rot), math.sin(rot)
    # The extension's GLSL: mat3(cos, -sin, 0, sin, cos, 0, 0, 0, 1) (column-major), after the scale.
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.array([[1, 0, off[0]], [0, 1, off[1]], [0, 0, 1.0]]) @ r @ np.diag([scale[0], scale[1], 1.0])


def decode_image(data: bytes, key: str) -> np.ndarray:
    """An image file's pixels as uint8/uint16 (H, W, C), through imageio."""
    import imageio.v3 as iio

    try:
        pixels = np.asarray(iio.imread(io.BytesIO(data)))
    except Exception as exc:  # imageio's plugins raise their own types for corrupt files
        raise GltfError(key, f"the image does not decode: {str(exc).splitlines()[0] if str(exc) else exc!r}") from None
    if pixels.ndim == 2:
        pixels = pixels[..., None]
    if pixels.ndim != 3 or pixels.shape[2] > 4 or pixels.size == 0:
        raise GltfError(key, f"unsupported image shape {pixels.shape}")
    return pixels


def auto_camera(meshes, fov_y: float = 45.0, resolution=(512, 512)) -> Camera:
    """A camera framing the meshes' bounding box from the front-right-above, its sphere filling the view."""
    boxes = [m.bounds() for m in meshes]
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    center = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    direction = np.array([0.35, 0.45, 1.0])
    dist = radius / math.sin(math.radians(fov_y) / 2) * 1.05
    return Camera(tuple(center + direction / np.linalg.norm(direction) * dist), tuple(center), fov_y=fov_y,
                  resolution=resolution)  # fmt: skip
