"""The Scene: a camera, primitives, named materials, an environment and a background."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from sampling.scene.camera import Camera
from sampling.scene.materials import Background, ColorBackground, Environment, EnvironmentBackground, Material, Textured
from sampling.scene.primitives import Primitive


@dataclass(frozen=True)
class Scene:
    """Everything one render needs.

    Attributes:
        camera: the pinhole camera (its resolution is the default render size).
        primitives: the surfaces; a primitive's id in the render buffers is its index here.
        materials: name -> material; every primitive's ``material`` names one.
        environment: what mirrors reflect and diffuse surfaces are lit by (None: no environment).
        background: what pixels that hit nothing show.
        name: a label for reports (the embedded scene's name or the file's stem).
        meshes: triangle meshes (``sampling.scene.mesh.TriangleMesh``); in the render buffers a
            triangle's ``prim_id`` is ``len(primitives)`` plus its index among all the meshes'
            triangles, in order.
        caveats: what the scene's files hold that texsim does not model (e.g. a glTF material's
            normal map), one line each, for the report.
    """

    camera: Camera
    primitives: tuple[Primitive, ...]
    materials: dict[str, Material]
    environment: Environment | None = None
    background: Background = field(default_factory=ColorBackground)
    name: str = "scene"
    meshes: tuple = ()
    caveats: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "primitives", tuple(self.primitives))
        object.__setattr__(self, "meshes", tuple(self.meshes))
        object.__setattr__(self, "caveats", tuple(self.caveats))
        for k, prim in enumerate(self.primitives):
            if prim.material not in self.materials:
                raise ValueError(
                    f"primitives[{k}].material: unknown material {prim.material!r}; defined: {sorted(self.materials)}"
                )
        for k, mesh in enumerate(self.meshes):
            for name in mesh.materials:
                if name not in self.materials:
                    raise ValueError(f"meshes[{k}]: unknown material {name!r}; defined: {sorted(self.materials)}")

    @property
    def n_triangles(self) -> int:
        """Triangles in all the scene's meshes."""
        return sum(m.n_triangles for m in self.meshes)

    def mesh_bytes(self) -> int:
        """The up-front memory estimate of the meshes in a render (kernel rows, BVH; 0 without meshes)."""
        from sampling.scene.mesh import mesh_bytes

        return sum(mesh_bytes(m.n_triangles, len(m.positions)) for m in self.meshes)
        if isinstance(self.background, EnvironmentBackground) and self.environment is None:
            raise ValueError("background.kind: 'environment' needs an 'environment' section")

    @property
    def material_names(self) -> list[str]:
        """Material names in material-id order (the ids in the render buffers)."""
        return list(self.materials)

    def with_texture(self, texture) -> Scene:
        """The same scene with ``texture`` on every textured material (samplers unchanged)."""
        return self._with_textures(lambda _: texture)

    def with_texel_format(self, texel_format: str) -> Scene:
        """The same scene with every textured material's texture stored as ``texel_format`` (e.g. ``"bc1"``)."""
        return self._with_textures(lambda texture: texture.with_texel_format(texel_format))

    def _with_textures(self, new_texture) -> Scene:
        """The same scene with ``new_texture(texture)`` in place of every textured material's texture."""
        mats = {k: dataclasses.replace(m, texture=new_texture(m.texture)) if isinstance(m, Textured) else m
                for k, m in self.materials.items()}  # fmt: skip
        return dataclasses.replace(self, materials=mats)

    def with_resolution(self, width: int, height: int) -> Scene:
        """The same scene rendered at ``width`` x ``height``."""
        return dataclasses.replace(self, camera=self.camera.with_resolution(width, height))
