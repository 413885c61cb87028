"""The shader registry: which shader each material kind and background kind gets.

Every built-in kind is registered here, explicitly: ``textured`` (a texture lookup), ``mirror``
(the environment cube map at the reflected direction), ``diffuse`` (the irradiance map at the
normal), and the ``color`` and ``environment`` backgrounds. A scene without an environment gets
flat colours from the same mirror, diffuse and environment shaders. ``register_material_shader``
and ``register_background_shader`` replace one kind's shader (or add a kind).
"""

from __future__ import annotations

from sampling.scene.environment_shading import shade_diffuse, shade_environment, shade_mirror
from sampling.scene.materials import Shader, shade_color_background, shade_textured

MATERIAL_SHADERS: dict[str, Shader] = {"textured": shade_textured, "mirror": shade_mirror, "diffuse": shade_diffuse}
BACKGROUND_SHADERS: dict[str, Shader] = {"color": shade_color_background, "environment": shade_environment}

BUILTIN_SHADERS = frozenset((*MATERIAL_SHADERS.values(), *BACKGROUND_SHADERS.values()))
"""The shaders texsim ships (the fused ground truth models exactly these)."""


def register_material_shader(kind: str, shader: Shader) -> None:
    """Make ``shader`` shade every material of ``kind`` ("textured", "mirror", "diffuse", ...)."""
    MATERIAL_SHADERS[kind] = shader


def register_background_shader(kind: str, shader: Shader) -> None:
    """Make ``shader`` shade the background of ``kind`` ("color", "environment")."""
    BACKGROUND_SHADERS[kind] = shader
