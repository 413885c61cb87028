"""A scene's texture lookups, recorded once from a render and replayed with any filter.

A report's time axis should measure filtering, not ray casting or Python: the lookups a render
makes (per material, the arguments its shader passes to ``sampling.sample`` / ``sample_cube`` or
the irradiance map) are recorded once from the base render and replayed as one batch per
material through the very shader the renderer calls. Replaying the shader itself, rather than a
copy of what it does, keeps every detail the image has: the configuration's sampler fields over
the material's, ``cube_sampler`` for mirror and background lookups, per-quad LOD profiles, and
seamless or clamped cube maps.

The per-pixel buffers are gathered once at recording time, and the lookups' coordinates and
derivatives are checked and put on the device once (``sampling.prepare``), so a replay neither
gathers nor converts nor validates them; what remains besides the lookup kernels is the shaders'
colour conversion and a call's fixed cost (allocation, launches), which :func:`record_lookups` lets
a caller measure separately on a tiny batch (``limit``), and the floor
(:func:`sampling.lookup.floor.floor_lookups`) with a kernel that only reads the inputs.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sampling.lookup.prepared import prepare, prepare_cube
from sampling.scene.materials import ShadeRequest, ShadeResult
from sampling.scene.shaders import BACKGROUND_SHADERS, MATERIAL_SHADERS


@dataclass
class RecordedRequest(ShadeRequest):
    """A ``ShadeRequest`` whose buffers are gathered on first use and then kept.

    ``dataclasses.replace`` passes the same ``recorded`` dict on, so every configuration's
    request for one material shares the gathered buffers.
    """

    recorded: dict[str, np.ndarray] = field(default_factory=dict)
    prepared: dict[tuple, Any] = field(default_factory=dict)

    def buffer(self, name: str) -> np.ndarray:
        """The named ray buffer at this request's pixels, gathered (contiguously) once."""
        arr = self.recorded.get(name)
        if arr is None:
            arr = np.ascontiguousarray(super().buffer(name))
            self.recorded[name] = arr
        return arr

    def lookup_args(self, coords: str, dx: str, dy: str, cube: bool = False) -> tuple:
        """The lookup's coordinates and derivatives, prepared once (``sampling.prepare``).

        Every replay after the first launches on the same checked device arrays.
        """
        make = prepare_cube if cube else prepare
        prepared = self._kept((coords, dx, dy, self.precision, str(self.device)), lambda: make(
            *super(RecordedRequest, self).lookup_args(coords, dx, dy), precision=self.precision, device=self.device))
        return prepared, None, None

    def irradiance_directions(self, name: str):
        """The named directions prepared once for the irradiance map's lookup (``sampling.prepare_cube``)."""
        return self._kept((name, "irradiance"), lambda: prepare_cube(self.buffer(name)))

    def _kept(self, key: tuple, make: Callable[[], Any]) -> Any:
        prepared = self.prepared.get(key)
        if prepared is None:
            prepared = self.prepared[key] = make()
        return prepared


@dataclass
class LookupBatch:
    """One material's (or the background's) recorded lookups.

    Attributes:
        name: the material name, or ``"background"``.
        shader: the shader the renderer calls for it (``ShadeRequest`` -> ``ShadeResult``).
        request: the recorded request (no sampler overrides).
    """

    name: str
    shader: Callable[[ShadeRequest], ShadeResult]
    request: RecordedRequest

    @property
    def lookups(self) -> int:
        """Pixels in the batch: one lookup each."""
        return int(self.request.pixels.size)

    def replay(self, overrides: dict[str, Any], seamless: bool, stochastic: dict | None = None) -> ShadeResult:
        """Run the shader on the recorded lookups with ``overrides`` as the sampler fields.

        ``stochastic``: ``seed``, ``spp``, ``noise`` for a stochastic sampler (None: its defaults).
        """
        request = dataclasses.replace(self.request, sampler_overrides=overrides, seamless=seamless,
                                      stochastic=stochastic or {})  # fmt: skip
        return self.shader(request)


@dataclass
class Frame:
    """The image and per-pixel statistics that one replay of every batch produced (H, W)."""

    image: np.ndarray
    lod: np.ndarray
    texels: np.ndarray
    probes: np.ndarray


def replay_frame(batches: list[LookupBatch], overrides: dict[str, Any], seamless: bool,
                 stochastic: dict | None = None) -> Frame:  # fmt: skip
    """Replay every batch once and put the shaded pixels together into the frame a render would give.

    ``stochastic``: a stochastic sampler's ``seed``, ``spp`` and ``noise`` (None: seed 0, 1 spp, white).

    The batches must cover every pixel (as :func:`record_lookups` without ``limit`` records them).
    """
    shape = batches[0].request.rays.prim_id.shape
    n = int(np.prod(shape))
    image = np.zeros((n, 3), np.float32)
    lod = np.full(n, np.nan, np.float32)
    texels = np.zeros(n, np.int32)
    probes = np.zeros(n, np.int32)
    for batch in batches:
        result = batch.replay(overrides, seamless, stochastic)
        pixels = batch.request.pixels
        image[pixels] = np.asarray(result.color, np.float32).reshape(pixels.size, 3)
        for out, values in ((lod, result.lod), (texels, result.texels), (probes, result.probes)):
            if values is not None:
                out[pixels] = np.asarray(values).reshape(-1)
    return Frame(image.reshape(*shape, 3), lod.reshape(shape), texels.reshape(shape), probes.reshape(shape))


def record_lookups(base, *, device: str | None = "cpu", limit: int | None = None) -> list[LookupBatch]:
    """Every material's lookups from the render ``base`` (a ``RenderResult``), in render order.

    Args:
        base: the render whose ray buffers are replayed (its scene and precision too).
        device: the Warp device the lookups run on.
        limit: keep only the first ``limit`` pixels of each material (a tiny batch: a call's fixed
            cost with almost no lookups).

    Each batch is replayed once here with the material's own sampler, so that gathering the
    buffers and building anything lazily (mip levels, the cube map) is not part of any later replay.
    """
    rays = base.rays
    scene = base.scene
    flat_material = rays.material_id.reshape(-1)
    precision = "float64" if rays.uv.dtype == np.float64 else "float32"
    groups = [
        (scene.material_names[m], MATERIAL_SHADERS, scene.materials[scene.material_names[m]], flat_material == m)
        for m in (int(k) for k in np.unique(flat_material))
        if m >= 0
    ]
    groups.append(("background", BACKGROUND_SHADERS, scene.background, rays.prim_id.reshape(-1) < 0))
    batches = []
    for name, registry, material, selected in groups:
        pixels = np.flatnonzero(selected)[:limit]
        if pixels.size == 0:
            continue
        request = RecordedRequest(material, name, scene, pixels, rays, {}, precision, device)
        batch = LookupBatch(name, registry[material.kind], request)
        batch.replay({}, True)
        batches.append(batch)
    return batches


def with_materials(batches: list[LookupBatch], scene) -> list[LookupBatch]:
    """The same recorded lookups with the textured materials of ``scene``, e.g. ``scene.with_texel_format("bc1")``.

    The other batches and every ray buffer are shared. Each new batch is replayed once, as
    :func:`record_lookups` does, so building its levels is not part of a timed replay.
    """
    out = []
    for batch in batches:
        if getattr(batch.request.material, "kind", None) == "textured":
            request = dataclasses.replace(batch.request, material=scene.materials[batch.name], scene=scene)
            batch = LookupBatch(batch.name, batch.shader, request)
            batch.replay({}, True)
        out.append(batch)
    return out
