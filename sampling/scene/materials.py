"""Materials, backgrounds, and the shaders of the scene layer that turn ray buffers into colours.

A shader is a function ``shade(request: ShadeRequest) -> ShadeResult``; ``sampling.scene.shaders``
holds the registry (which shader each material and background kind gets). The renderer calls it
once per material on screen, with only that material's pixels, so a material that is not visible
costs nothing. The textured shader and the flat shaders live here; the environment's shaders
(mirror, diffuse, environment background) live in ``sampling.scene.environment_shading``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from sampling._channels import copy_channels
from sampling.sample import sample
from sampling.scene import _checks

if TYPE_CHECKING:
    from sampling.scene.scene import Scene
    from sampling.scene.trace import RayBuffers

MIRROR_FALLBACK_GREY = 0.8
"""In a scene without an environment, a mirror pixel is flat ``tint * MIRROR_FALLBACK_GREY``."""


@dataclass(frozen=True)
class Textured:
    """A surface coloured by a texture lookup: ``sample(texture, sampler, uv, duv_dx, duv_dy)``.

    Attributes:
        texture: a ``sampling.Texture``.
        sampler: a ``sampling.Sampler`` (``texsim render --filter`` overrides its filter fields).
    """

    texture: Any
    sampler: Any
    kind: str = field(default="textured", init=False)


@dataclass(frozen=True)
class Mirror:
    """A perfect mirror reflecting the environment along R = I - 2 (N.I) N (linear RGB ``tint``)."""

    tint: tuple[float, float, float] = (1.0, 1.0, 1.0)
    kind: str = field(default="mirror", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "tint", _checks.color("tint", self.tint))


@dataclass(frozen=True)
class Diffuse:
    """A Lambertian surface lit by the environment's irradiance: E(N) albedo / pi (fallback: albedo)."""

    albedo: tuple[float, float, float] = (0.8, 0.8, 0.8)
    kind: str = field(default="diffuse", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "albedo", _checks.color("albedo", self.albedo))


Material = Textured | Mirror | Diffuse


@dataclass(frozen=True)
class Environment:
    """The distant environment that mirrors reflect and diffuse surfaces are lit by.

    Attributes:
        source: ``"sky"`` (the procedural sky) or an image file path (HDR / EXR / equirectangular).
        intensity: a scale on the radiance.
        fallback_color: the flat linear RGB that ``shade_environment_flat`` shows for it (a cheap
            stand-in that a custom registry may use).
    """

    source: str = "sky"
    intensity: float = 1.0
    fallback_color: tuple[float, float, float] = (0.55, 0.7, 0.9)

    def __post_init__(self) -> None:
        if not isinstance(self.source, str) or not self.source:
            raise TypeError(f"source: expected 'sky' or a file path, got {self.source!r}")
        object.__setattr__(self, "intensity", _checks.radiance("intensity", self.intensity))
        object.__setattr__(self, "fallback_color", _checks.color("fallback_color", self.fallback_color))


@dataclass(frozen=True)
class ColorBackground:
    """Pixels that hit nothing show this flat linear RGB colour."""

    color: tuple[float, float, float] = (0.0, 0.0, 0.0)
    kind: str = field(default="color", init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "color", _checks.color("color", self.color))


@dataclass(frozen=True)
class EnvironmentBackground:
    """Pixels that hit nothing show the scene's environment along their ray direction."""

    kind: str = field(default="environment", init=False)


Background = ColorBackground | EnvironmentBackground


@dataclass
class ShadeRequest:
    """What a shader gets: one material (or the background) and the flat indices of its pixels.

    Attributes:
        material: the material (or background) object.
        name: its name in the scene (``"background"`` for the background).
        scene: the scene being rendered.
        pixels: flat pixel indices (row-major), int64 (n,).
        rays: the full ray buffers; ``request.buffer("uv")`` gives the rows of these pixels.
        sampler_overrides: ``Sampler`` field values that replace the material's (from ``--filter``).
        precision: "float32" or "float64".
        device: the Warp device of the render.
        seamless: seamless cube-map filtering for environment lookups (False clamps at face edges).
        stochastic: ``seed``, ``spp`` and ``noise`` of a render whose samplers are stochastic
            (``sample()``'s keywords; empty for a deterministic render).
    """

    material: Any
    name: str
    scene: Scene
    pixels: np.ndarray
    rays: RayBuffers
    sampler_overrides: dict[str, Any]
    precision: str = "float32"
    device: str | None = "cpu"
    seamless: bool = True
    stochastic: dict[str, Any] = field(default_factory=dict)

    def buffer(self, name: str) -> np.ndarray:
        """The named ray buffer (e.g. "uv", "duv_dx", "reflected") at this request's pixels."""
        arr = getattr(self.rays, name)
        lead = self.rays.prim_id.ndim  # (H, W) for a render, any shape for rays cast through points
        return arr.reshape(-1, *arr.shape[lead:])[self.pixels]

    def lookup_args(self, coords: str, dx: str, dy: str, cube: bool = False) -> tuple:
        """The coordinates and derivatives a lookup of these pixels passes: the named buffers.

        A request whose lookups repeat (the report's recorded replays) gives a prepared lookup
        instead (``sampling.prepare``), checked once; ``cube``: directions for ``sample_cube``.
        """
        return self.buffer(coords), self.buffer(dx), self.buffer(dy)

    def irradiance_directions(self, name: str) -> Any:
        """The named direction buffer, as the irradiance map's lookup (float32, the CPU) takes it.

        A request whose lookups repeat gives it prepared (``sampling.prepare_cube``), checked once.
        """
        return self.buffer(name)

    def stochastic_args(self, sampler: Any) -> dict[str, Any]:
        """``sample()``'s stochastic keywords for ``sampler``: none for a deterministic one.

        Each lookup is keyed by its pixel (x, y), so a pixel draws the same random numbers whichever
        material's call shades it, and blue noise keeps its layout on the screen.
        """
        if getattr(sampler, "stochastic", None) is None:
            return {}
        args = dict(self.stochastic)
        if self.rays.prim_id.ndim == 2:
            y, x = np.divmod(self.pixels, self.rays.prim_id.shape[1])
            args["pixel"] = np.stack([x, y], -1)
        return args


@dataclass
class ShadeResult:
    """A shader's output for its pixels.

    Attributes:
        color: linear RGB, float32 (n, 3).
        lod: λ of each lookup (n,), or None when no filtered lookup was made.
        texels: texels read per pixel (n,), or None.
        probes: probes per pixel (n,), or None.
        stats: the sampler's own statistics object, if any (e.g. ``SampleStats``).
    """

    color: np.ndarray
    lod: np.ndarray | None = None
    texels: np.ndarray | None = None
    probes: np.ndarray | None = None
    stats: Any = None


Shader = Callable[[ShadeRequest], ShadeResult]


def _flat(request: ShadeRequest, rgb: tuple[float, float, float] | np.ndarray) -> ShadeResult:
    return ShadeResult(np.broadcast_to(np.asarray(rgb, np.float32), (request.pixels.size, 3)).copy())


def shade_textured(request: ShadeRequest) -> ShadeResult:
    """Textured pixels: ``sample()`` of the material's texture at the pixels' uv and derivatives.

    A stochastic sampler filters after shading: the shaded colour is the lookup itself, so the mean
    of ``spp`` shaded one-texel estimates is the lookup's own ``spp`` mean.
    """
    material: Textured = request.material
    sampler = dataclasses.replace(material.sampler, **request.sampler_overrides)
    lookup = request.lookup_args("uv", "duv_dx", "duv_dy")
    profile = getattr(sampler, "profile", None)
    if profile is not None and profile.per_quad_lod and request.rays.prim_id.ndim == 2:
        lookup = (request.buffer("uv"), *quad_derivatives(request))
        sampler = dataclasses.replace(sampler, profile=profile.replace(per_quad_lod=False, name=profile.name))
    color, stats = sample(
        material.texture,
        sampler,
        *lookup,
        stats=True,
        precision=request.precision,
        device=request.device,
        **request.stochastic_args(sampler),
    )
    rgb = to_rgb(np.asarray(color, np.float32))
    return ShadeResult(rgb, lod=stats.lod, texels=stats.texels, probes=stats.probes, stats=stats)


def quad_derivatives(request: ShadeRequest) -> tuple[np.ndarray, np.ndarray]:
    """Each pixel's uv derivatives taken from its 2x2 quad's top-left pixel (a per-quad LOD).

    Where the top-left pixel shows another primitive, the pixel keeps its own derivatives (a GPU
    would extrapolate the pixel's own triangle there: the same value on a plane).
    """
    rays = request.rays
    h, w = rays.prim_id.shape
    y, x = np.divmod(request.pixels, w)
    origin = (y - y % 2) * w + (x - x % 2)
    prim = rays.prim_id.reshape(-1)
    origin = np.where(prim[origin] == prim[request.pixels], origin, request.pixels)
    return rays.duv_dx.reshape(-1, 2)[origin], rays.duv_dy.reshape(-1, 2)[origin]


def to_rgb(color: np.ndarray) -> np.ndarray:
    """(n, C) -> (n, 3): grey is replicated, two channels get blue 0, alpha is dropped.

    Three or more channels give a view of the first three (the callers copy them into the image),
    so a timed replay pays no copy that a GPU's shader would not make.
    """
    c = color.shape[-1]
    if c == 1:
        return copy_channels(np.broadcast_to(color, color.shape[:-1] + (3,)))
    if c == 2:
        return np.concatenate([color, np.zeros_like(color[..., :1])], axis=-1)
    return color[..., :3]


def shade_mirror_flat(request: ShadeRequest) -> ShadeResult:
    """Mirror pixels of a scene without an environment: flat ``tint * MIRROR_FALLBACK_GREY``."""
    return _flat(request, np.asarray(request.material.tint) * MIRROR_FALLBACK_GREY)


def shade_diffuse_flat(request: ShadeRequest) -> ShadeResult:
    """Diffuse pixels of a scene without an environment: flat ``albedo``."""
    return _flat(request, request.material.albedo)


def shade_color_background(request: ShadeRequest) -> ShadeResult:
    """Background pixels of a colour background."""
    return _flat(request, request.material.color)


def shade_environment_flat(request: ShadeRequest) -> ShadeResult:
    """Background pixels of an environment shown flat: ``fallback_color * intensity``."""
    env = request.scene.environment
    return _flat(request, np.asarray(env.fallback_color) * env.intensity)
