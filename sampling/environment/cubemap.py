"""Cube maps: six square faces in GL order (+X, −X, +Y, −Y, +Z, −Z), per-face mip chains, equirect conversion.

Each face is a :class:`sampling.Texture` (so colour space, dtype handling and explicit mip levels work
exactly as for 2D textures) whose mip chain is a 2D texture's :class:`MipChain`. ``data[j, i]`` of
face f is the texel centred at s = (i + ½)/S, t = (j + ½)/S of Table 8.19's face coordinates.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from sampling._locked import TakesTurns
from sampling.environment.cube_faces import (
    FACE_NAMES,
    CubeFaces,
    face_st_axes,
    face_st_to_direction,
)
from sampling.environment.hdr_files import EXR_SUFFIXES, HDR_SUFFIXES, read_hdr
from sampling.environment.latlong import LatLongMap, direction_to_latlong, latlong_texel_footprints, sample_latlong
from sampling.mipmap import texel_storage
from sampling.sample_cube import sample_cube
from sampling.texture import Texture, to_linear_float


def _load_image(path: str | os.PathLike, name: str) -> np.ndarray:
    path = os.fspath(path)
    if os.path.splitext(path)[1].lower() in HDR_SUFFIXES + EXR_SUFFIXES:
        return read_hdr(path)
    try:
        return Texture.from_file(path).data
    except (FileNotFoundError, ValueError) as exc:
        raise type(exc)(f"{name}: {exc}") from exc


def _face_list(faces: object, name: str) -> list[np.ndarray]:
    """Six face arrays from an array (6, S, S[, C]) or a sequence of six arrays or paths."""
    if isinstance(faces, np.ndarray):
        if faces.ndim not in (3, 4):
            raise ValueError(f"{name}: expected shape (6, S, S) or (6, S, S, C), got {faces.shape}")
        items: Sequence = list(faces)
    elif isinstance(faces, (list, tuple)):
        items = faces
    else:
        raise TypeError(
            f"{name}: expected an array (6, S, S, C) or a sequence of six faces, got {type(faces).__name__}"
        )
    if len(items) != 6:
        raise ValueError(f"{name}: a cube map needs 6 faces (+X, -X, +Y, -Y, +Z, -Z), got {len(items)}")
    out = []
    for k, item in enumerate(items):
        if isinstance(item, (str, os.PathLike)):
            item = _load_image(item, f"{name}[{k}]")
        if not isinstance(item, np.ndarray):
            raise TypeError(f"{name}[{k}]: expected a NumPy array or a path, got {type(item).__name__}")
        out.append(item)
    first = out[0].shape
    for k, face in enumerate(out):
        if face.ndim < 2 or face.shape[0] != face.shape[1]:
            raise ValueError(f"{name}[{k}] ({FACE_NAMES[k]}): cube faces must be square, got shape {face.shape}")
        if face.shape != first:
            raise ValueError(f"{name}[{k}] ({FACE_NAMES[k]}): shape {face.shape} does not match face 0's {first}")
        if face.dtype != out[0].dtype:
            raise ValueError(
                f"{name}[{k}] ({FACE_NAMES[k]}): dtype {face.dtype} does not match face 0's {out[0].dtype}"
            )
    return out


def check_faces(faces: object, name: str = "faces") -> np.ndarray:
    """Validate six faces and return them as linear float32 (6, S, S, C) (no colour-space decoding)."""
    items = _face_list(faces, name)
    return np.stack([to_linear_float(f, f"{name}[{k}]", "linear") for k, f in enumerate(items)])


class CubeMap(CubeFaces, TakesTurns):
    """A cube map: six square faces and their mip chains.

    Args:
        faces: array (6, S, S) or (6, S, S, C), C in 1..4, or a sequence of six (S, S[, C]) arrays or
            image paths (.hdr/.exr through :mod:`sampling.environment.hdr_files`, others through imageio), GL order.
        mip_levels: explicit levels 1..n, each an array (6, S_k, S_k, C) of GL size, as for 2D.
        color_space: as for :class:`sampling.Texture` (None: sRGB for uint8, linear otherwise).
        mip_filter: ``"box"`` (default) or ``"lanczos"``, per face.
        name: a label for reports.
    """

    def __init__(
        self,
        faces: object,
        *,
        mip_levels: Sequence[np.ndarray] | None = None,
        color_space: str | None = None,
        mip_filter: str = "box",
        name: str = "",
    ):
        items = _face_list(faces, "faces")
        if mip_levels is not None and not isinstance(mip_levels, (list, tuple)):
            kind = type(mip_levels).__name__
            raise TypeError(f"mip_levels: expected a list of arrays (6, S_k, S_k, C), got {kind}")
        levels = [_face_list(level, f"mip_levels[{k}]") for k, level in enumerate(mip_levels or ())]
        self.textures = []
        for f in range(6):
            try:
                tex = Texture(items[f], color_space=color_space, mip_levels=[lv[f] for lv in levels] or None,
                              mip_filter=mip_filter, name=f"{name}{FACE_NAMES[f]}")
            except (TypeError, ValueError) as exc:
                # Texture names its own arguments ("data", "mip_levels[k]"); say which face too.
                msg = str(exc).replace("data:", "", 1).strip() if str(exc).startswith("data:") else str(exc)
                raise type(exc)(f"faces[{f}] ({FACE_NAMES[f]}): {msg}") from exc
            self.textures.append(tex)
        self.name = name
        self.faces = np.stack([t.data for t in self.textures])
        self._storage: dict[tuple, object] = {}
        self._init_lock()  # packing takes turns (TakesTurns)

    @property
    def size(self) -> int:
        """Face size S of level 0."""
        return self.faces.shape[1]

    @property
    def channels(self) -> int:
        """Channels C (1..4)."""
        return self.faces.shape[3]

    def chains(self, filter: str | None = None) -> list:
        """The six faces' MipChains (built lazily, per face)."""
        return [t.mipmaps(filter) for t in self.textures]

    @property
    def num_levels(self) -> int:
        """Levels in the full chain (q + 1)."""
        return self.chains()[0].num_levels

    def level(self, k: int) -> np.ndarray:
        """Level k of all six faces, (6, S_k, S_k, C) float32, building it if needed."""
        return np.stack([c.level(k) for c in self.chains()])

    def storage(self, num_levels: int, precision: str, device: object):
        """Levels 0..num_levels−1 packed for the cube kernels: entry 6k + f of the table is face f of level k."""
        chains = self.chains()
        num_levels = max(1, min(int(num_levels), self.num_levels))
        key = (precision, str(device))
        with self._lock:
            cached = self._storage.get(key)
            if cached is not None and cached.num_levels >= num_levels:
                return cached
            levels = [chains[f].level(k) for k in range(num_levels) for f in range(6)]
            storage = texel_storage(levels, num_levels, precision, device)
            self._storage[key] = storage
            return storage

    # --- equirectangular conversion ---------------------------------------------------------------------

    @classmethod
    def from_equirect(
        cls, image: object, size: int, *, sampler: object = None, supersample: int = 2, name: str = ""
    ) -> CubeMap:
        """Resample a lat-long image (H, W, C) (or a path to one, or a LatLongMap) onto a size x size cube.

        Each cube texel averages supersample² lookups (``sampler``: default trilinear, u repeat,
        v clamp) whose level of detail comes from the minor axis of the sub-texel footprint's ellipse in the
        panorama: the major axis grows as 1/sin θ toward the poles, and GL's isotropic ρ (the major
        axis) would blur the polar caps by several levels. Conventions in :mod:`sampling.environment.latlong`.
        """
        env = image if isinstance(image, LatLongMap) else LatLongMap(image)
        tex = env.texture
        n = size * supersample
        dirs, dx, dy = texel_footprints(n)
        _, (duv_x, duv_y) = direction_to_latlong(dirs, (dx, dy))
        scale = np.array([tex.width, tex.height], np.float64)
        jx, jy = duv_x * scale, duv_y * scale
        a, b, c = np.sum(jx * jx, -1), np.sum(jy * jy, -1), np.sum(jx * jy, -1)
        # minor semi-axis of the footprint ellipse: the smaller eigenvalue of JᵀJ
        minor2 = (a + b) / 2 - np.sqrt(((a - b) / 2) ** 2 + c * c)
        lod = 0.5 * np.log2(np.maximum(minor2, 1e-30))
        values = sample_latlong(env, sampler, dirs, lod=lod, precision="float64")
        faces = values.reshape(6, size, supersample, size, supersample, -1).mean(axis=(2, 4))
        return cls(faces.astype(np.float32), name=name or env.name)

    def to_equirect(self, width: int, height: int | None = None, *, sampler: object = None) -> np.ndarray:
        """The cube resampled to a lat-long image (height, width, C), default height = width/2 (trilinear)."""
        dirs, dx, dy = latlong_texel_footprints(width, height if height is not None else max(1, width // 2))
        return sample_cube(self, sampler, dirs, dx, dy)

    def __repr__(self) -> str:
        return f"CubeMap({self.size}x{self.size}x{self.channels}, name={self.name!r})"


def texel_footprints(size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Texel-centre directions of a size x size cube (6, S, S, 3) and their changes over one texel in i and j."""
    dirs = np.empty((6, size, size, 3))
    dx = np.empty_like(dirs)
    dy = np.empty_like(dirs)
    c = (np.arange(size) + 0.5) / size
    s, t = np.meshgrid(c, c)
    for f in range(6):
        dirs[f] = face_st_to_direction(f, s, t, normalize=False)
        a_s, a_t = face_st_axes(f)
        dx[f] = a_s / size
        dy[f] = a_t / size
    return dirs, dx, dy


def cube_from_function(radiance, size: int, supersample: int = 1, name: str = "") -> CubeMap:
    """A CubeMap whose texels average ``radiance(directions (..., 3)) -> (..., C)`` over supersample² points."""
    n = size * supersample
    c = (np.arange(n) + 0.5) / n
    s, t = np.meshgrid(c, c)
    faces = []
    for f in range(6):
        v = np.asarray(radiance(face_st_to_direction(f, s, t)), np.float64)
        faces.append(v.reshape(size, supersample, size, supersample, -1).mean(axis=(1, 3)))
    return CubeMap(np.stack(faces).astype(np.float32), name=name)
