"""The scene renderer's mirror, diffuse and environment-background shaders.

``sampling.scene.shaders`` registers them for the ``mirror``, ``diffuse`` and ``environment`` kinds.
A scene without an environment gets the flat shaders of ``sampling.scene.materials``. Per pixel:

* mirror: the environment cube map at the world-space reflected direction R, LOD from the ray
  differentials ∂R/∂x, ∂R/∂y (``sample_cube``), times the mirror's tint;
* diffuse: E(N)·albedo/π from the irradiance map, built the first time a diffuse pixel is shaded;
* environment background: the cube map along the primary ray, LOD from its differentials.

With a stochastic filter the cube lookups are stochastic too and filter after shading: the shading
(tint x intensity) is linear in the lookup, so the mean of ``spp`` shaded one-texel estimates is the
shading of the lookup's ``spp`` mean, which is what is computed.

Everything is scaled by the environment's ``intensity``. One :class:`EnvironmentLighting` per
environment source is kept (the sky or an equirectangular file resampled to a cube), so the cube
and its irradiance map are built once per process. The ``--filter`` overrides apply to the cube
lookups too (anisotropic and EWA included), except SAT, which cube maps do not have: those lookups
use trilinear, with a warning.
"""

from __future__ import annotations

import dataclasses
import os
import warnings

import numpy as np

from sampling._channels import times_channels
from sampling.environment.cubemap import CubeMap
from sampling.environment.latlong import LatLongMap
from sampling.environment.lighting import EnvironmentLighting
from sampling.sample_cube import DEFAULT_CUBE_SAMPLER, sample_cube
from sampling.sampler import Filter, Sampler
from sampling.scene.materials import ShadeResult, shade_diffuse_flat, shade_environment_flat, shade_mirror_flat, to_rgb

_LIGHTING: dict[str, EnvironmentLighting] = {}
# Cube face size for an equirectangular file: a quarter of its width (one face spans 90°), bounded.
MAX_FILE_CUBE_SIZE = 512


def lighting_for(environment) -> EnvironmentLighting:
    """The (cached) EnvironmentLighting of a scene ``Environment`` (source "sky" or an image path)."""
    source = environment.source
    light = _LIGHTING.get(source)
    if light is None:
        if source == "sky":
            light = EnvironmentLighting()
        else:
            env = LatLongMap(source, name=os.path.basename(source))
            size = int(2 ** np.round(np.log2(max(4.0, env.texture.width / 4))))
            light = EnvironmentLighting(CubeMap.from_equirect(env, min(size, MAX_FILE_CUBE_SIZE)))
        _LIGHTING[source] = light
    return light


def cube_sampler(overrides: dict) -> Sampler:
    """The cube lookups' sampler: trilinear with the render's filter overrides (SAT → trilinear)."""
    sampler = dataclasses.replace(DEFAULT_CUBE_SAMPLER, **overrides) if overrides else DEFAULT_CUBE_SAMPLER
    if Filter.SAT in (sampler.min_filter, sampler.mag_filter):
        warnings.warn("cube maps have no SAT filter yet: mirror and background lookups use trilinear", stacklevel=3)
        sampler = dataclasses.replace(sampler, min_filter=Filter.LINEAR_MIPMAP_LINEAR, mag_filter=Filter.LINEAR)
    return sampler


def _lookup(request, direction: str, ddx: str, ddy: str, scale: np.ndarray):
    light = lighting_for(request.scene.environment)
    sampler = cube_sampler(request.sampler_overrides)
    color, st = sample_cube(
        light.environment,
        sampler,
        *request.lookup_args(direction, ddx, ddy, cube=True),
        stats=True,
        seamless=light.seamless and request.seamless,
        precision=request.precision,
        device=request.device,
        **request.stochastic_args(sampler),
    )
    rgb = to_rgb(np.asarray(color, np.float32))
    if np.any(scale != 1):  # an environment of intensity 1 seen untinted needs no product
        rgb = times_channels(rgb, scale).astype(np.float32, copy=False)
    return ShadeResult(rgb, lod=st.lod, texels=st.texels, probes=st.probes, stats=st)


def shade_mirror(request):
    """Mirror pixels: environment at R with ∂R/∂x, ∂R/∂y, times tint and intensity."""
    env = request.scene.environment
    if env is None:
        return shade_mirror_flat(request)
    scale = np.asarray(request.material.tint, np.float32) * np.float32(env.intensity)
    return _lookup(request, "reflected", "drefl_dx", "drefl_dy", scale)


def shade_diffuse(request):
    """Diffuse pixels: E(N)·albedo/π (the irradiance map is built on the first call)."""
    env = request.scene.environment
    if env is None:
        return shade_diffuse_flat(request)
    light = lighting_for(env)
    rgb = light.shade_diffuse(request.irradiance_directions("normal"), request.material.albedo)
    rgb = rgb * np.float32(env.intensity)
    return ShadeResult(rgb.astype(np.float32))


def shade_environment(request):
    """Background pixels: the environment along the primary ray, LOD from its differentials."""
    env = request.scene.environment
    if env is None:
        return shade_environment_flat(request)
    return _lookup(request, "direction", "ddir_dx", "ddir_dy", np.float32(env.intensity))
