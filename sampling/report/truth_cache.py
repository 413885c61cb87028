"""The on-disk cache of scene truths, keyed by everything that determines them.

The key is a SHA-256 over: the scene (camera, primitives, every material with its sampler and the
contents of its texture, the environment with the contents of its file, the background), the
image size (the camera's resolution), the sampling settings, and the truth code's version (the
source text of the modules that compute it), so a change to any of them is a miss, never a stale
hit. Files live in ``$TEXSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/texsim``, else ``~/.cache/texsim``,
under ``truth/<key>.npz``, written atomically. An unreadable or corrupt entry is a miss.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from sampling import Texture
from sampling._files import atomic_write
from sampling.reference import Reference
from sampling.scene.mesh import TriangleMesh

CACHE_FORMAT = 1
# Modules whose code decides the truth's value: a change to any of them changes the key.
_CODE = (
    "sampling.kernels.truth", "sampling.kernels.raycast", "sampling.kernels.surfaces", "sampling.kernels.texel",
    "sampling.kernels.cube", "sampling.kernels.cube_sample", "sampling.report.truth", "sampling.report.truth_scene",
    "sampling.environment.sky", "sampling.environment.irradiance", "sampling.environment.cubemap",
    "sampling.environment.latlong", "sampling.mipmap",
)  # fmt: skip


def cache_dir() -> Path:
    """The folder of texsim's caches."""
    env = os.environ.get("TEXSIM_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "texsim"


def _code_version() -> str:
    import importlib

    h = hashlib.sha256(str(CACHE_FORMAT).encode())
    for name in _CODE:
        module = importlib.import_module(name)
        h.update(Path(module.__file__).read_bytes())
    return h.hexdigest()


def _digest(arr: np.ndarray) -> str:
    a = np.ascontiguousarray(arr)
    return hashlib.sha256(f"{a.dtype}{a.shape}".encode() + a.tobytes()).hexdigest()


def _file_digest(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _describe(value: Any) -> Any:
    """A JSON-able description of a scene part: textures by content, enums by name, floats exact (repr)."""
    if isinstance(value, Texture):
        return {"texture": _digest(value.data)}
    if isinstance(value, TriangleMesh):  # its digest covers the triangles, uvs, normals and materials
        return {"mesh": value.digest}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {"type": type(value).__name__}
        out.update({f.name: _describe(getattr(value, f.name)) for f in dataclasses.fields(value)})
        return out
    if isinstance(value, dict):
        return {str(k): _describe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_describe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _digest(value)
    if isinstance(value, float | np.floating):
        return repr(float(value))
    if isinstance(value, bool | int | str) or value is None:
        return value
    return repr(value)


def truth_key(scene, settings: dict[str, Any]) -> str:
    """The cache key of ``scene``'s truth at its camera's resolution with ``settings``."""
    desc = {"code": _code_version(), "settings": _describe(settings), "scene": _describe(scene)}
    env = scene.environment
    if env is not None and env.source != "sky" and os.path.isfile(env.source):
        desc["environment_file"] = _file_digest(env.source)
    return hashlib.sha256(json.dumps(desc, sort_keys=True).encode()).hexdigest()


def is_cached(scene, settings: dict[str, Any]) -> bool:
    """Whether a truth of ``scene`` with ``settings`` is in the cache (it may still be unreadable)."""
    return _path(truth_key(scene, settings)).is_file()


def _path(key: str) -> Path:
    return cache_dir() / "truth" / f"{key}.npz"


_REF_FIELDS = ("image", "stderr", "samples", "converged")
_META_FIELDS = ("capped", "samples_per_pixel", "samples", "samples_cap", "seconds", "stderr_target", "early_share",
                "one_pass")  # fmt: skip


def store(key: str, truths) -> None:
    """Write a (box, gaussian) pair of ``SceneTruth`` under ``key`` (failures to write are ignored)."""
    arrays: dict[str, np.ndarray] = {"samples_map": np.asarray(truths[0].samples_map)}
    meta = {}
    for t in truths:
        for f in _REF_FIELDS:
            arrays[f"{t.pixel_filter}_{f}"] = getattr(t.reference, f)
        meta[t.pixel_filter] = {f: getattr(t, f) for f in _META_FIELDS}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), np.uint8)
    path = _path(key)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda tmp: np.savez(tmp, **arrays), suffix=".npz")
    except OSError:
        pass  # a read-only or full cache folder costs a recomputation next time, nothing else


def load(key: str, truth_type: type):
    """The cached (box, gaussian) pair of ``truth_type`` (the report's ``SceneTruth``) for ``key``, or None."""
    path = _path(key)
    if not path.is_file():
        return None
    try:
        with np.load(path) as data:
            meta = json.loads(bytes(data["meta"]).decode())
            spp = data["samples_map"]
            out = []
            for pixel_filter in ("box", "gaussian"):
                ref = Reference(*(data[f"{pixel_filter}_{f}"] for f in _REF_FIELDS))
                out.append(truth_type(ref, pixel_filter, samples_map=spp, cached=True, **meta[pixel_filter]))
    except (OSError, KeyError, ValueError, TypeError, zipfile.BadZipFile, json.JSONDecodeError):
        return None
    return out[0], out[1]
