"""Render orchestration: ray casting, then one shader call per material on screen, then the background."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sampling.lookup.stochastic import stochastic_options
from sampling.sampler import Sampler
from sampling.scene.loader import load_scene
from sampling.scene.materials import ShadeRequest, ShadeResult
from sampling.scene.scene import Scene
from sampling.scene.shaders import BACKGROUND_SHADERS, MATERIAL_SHADERS
from sampling.scene.trace import RayBuffers, cast_rays


def sampler_overrides(filter: str | Mapping[str, Any] | None) -> dict[str, Any]:
    """``Sampler`` fields for a filter name, validated.

    Names: ``nearest``, ``bilinear`` (= ``linear``), ``trilinear`` (= ``linear_mipmap_linear``), the
    four GL ``*_mipmap_*`` names, ``aniso<N>`` (trilinear with ``max_anisotropy`` N; ``aniso<N>-vulkan``
    or ``aniso<N>-ellipse`` pick the sampler's ``anisotropy`` scheme, default gl); ``stochastic-<kind>``
    (``bilinear``, ``bspline``, ``gaussian``, ``ewa``; ``-lod`` appended: ``stochastic_lod``) the
    stochastic filters on trilinear's levels (EWA's with max anisotropy 16); any other name
    is taken as a ``min_filter`` (e.g. ``sat``); ``ewa`` and ``ewa<N>`` are EWA with ``max_anisotropy``
    16 or N; ``feline<N>`` and ``ewa-probes<N>`` the Gaussian-weighted probe schemes at N; ``cubic``
    and ``bspline`` the mipmapped cubic filters with the same mag filter (as in ``texsim compare``).
    The mag filter is otherwise ``nearest`` for filters whose texel filter is nearest, else
    ``linear``. A mapping is taken as ``Sampler`` fields as they are.

    Raises:
        ValueError: naming ``filter`` for a name or field the sampler rejects.
    """
    if filter is None:
        return {}
    if isinstance(filter, Mapping):
        fields = dict(filter)
    elif not isinstance(filter, str):
        raise TypeError(f"filter: expected a filter name, got {type(filter).__name__}")
    else:
        name = filter.strip().lower()
        aliases = {"bilinear": "linear", "trilinear": "linear_mipmap_linear"}
        name = aliases.get(name, name)
        fields: dict[str, Any] = {}
        if name.startswith("aniso"):
            degree, _, scheme = name[len("aniso") :].partition("-")
            fields = _anisotropic(filter, degree, "aniso<N>[-gl|-vulkan|-ellipse], N >= 1, e.g. aniso16")
            if scheme:
                fields["anisotropy"] = scheme
        elif name.startswith("stochastic-"):
            fields = stochastic_fields(filter, name[len("stochastic-") :])
        elif name.startswith(("feline", "ewa-probes")):
            prefix = "feline" if name.startswith("feline") else "ewa-probes"
            fields = _anisotropic(filter, name[len(prefix) :], f"{prefix}<N>, N >= 1, e.g. {prefix}16")
            fields["anisotropy"] = prefix.replace("-", "_")
        elif name in ("cubic", "bspline"):
            fields = {"min_filter": f"{name}_mipmap_linear", "mag_filter": name}
        elif name.startswith("ewa"):
            degree = name[len("ewa") :] or "16"  # EWA's eccentricity clamp; the report's ewa uses 16 too
            fields = _anisotropic(filter, degree, "ewa or ewa<N> (max anisotropy N >= 1), e.g. ewa16")
            fields["min_filter"] = "ewa"
        else:
            mag = "nearest" if name == "nearest" or name.startswith("nearest_") else "linear"
            fields = {"min_filter": name, "mag_filter": mag}
    try:
        Sampler(**fields)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"filter: {filter!r}: {exc}") from None
    return fields


def _anisotropic(filter: str, degree: str, expected: str) -> dict[str, Any]:
    """Trilinear ``Sampler`` fields with ``max_anisotropy`` ``degree`` (checked: an integer >= 1)."""
    if not degree.isdigit() or int(degree) < 1:
        raise ValueError(f"filter: {filter!r}: expected {expected}")
    return {"min_filter": "linear_mipmap_linear", "mag_filter": "linear", "max_anisotropy": float(degree)}


STOCHASTIC_KINDS = ("bilinear", "bspline", "gaussian", "ewa")


def stochastic_fields(filter: str, spec: str) -> dict[str, Any]:
    """``Sampler`` fields of ``stochastic-<kind>[-lod]``."""
    kind, _, lod = spec.partition("-")
    if kind not in STOCHASTIC_KINDS or lod not in ("", "lod"):
        raise ValueError(f"filter: {filter!r}: expected stochastic-<kind>[-lod], kind one of {STOCHASTIC_KINDS}")
    fields = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear", "stochastic": kind,
              "stochastic_lod": lod == "lod"}  # fmt: skip
    # EWA's eccentricity clamp; the other kinds read an isotropic footprint (a material's own
    # max_anisotropy would be refused with them, not ignored)
    fields["max_anisotropy"] = 16.0 if kind == "ewa" else 1.0
    return fields


@dataclass
class RenderResult:
    """A rendered image with every per-pixel buffer that produced it.

    Attributes:
        image: linear RGB, float32 (H, W, 3).
        rays: the ray-casting buffers (uv, duv_dx, duv_dy, hit ids, normals, reflected directions...).
        lod: λ of each pixel's texture lookup, float32 (H, W); NaN where no filtered lookup ran.
        texels: texels read per pixel, int32 (H, W); 0 where no lookup ran (flat shaders).
        probes: filter probes per pixel, int32 (H, W); 0 where no lookup ran.
        scene: the scene rendered (at the rendered resolution).
        shaded: material name (or "background") -> number of pixels it shaded.
        stats: material name -> the shader's own statistics (e.g. ``SampleStats``), where it gave one.
        timings: seconds per stage ("raycast", "shade:<material>", "background", "total").
        derivatives: the derivative mode used.
    """

    image: np.ndarray
    rays: RayBuffers
    lod: np.ndarray
    texels: np.ndarray
    probes: np.ndarray
    scene: Scene
    shaded: dict[str, int] = field(default_factory=dict)
    stats: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    derivatives: str = "exact"

    @property
    def uv(self) -> np.ndarray:
        """Texture coordinates (H, W, 2)."""
        return self.rays.uv

    @property
    def duv_dx(self) -> np.ndarray:
        """∂uv/∂x (H, W, 2)."""
        return self.rays.duv_dx

    @property
    def duv_dy(self) -> np.ndarray:
        """∂uv/∂y (H, W, 2)."""
        return self.rays.duv_dy

    @property
    def prim_id(self) -> np.ndarray:
        """Primitive index per pixel, -1 where the ray hit nothing (H, W)."""
        return self.rays.prim_id

    @property
    def material_id(self) -> np.ndarray:
        """Material index (into ``scene.material_names``) per pixel, -1 for the background (H, W)."""
        return self.rays.material_id


def _stochastic_args(overrides: dict[str, Any], seed, spp, noise) -> dict[str, Any]:
    """The checked stochastic keywords of a render (empty for a deterministic filter)."""
    opts = stochastic_options(Sampler(**overrides), seed, spp, noise) if overrides.get("stochastic") else None
    if opts is None:
        stochastic_options(Sampler(), seed, spp, noise)  # a deterministic render takes none of them
        return {}
    return {"seed": opts.seed, "spp": opts.spp, "noise": "white" if opts.mask is None else opts.mask}


def resolve_scene(scene: Scene | str | Path | Mapping[str, Any]) -> Scene:
    """A ``Scene`` as it is, or loaded from an embedded name, a file path or a dict."""
    return scene if isinstance(scene, Scene) else load_scene(scene)


def render(
    scene: Scene | str | Path | Mapping[str, Any],
    *,
    filter: str | Mapping[str, Any] | None = None,
    size: tuple[int, int] | None = None,
    derivatives: str = "exact",
    precision: str = "float32",
    device: str | None = "cpu",
    progress: bool = False,
    rays: RayBuffers | None = None,
    seamless: bool = True,
    seed: int | None = None,
    spp: int = 1,
    noise: str | np.ndarray = "white",
) -> RenderResult:
    """Render a scene: cast the primary rays, shade each material on screen, fill the background.

    Args:
        scene: a ``Scene``, an embedded scene name, a scene file path or a scene dict.
        filter: overrides the filter of every textured material (see :func:`sampler_overrides`).
        size: (width, height) instead of the camera's resolution (same vertical field of view).
        derivatives: "exact" (ray differentials), "coarse" or "fine" (GPU 2x2-quad differences),
            "cone" or "cone_aniso" (ray cones: isotropic, or the anisotropic ellipse).
        precision: "float32" or "float64" for the ray casting and the texture kernels.
        device: Warp device ("cpu" or "cuda:0").
        progress: show a progress bar (on stderr) when rendering takes over a second.
        rays: shade these ray buffers (e.g. from :func:`cast_rays_at` at sub-pixel positions, any
            shape) instead of casting one ray per pixel; the image then has their shape.
        seamless: seamless cube-map filtering for mirror and environment lookups (False: each face
            clamps at its edges, as pre-seamless hardware did).
        seed: a stochastic filter's seed (``sample()``'s; only with a stochastic ``filter``).
        spp: a stochastic filter's estimates per pixel, shaded one by one and averaged.
        noise: a stochastic filter's noise: ``"white"``, ``"blue"`` or a mask array.

    Returns:
        A :class:`RenderResult`. Only the materials some pixel shows are shaded, each over only its
        own pixels; pixels that hit nothing do no texture work.
    """
    from tqdm import tqdm

    t_start = time.perf_counter()
    scene = resolve_scene(scene)
    overrides = sampler_overrides(filter)
    stochastic = _stochastic_args(overrides, seed, spp, noise)
    if rays is not None:  # the rays fix the image's shape and their differentials: these would be ignored
        for name, value, default in (("size", size, None), ("derivatives", derivatives, "exact")):
            if value != default:
                raise ValueError(f"{name}: the given rays= decide it (cast them with it); got {name}={value!r}")
    if size is not None:
        if len(size) != 2 or not all(isinstance(s, (int, np.integer)) and s >= 1 for s in size):
            raise ValueError(f"size: expected (width, height) of positive integers, got {size!r}")
        scene = scene.with_resolution(int(size[0]), int(size[1]))
    names = scene.material_names
    timings: dict[str, float] = {}
    with tqdm(total=1, desc=f"render {scene.name}", unit="stage", delay=1.0, disable=not progress, leave=False) as bar:
        t0 = time.perf_counter()
        if rays is None:
            rays = cast_rays(scene, derivatives=derivatives, precision=precision, device=device)
        timings["raycast"] = time.perf_counter() - t0
        shape = rays.prim_id.shape
        flat_material = rays.material_id.reshape(-1)
        on_screen = [int(m) for m in np.unique(flat_material) if m >= 0]
        bar.total = 1 + len(on_screen) + 1
        bar.update(1)

        n = rays.prim_id.size
        image = np.zeros((n, 3), np.float32)
        lod = np.full(n, np.nan, np.float32)
        texels = np.zeros(n, np.int32)
        probes = np.zeros(n, np.int32)
        shaded: dict[str, int] = {}
        stats: dict[str, Any] = {}

        def run(shaders: Mapping[str, Any], material: Any, name: str, pixels: np.ndarray) -> None:
            t = time.perf_counter()
            bar.set_postfix_str(name, refresh=False)
            shader = shaders[material.kind]
            request = ShadeRequest(material, name, scene, pixels, rays, overrides, precision, device, seamless,
                                   stochastic)  # fmt: skip
            result: ShadeResult = shader(request)
            image[pixels] = np.asarray(result.color, np.float32).reshape(pixels.size, 3)
            for buffer, values in ((lod, result.lod), (texels, result.texels), (probes, result.probes)):
                if values is not None:
                    buffer[pixels] = np.asarray(values).reshape(-1)
            if result.stats is not None:
                stats[name] = result.stats
            shaded[name] = int(pixels.size)
            timings[f"shade:{name}"] = time.perf_counter() - t
            bar.update(1)

        for m in on_screen:
            name = names[m]
            run(MATERIAL_SHADERS, scene.materials[name], name, np.flatnonzero(flat_material == m))
        misses = np.flatnonzero(rays.prim_id.reshape(-1) < 0)
        if misses.size:
            run(BACKGROUND_SHADERS, scene.background, "background", misses)
        else:
            bar.update(1)
    timings["total"] = time.perf_counter() - t_start
    return RenderResult(
        image=image.reshape(*shape, 3),
        rays=rays,
        lod=lod.reshape(shape),
        texels=texels.reshape(shape),
        probes=probes.reshape(shape),
        scene=scene,
        shaded=shaded,
        stats=stats,
        timings=timings,
        derivatives=derivatives,
    )
