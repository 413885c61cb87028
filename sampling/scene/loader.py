"""Scene files: JSON (or TOML, where the standard library has ``tomllib``) to a validated ``Scene``.

Every error is a ``SceneError`` whose message starts with the file and the key path, e.g.
``my.json: primitives[1].radius: must be > 0, got 0.0``. The schema is in docs/scenes.md.
"""

from __future__ import annotations

import dataclasses
import json
import re
from collections.abc import Callable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from sampling import _memory
from sampling.environment.hdr_files import EXR_SUFFIXES, HDR_SUFFIXES, read_hdr
from sampling.procedural import PROCEDURALS, procedural
from sampling.sampler import Sampler
from sampling.scene.camera import Camera
from sampling.scene.materials import (
    ColorBackground,
    Diffuse,
    Environment,
    EnvironmentBackground,
    Mirror,
    Textured,
)
from sampling.scene.mesh import TriangleMesh
from sampling.scene.primitives import PRIMITIVE_TYPES, UVMapping
from sampling.scene.scene import Scene
from sampling.texture import Texture

EMBEDDED_SCENES = ("plane", "spheres", "default", "mesh")
"""Scenes shipped with texsim (package data ``sampling/scene/data/NAME.json``, ``mesh.gltf``)."""
MESH_SUFFIXES = (".gltf", ".glb", ".obj")
"""Mesh files ``load_scene`` reads as whole scenes (and JSON/TOML scenes place through ``meshes``)."""


class SceneError(ValueError):
    """A scene that can't be loaded; ``key`` is the offending key path, ``file`` the scene file."""

    def __init__(self, message: str, *, key: str = "", file: str = "") -> None:
        self.key, self.file = key, file
        where = ": ".join(p for p in (file, key) if p)
        super().__init__(f"{where}: {message}" if where else message)


_TOP_KEYS = {"name", "camera", "textures", "materials", "primitives", "environment", "background", "meshes"}
_MESH_KEYS = {"file", "translation", "rotation", "scale", "material"}
# A constructor message "field: what" (see sampling.scene._checks) names a sub-key.
_FIELD_PREFIX = re.compile(r"^([A-Za-z_][\w\[\]]*): (.*)$", re.DOTALL)
_MATERIAL_KEYS = {"textured": {"texture", "sampler"}, "mirror": {"tint"}, "diffuse": {"albedo"}}
_ENVIRONMENT_KEYS = {"source", "intensity", "fallback_color"}
_BACKGROUND_KEYS = {"color": {"color"}, "environment": set()}
_DEFAULT_PROCEDURAL_SIZE = (512, 512)
# The parsers recurse once per nesting level; Python's recursion limit ends them near this depth.
_MAX_DEPTH_HINT = "about 1000 levels"
SCENE_MAX = 1e18
"""Largest |number| of the scene's geometry and uv mappings: the float32 ray caster squares
lengths (1e18² = 1e36 < FLT_MAX = 3.4e38), and texture coordinates past it have no texel resolution."""


def _keys(cls: type) -> tuple[set[str], set[str]]:
    """A scene object's keys, from its dataclass: every constructor field, and those without a default."""
    fields = [f for f in dataclasses.fields(cls) if f.init]
    required = {f.name for f in fields if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    return {f.name for f in fields}, required


_CAMERA_KEYS, _CAMERA_REQUIRED = _keys(Camera)
_UV_KEYS = _keys(UVMapping)[0]
# A primitive's own keys; "material" and "uv" are every kind's.
_PRIMITIVE_KEYS = {kind: _keys(cls)[0] - {"material", "uv"} for kind, cls in PRIMITIVE_TYPES.items()}
_PRIMITIVE_REQUIRED = {kind: _keys(cls)[1] for kind, cls in PRIMITIVE_TYPES.items()}


class _Context:
    """Where we are in the file: turns a field error into a SceneError naming the full key."""

    def __init__(self, file: str, base_dir: Path) -> None:
        self.file, self.base_dir = file, base_dir

    def error(self, key: str, message: str) -> SceneError:
        return SceneError(message, key=key, file=self.file)

    def table(self, key: str, value: Any, allowed: set[str], required: set[str] = frozenset()) -> dict:
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a table/object, got {type(value).__name__}")
        for k in value:
            if k not in allowed:
                raise self.error(f"{key}.{k}" if key else k, f"unknown key; valid keys: {sorted(allowed)}")
        for k in sorted(required):
            if k not in value:
                raise self.error(f"{key}.{k}" if key else k, "missing required key")
        return dict(value)

    def kind_table(self, key: str, value: Any, kinds: Mapping[str, set], required: Mapping[str, set]) -> tuple:
        """A table with a ``kind`` of ``kinds`` and only that kind's keys: (kind, the other fields)."""
        self.table(key, value, {"kind"} | set().union(*kinds.values()))
        kind = value.get("kind")
        if not isinstance(kind, str) or kind not in kinds:
            raise self.error(f"{key}.kind", f"expected one of {sorted(kinds)}, got {kind!r}")
        fields = self.table(key, value, {"kind"} | kinds[kind], required.get(kind, set()))
        fields.pop("kind")
        return kind, fields

    def field_error(self, key: str, exc: Exception) -> SceneError:
        """The error of a constructor whose message starts with a field name, naming that field's key."""
        message = str(exc)
        field = _FIELD_PREFIX.match(message)
        if field:
            sub = field.group(1)
            return self.error(f"{key}.{sub}" if key else sub, field.group(2))
        return self.error(key, message)

    def build(self, key: str, factory: Callable[..., Any], **kwargs: Any) -> Any:
        """Call a constructor whose ValueError/TypeError messages start with the field name."""
        try:
            return factory(**kwargs)
        except (ValueError, TypeError) as exc:
            raise self.field_error(key, exc) from None


def load_scene(source: str | Path | Mapping[str, Any], *, base_dir: str | Path | None = None) -> Scene:
    """Load a scene: an embedded name, a .json/.toml, glTF 2.0 (.gltf, .glb) or Wavefront .obj file, or a dict.

    Embedded names: ``plane``, ``spheres``, ``default``, ``mesh``; meshes: docs/meshes.md.

    Relative texture and environment paths are resolved against the scene file's folder (or
    ``base_dir`` for a dict).

    Raises:
        SceneError: the file is missing or malformed, or a key is unknown, missing or invalid.
    """
    if isinstance(source, Mapping):
        return _parse(source, _Context("<scene>", Path(base_dir or ".")), default_name="scene")
    text_source = str(source)
    if text_source == "mesh":
        path = Path(str(resources.files("sampling.scene").joinpath("data", "mesh.gltf")))
        return _mesh_scene(path, _Context("mesh", path.parent), default_name="mesh")
    if text_source in EMBEDDED_SCENES:
        text = resources.files("sampling.scene").joinpath("data", f"{text_source}.json").read_text()
        data = _decode(text, ".json", text_source)
        return _parse(data, _Context(text_source, Path(base_dir or ".")), default_name=text_source)
    path = Path(source)
    if not path.is_file():
        hint = f" (embedded scenes: {', '.join(EMBEDDED_SCENES)})" if path.suffix == "" else ""
        raise SceneError(f"scene file not found{hint}", file=str(path))
    if path.suffix.lower() in MESH_SUFFIXES:
        return _mesh_scene(path, _Context(str(path), Path(base_dir) if base_dir else path.parent), path.stem)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"can't read: {exc}", file=str(path)) from None
    data = _decode(text, path.suffix.lower(), str(path))
    return _parse(data, _Context(str(path), Path(base_dir) if base_dir else path.parent), default_name=path.stem)


def _decode(text: str, suffix: str, file: str) -> Any:
    if suffix == ".toml":
        try:
            import tomllib
        except ModuleNotFoundError:  # Python 3.10
            raise SceneError("TOML scenes need Python >= 3.11 (tomllib); use JSON", file=file) from None
        fmt, parse, syntax_error = "TOML", tomllib.loads, tomllib.TOMLDecodeError
    elif suffix in (".json", ""):
        fmt, parse, syntax_error = "JSON", json.loads, json.JSONDecodeError
    else:
        raise SceneError(f"unknown scene format {suffix!r}; use .json or .toml", file=file)
    try:
        return parse(text)
    except syntax_error as exc:
        raise SceneError(f"invalid {fmt}: {exc}", file=file) from None
    except RecursionError:
        raise SceneError(f"invalid {fmt}: nested deeper than {_MAX_DEPTH_HINT}", file=file) from None
    except ValueError as exc:  # an integer literal longer than Python's 4300-digit limit
        raise SceneError(f"invalid {fmt}: {str(exc).split(';')[0]}", file=file) from None


def _parse(data: Any, ctx: _Context, default_name: str) -> Scene:
    required = {"camera", "primitives", "materials"} - ({"primitives"} if isinstance(data, Mapping) and "meshes" in
                                                        data else set())  # fmt: skip
    top = ctx.table("", data, _TOP_KEYS, required=required)
    camera_fields = ctx.table("camera", top["camera"], _CAMERA_KEYS, _CAMERA_REQUIRED)
    for name in ("position", "look_at", "up"):
        if name in camera_fields:
            _bounded(ctx, f"camera.{name}", camera_fields[name])
    camera = ctx.build("camera", Camera, **camera_fields)
    textures_spec = top.get("textures", {})
    ctx.table("textures", textures_spec, set(textures_spec) if isinstance(textures_spec, Mapping) else set())
    textures: dict[str, Any] = {}  # built once per name, only when a material uses it
    materials_spec = ctx.table(
        "materials", top["materials"], set(top["materials"]) if isinstance(top["materials"], Mapping) else set()
    )
    materials = {}
    for name, spec in materials_spec.items():
        materials[name] = _material(ctx, f"materials.{name}", spec, textures_spec, textures)
    meshes, caveats = _placed_meshes(ctx, top.get("meshes", []), materials)
    prims_spec = top.get("primitives", [])
    if not isinstance(prims_spec, list):
        raise ctx.error("primitives", f"expected a list, got {type(prims_spec).__name__}")
    primitives = [_primitive(ctx, f"primitives[{k}]", spec, materials) for k, spec in enumerate(prims_spec)]
    environment = None
    if "environment" in top:
        environment = _environment(ctx, top["environment"])
    background = ColorBackground()
    if "background" in top:
        kind, fields = ctx.kind_table("background", top["background"], _BACKGROUND_KEYS, {})
        if kind == "color":
            background = ctx.build("background", ColorBackground, **fields)
        else:
            if environment is None:
                raise ctx.error("background.kind", "'environment' needs an 'environment' section")
            background = EnvironmentBackground()
    name = top.get("name", default_name)
    if not isinstance(name, str):
        raise ctx.error("name", f"expected a string, got {type(name).__name__}")
    return ctx.build(
        "",
        Scene,
        camera=camera,
        primitives=primitives,
        materials=materials,
        environment=environment,
        background=background,
        name=name,
        meshes=meshes,
        caveats=caveats,
    )


def _read_mesh_file(ctx: _Context, key: str, path: Path, allowed_dir: Path | None = None) -> dict[str, Any]:
    """A mesh file's scene parts (``sampling.scene.gltf`` / ``obj``), its errors as SceneErrors naming the field."""
    from sampling.scene.gltf import GltfError, load_gltf
    from sampling.scene.obj import load_obj

    file = str(path)
    try:
        if path.suffix.lower() == ".obj":
            return load_obj(path)
        return load_gltf(path, allowed_dir=allowed_dir)
    except GltfError as exc:
        raise SceneError(str(exc), key=exc.key, file=file) from None
    except (OSError, ValueError) as exc:
        raise SceneError(str(exc), key=key, file=file) from None


def _mesh_scene(path: Path, ctx: _Context, default_name: str) -> Scene:
    """A whole scene from a glTF/GLB/OBJ file: its meshes, materials and first camera (or auto-framing)."""
    from sampling.scene.gltf import auto_camera

    parts = _read_mesh_file(ctx, "", path, ctx.base_dir)
    if parts.get("camera"):
        camera = ctx.build("cameras[0]", Camera, **parts["camera"])
    else:
        camera = ctx.build("", auto_camera, meshes=parts["meshes"])
    return ctx.build("", Scene, camera=camera, primitives=(), materials=parts["materials"], meshes=parts["meshes"],
                     name=default_name, caveats=parts.get("caveats", ()))  # fmt: skip


def _placed_meshes(ctx: _Context, spec: Any, materials: dict) -> tuple[tuple, tuple]:
    """The ``meshes`` list of a JSON/TOML scene: files placed by translation/rotation (quaternion x, y, z, w)/scale.

    ``material`` names a scene material that replaces every material of the file. The file's own
    materials join the scene's as ``<file stem>/<name>``.
    """
    import dataclasses as dc

    from sampling.scene.gltf import local_matrix

    if not isinstance(spec, list):
        raise ctx.error("meshes", f"expected a list, got {type(spec).__name__}")
    meshes, caveats = [], []
    for k, item in enumerate(spec):
        key = f"meshes[{k}]"
        fields = ctx.table(key, item, _MESH_KEYS, {"file"})
        if not isinstance(fields["file"], str):
            raise ctx.error(f"{key}.file", "expected a path string")
        for name in ("translation", "rotation", "scale"):
            if name in fields:
                _bounded(ctx, f"{key}.{name}", fields[name])
        path = (ctx.base_dir / fields["file"]).resolve()
        if not path.is_file():
            raise ctx.error(f"{key}.file", f"mesh file not found: {path}")
        parts = _read_mesh_file(ctx, f"{key}.file", path)
        node = dc.make_dataclass("Node", [("matrix", Any, None), ("translation", Any, None), ("rotation", Any, None),
                                          ("scale", Any, None)])  # fmt: skip
        from sampling.scene.gltf import GltfError

        try:
            m = local_matrix(node(None, fields.get("translation"), fields.get("rotation"), fields.get("scale")), key)
        except GltfError as exc:
            raise ctx.error(exc.key, str(exc)) from None
        override = fields.get("material")
        if override is not None and (not isinstance(override, str) or override not in materials):
            raise ctx.error(f"{key}.material", f"unknown material {override!r}; defined: {sorted(materials)}")
        for mesh in parts["meshes"]:
            names = mesh.materials
            if override is not None:
                names = (override,) * len(names)
            else:
                names = tuple(f"{path.stem}/{n}" for n in names)
                for n, own in zip(names, mesh.materials, strict=True):
                    materials[n] = parts["materials"][own]
            normals = None if mesh.normals is None else mesh.normals @ np.linalg.inv(m[:3, :3])
            if normals is not None:
                normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
            meshes.append(TriangleMesh(mesh.positions @ m[:3, :3].T + m[:3, 3], mesh.triangles, mesh.uv, normals,
                                       mesh.face_material, names, source=mesh.source))  # fmt: skip
        caveats.extend(parts.get("caveats", ()))
    return tuple(meshes), tuple(caveats)


def _material(ctx: _Context, key: str, spec: Any, textures_spec: Mapping, textures: dict) -> Any:
    kind, fields = ctx.kind_table(key, spec, _MATERIAL_KEYS, {"textured": {"texture"}})
    if kind == "mirror":
        return ctx.build(key, Mirror, **fields)
    if kind == "diffuse":
        return ctx.build(key, Diffuse, **fields)
    tex_name = fields["texture"]
    if not isinstance(tex_name, str) or tex_name not in textures_spec:
        raise ctx.error(f"{key}.texture", f"unknown texture {tex_name!r}; defined: {sorted(textures_spec)}")
    if tex_name not in textures:
        textures[tex_name] = _texture(ctx, f"textures.{tex_name}", textures_spec[tex_name])
    return Textured(textures[tex_name], _sampler(ctx, f"{key}.sampler", fields.get("sampler", {})))


def _sampler(ctx: _Context, key: str, spec: Any) -> Any:
    allowed = {f.name for f in dataclasses.fields(Sampler)}
    fields = ctx.table(key, spec, allowed)
    for name, value in fields.items():
        if isinstance(value, list):  # JSON has no tuples (border_color)
            fields[name] = tuple(value)
    return ctx.build(key, Sampler, **fields)


def _texture(ctx: _Context, key: str, spec: Any) -> Any:
    ctx.table(key, spec, {"path", "color_space", "procedural", "params", "size"})
    if ("path" in spec) == ("procedural" in spec):
        raise ctx.error(key, "give exactly one of 'path' or 'procedural'")
    if "path" in spec:
        fields = ctx.table(key, spec, {"path", "color_space"})
        if not isinstance(fields["path"], str):
            raise ctx.error(f"{key}.path", f"expected a string, got {type(fields['path']).__name__}")
        path = (ctx.base_dir / fields["path"]).resolve()
        if not path.is_file():
            raise ctx.error(f"{key}.path", f"texture file not found: {path}")
        kwargs = {"color_space": fields["color_space"]} if "color_space" in fields else {}
        try:
            _memory.check_image_file(path)
        except MemoryError as exc:
            raise ctx.error(f"{key}.path", str(exc)) from None
        try:
            return Texture.from_file(path, **kwargs)
        except (OSError, ValueError, TypeError) as exc:
            raise ctx.error(f"{key}.path", f"can't load texture {path}: {exc}") from None
    fields = ctx.table(key, spec, {"procedural", "params", "size"})
    name = fields["procedural"]
    if not isinstance(name, str) or name not in PROCEDURALS:
        raise ctx.error(f"{key}.procedural", f"unknown procedural texture {name!r}; valid: {sorted(PROCEDURALS)}")
    params = fields.get("params", {})
    if not isinstance(params, Mapping):
        raise ctx.error(f"{key}.params", f"expected a table/object, got {type(params).__name__}")
    size = fields.get("size", _DEFAULT_PROCEDURAL_SIZE)
    if isinstance(size, int) and not isinstance(size, bool):
        size = (size, size)
    if (
        not isinstance(size, (list, tuple))
        or len(size) != 2
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 1 for s in size)
    ):
        raise ctx.error(f"{key}.size", f"expected [width, height] of positive integers, got {size!r}")
    try:
        _memory.check(f"a {size[0]}x{size[1]} procedural texture", _memory.texture_bytes(*size, procedural=True))
    except MemoryError as exc:
        raise ctx.error(f"{key}.size", str(exc)) from None
    try:
        raster = procedural(name, **params).raster(size[0], size[1])
    except (TypeError, ValueError, OverflowError) as exc:  # OverflowError: an int past the float range
        raise ctx.field_error(f"{key}.params", exc) from None
    return ctx.build(key, Texture, data=raster, color_space="linear")


def _bounded(ctx: _Context, key: str, value: Any) -> None:
    """Every number in ``value`` (nested lists and tables too) within ±SCENE_MAX."""
    if isinstance(value, Mapping):
        for k, v in value.items():
            _bounded(ctx, f"{key}.{k}", v)
    elif isinstance(value, (list, tuple)):
        for k, v in enumerate(value):
            _bounded(ctx, f"{key}[{k}]", v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) > SCENE_MAX:
        shown = f"{value:g}" if isinstance(value, float) else f"an integer of {len(str(abs(value)))} digits"
        raise ctx.error(key, f"{shown} is beyond ±{SCENE_MAX:g}, the largest coordinate or length texsim "
                             "renders (its float32 ray caster squares lengths)")


def _primitive(ctx: _Context, key: str, spec: Any, materials: Mapping[str, Any]) -> Any:
    kinds = {kind: {"material", "uv"} | keys for kind, keys in _PRIMITIVE_KEYS.items()}
    kind, fields = ctx.kind_table(key, spec, kinds, _PRIMITIVE_REQUIRED)
    for name in _PRIMITIVE_KEYS[kind] | {"uv"}:
        if name in fields:
            _bounded(ctx, f"{key}.{name}", fields[name])
    if not isinstance(fields["material"], str) or fields["material"] not in materials:
        raise ctx.error(f"{key}.material", f"unknown material {fields['material']!r}; defined: {sorted(materials)}")
    if "uv" in fields:
        uv = ctx.table(f"{key}.uv", fields["uv"], _UV_KEYS)
        fields["uv"] = ctx.build(f"{key}.uv", UVMapping, **uv)
    return ctx.build(key, PRIMITIVE_TYPES[kind], **fields)


def _environment(ctx: _Context, spec: Any) -> Environment:
    fields = ctx.table("environment", spec, _ENVIRONMENT_KEYS, required={"source"})
    source = fields["source"]
    if isinstance(source, str) and source != "sky":
        path = (ctx.base_dir / source).resolve()
        if not path.is_file():
            raise ctx.error("environment.source", f"environment file not found: {path}")
        _check_environment_file(ctx, path)
        fields["source"] = str(path)
    return ctx.build("environment", Environment, **fields)


def _check_environment_file(ctx: _Context, path: Path) -> None:
    """Decode the environment image now, so that a corrupt file is reported here, naming the key.

    The renderer reads it only when a pixel first needs it: mid-render, after the other work.
    """
    try:
        if path.suffix.lower() in HDR_SUFFIXES + EXR_SUFFIXES:
            read_hdr(path)
        else:
            Texture.from_file(path)
    except (OSError, ValueError, TypeError) as exc:
        raise ctx.error("environment.source", f"can't read the environment image: {exc}") from None
