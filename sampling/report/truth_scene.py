"""A scene packed for the fused truth kernel: camera, primitives, materials as kernel specs, level-0 maps.

Only the maps some material or the background can reach are built: no environment cube map for a
scene without mirrors and an environment background, no irradiance map without a diffuse surface.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sampling._buffers import to_warp
from sampling.kernels import truth as truth_kernels
from sampling.mipmap import pack_rgba


@dataclass
class FusedInputs:
    """The kernel for one scene and its leading arguments (up to ``bg_scale``, see ``truth_kernel``)."""

    kernel: Any
    inputs: list
    materials: tuple
    background: tuple
    mesh: Any = None


def fused_inputs(scene, device) -> FusedInputs | None:
    """Pack ``scene`` for ``sampling.kernels.truth``; None when a shader is not one the kernel models."""
    import warp as wp

    from sampling.scene.materials import (
        MIRROR_FALLBACK_GREY,
        ColorBackground,
        Diffuse,
        Mirror,
        Textured,
    )
    from sampling.scene.mesh import pack_geometry
    from sampling.scene.shaders import BACKGROUND_SHADERS, BUILTIN_SHADERS, MATERIAL_SHADERS

    used = {p.material for p in scene.primitives} | {n for m in scene.meshes for n in m.materials}
    # The kernel reproduces texsim's own shaders; a scene with another registered shader (a custom
    # material) is integrated through the renderer instead.
    if not all(MATERIAL_SHADERS.get(scene.materials[m].kind) in BUILTIN_SHADERS for m in used):
        return None
    if BACKGROUND_SHADERS.get(scene.background.kind) not in BUILTIN_SHADERS:
        return None
    env = scene.environment
    light = None
    if env is not None:
        from sampling.scene.environment_shading import lighting_for

        light = lighting_for(env)
    intensity = env.intensity if env is not None else 1.0

    specs, scales, borders, tex_rows, tex_parts = [], [], [], [], []
    offset = 0
    need_env = need_irr = False
    for name in scene.material_names:
        m = scene.materials[name]
        row, border, scale = (0, 0, 0), (0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
        if name not in used:
            spec = (truth_kernels.CONSTANT,)
            scale = (0.0, 0.0, 0.0)
        elif isinstance(m, Textured):
            flat, table = pack_rgba([np.asarray(m.texture.data, np.float64)], np.float64)
            tex_parts.append(flat)
            row = (offset, int(table[0, 1]), int(table[0, 2]))
            offset += flat.shape[0]
            spec = (truth_kernels.TEXTURE, m.sampler.wrap_u, m.sampler.wrap_v, m.texture.channels)
            border = tuple(m.sampler.border_color)
        elif isinstance(m, Mirror):
            if light is None:
                spec, scale = (truth_kernels.CONSTANT,), tuple(np.asarray(m.tint) * MIRROR_FALLBACK_GREY)
            else:
                spec, scale = (truth_kernels.CUBE, light.environment.channels), tuple(np.asarray(m.tint) * intensity)
                need_env = True
        elif isinstance(m, Diffuse):
            if light is None:
                spec, scale = (truth_kernels.CONSTANT,), tuple(m.albedo)
            else:
                # shade_diffuse replicates the first channel of a map with fewer than three
                channels = light.irradiance.channels
                spec = (truth_kernels.IRRADIANCE, channels if channels >= 3 else 1)
                scale = tuple(np.asarray(m.albedo) / np.pi * intensity)
                need_irr = True
        else:  # pragma: no cover - the material union is closed; custom kinds fail the shader check
            return None
        specs.append(spec)
        scales.append(scale)
        borders.append(border)
        tex_rows.append(row)

    if isinstance(scene.background, ColorBackground):
        background, bg_scale = (truth_kernels.CONSTANT,), tuple(scene.background.color)
    else:
        background, bg_scale = (truth_kernels.CUBE, light.environment.channels), (intensity,) * 3
        need_env = True

    dev = wp.get_device(device)
    dummy_texels = wp.zeros(1, dtype=wp.vec4d, device=dev)
    dummy_levels = wp.zeros(6, dtype=wp.vec3i, device=dev)
    env_storage = light.environment.storage(1, "float64", dev) if need_env else None
    irr_storage = light.irradiance.storage(1, "float64", dev) if need_irr else None
    seamless = light.seamless if light is not None else True

    cam = scene.camera
    width, height = cam.resolution
    rs, ds = cam.pixel_steps()
    camera = truth_kernels.TruthCamera()
    camera.eye = wp.vec3d(*cam.position)
    camera.forward = wp.vec3d(*cam.basis()[2])
    camera.rs = wp.vec3d(*rs)
    camera.ds = wp.vec3d(*ds)
    camera.half_w = width / 2.0
    camera.half_h = height / 2.0
    camera.width = int(width)

    geo = pack_geometry(scene, dev)
    tex = np.concatenate(tex_parts) if tex_parts else np.zeros((1, 4))
    inputs = [
        camera,
        to_warp(geo.kinds, wp.int32, dev),
        to_warp(np.ascontiguousarray(geo.params, np.float64), wp.float64, dev),
        to_warp(geo.prim_material, wp.int32, dev),
        geo.n_prims, wp.uint64(geo.mesh_id),
        to_warp(np.ascontiguousarray(tex, np.float64), wp.vec4d, dev),
        to_warp(np.asarray(tex_rows, np.int32).reshape(-1, 3), wp.vec3i, dev),
        env_storage.texels if env_storage is not None else dummy_texels,
        env_storage.levels if env_storage is not None else dummy_levels,
        irr_storage.texels if irr_storage is not None else dummy_texels,
        irr_storage.levels if irr_storage is not None else dummy_levels,
        to_warp(np.asarray(borders, np.float64).reshape(-1, 4), wp.vec4d, dev),
        to_warp(np.asarray(scales, np.float64).reshape(-1, 3), wp.vec3d, dev),
        wp.vec3d(*bg_scale),
    ]
    kernel = truth_kernels.truth_box_kernel(tuple(specs), background, bool(seamless), geo.triangles)
    # the BVH must outlive the launch: FusedInputs holds it
    return FusedInputs(kernel, inputs, tuple(specs), background, geo.mesh)
