"""Primary-ray casting: packs a scene for ``sampling.kernels.raycast`` and returns its buffers."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import warp as wp

from sampling._buffers import from_warp, output_array, to_warp
from sampling._launch import parallel_launch
from sampling._validate import coordinate_array
from sampling._warp import init_warp
from sampling.kernels import raycast
from sampling.kernels.types import Precision
from sampling.scene.mesh import pack_geometry
from sampling.scene.scene import Scene


@dataclass
class RayBuffers:
    """Per-pixel results of the ray-casting pass, arrays of shape (H, W, ...) (or the points' shape).

    Derivatives are per pixel along x (right) and y (image rows, downward). Pixels that hit nothing
    have ``prim_id`` = ``material_id`` = -1, ``t`` = inf and zeros in every surface buffer; their
    ``direction`` and its derivatives are set (environment lookups use them).

    Attributes:
        prim_id: index into ``scene.primitives``, or ``len(scene.primitives)`` plus the index of a mesh
            triangle among all of ``scene.meshes``' triangles (int32).
        material_id: index into ``scene.material_names`` (int32).
        t: distance along the unit ray to the hit.
        position: hit point P (world).
        normal: unit surface normal at P, turned to face the ray.
        uv, duv_dx, duv_dy: texture coordinates and their screen derivatives.
        direction, ddir_dx, ddir_dy: unit primary ray direction I and its derivatives.
        reflected, drefl_dx, drefl_dy: mirror direction R = I - 2 (N.I) N and its derivatives.
        cone_width: the ray cone's width (full diameter, world units) at the hit, w = α0 t; 0
            where the ray hit nothing.
        cone_spread: the spread angle (whole cone angle, radians) of the cone leaving the hit
            along R, α0 + 2β with the surface spread β = k w/|N·I| (k the curvature: 0 on planar
            kinds, 1/r on spheres seen from outside, -1/r from inside); α0 where nothing was hit.

    Every derivative mode fills the cone buffers; with ``derivatives="cone"`` or ``"cone_aniso"``
    the uv, direction and reflection derivatives are the cone's too (docs/scenes.md).
    """

    prim_id: np.ndarray
    material_id: np.ndarray
    t: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    uv: np.ndarray
    duv_dx: np.ndarray
    duv_dy: np.ndarray
    direction: np.ndarray
    ddir_dx: np.ndarray
    ddir_dy: np.ndarray
    reflected: np.ndarray
    drefl_dx: np.ndarray
    drefl_dy: np.ndarray
    cone_width: np.ndarray
    cone_spread: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        """Boolean (H, W): the pixel's ray hit a primitive."""
        return self.prim_id >= 0


_WIDTHS = {"prim_id": 0, "material_id": 0, "t": 0, "uv": 2, "duv_dx": 2, "duv_dy": 2, "cone_width": 0, "cone_spread": 0}


def cast_rays(
    scene: Scene, *, derivatives: str = "exact", precision: str = "float32", device: str | None = None
) -> RayBuffers:
    """Cast one primary ray per pixel of ``scene.camera`` and return the hit and differential buffers.

    Args:
        scene: the scene (its camera's resolution is the image size).
        derivatives: "exact" (ray differentials), "coarse" or "fine" (2x2-quad differences),
            "cone" (isotropic ray cone) or "cone_aniso" (the cone's anisotropic ellipse).
        precision: "float32" or "float64" kernel arithmetic.
        device: a Warp device ("cpu", "cuda:0"); None for Warp's default.
    """
    width, height = scene.camera.resolution
    return _trace(scene, None, (height, width), derivatives, precision, device)


def cast_rays_at(
    scene: Scene, points: np.ndarray, *, precision: str = "float64", device: str | None = None
) -> RayBuffers:
    """Cast rays through arbitrary image positions: the exact pixel -> surface mapping.

    For a supersampled ground truth: stratified sub-pixel samples need the mapping itself, not its
    linearisation.

    Args:
        scene: the scene (its camera's resolution fixes the pixel grid).
        points: float array (..., 2) of image positions (x right, y down, in pixels; pixel (i, j)
            spans [i, i+1) x [j, j+1), its centre at (i + 1/2, j + 1/2)). Must be finite.
        precision: "float64" (default) or "float32".
        device: a Warp device.

    Returns:
        ``RayBuffers`` of shape ``points.shape[:-1]`` (exact ray differentials per one-pixel step).
    """
    pts = coordinate_array(points, "points", last_dim=2, dtype=Precision.parse(precision, "precision").numpy)
    return _trace(scene, pts, pts.shape[:-1], "exact", precision, device)


def _trace(
    scene: Scene, points: np.ndarray | None, shape: tuple, derivatives: str, precision: str, device: str | None
) -> RayBuffers:
    if derivatives not in raycast.DERIVATIVE_MODES:
        raise ValueError(f"derivatives: {derivatives!r} is not one of {raycast.DERIVATIVE_MODES}")
    prec = Precision.parse(precision, "precision")
    init_warp()
    device = wp.get_device(device)
    dtype, scalar = prec.numpy, prec.warp
    cam = scene.camera
    width, height = cam.resolution
    n = int(np.prod(shape))
    rs, ds = cam.pixel_steps()
    _, _, forward = cam.basis()
    geo = pack_geometry(scene, device)
    vec2 = wp.types.vector(2, scalar)
    pts = np.zeros((1, 2), dtype) if points is None else np.ascontiguousarray(points.reshape(-1, 2), dtype=dtype)

    kernel = raycast.raycast_kernel(derivatives, precision, geo.triangles)
    vec3 = wp.types.vector(3, scalar)
    host: dict[str, np.ndarray] = {}
    outputs = []
    for f in fields(RayBuffers):
        k = _WIDTHS.get(f.name, 3)
        is_int = f.name in ("prim_id", "material_id")
        host[f.name] = output_array((n, k) if k else (n,), np.int32 if is_int else dtype)
        outputs.append(
            to_warp(host[f.name], wp.int32 if is_int else (wp.types.vector(k, scalar) if k else scalar), device)
        )
    inputs = [
        vec3(*cam.position), vec3(*forward), vec3(*rs), vec3(*ds),
        scalar(width / 2.0), scalar(height / 2.0), width, n,
        to_warp(geo.kinds, wp.int32, device),
        to_warp(np.ascontiguousarray(geo.params, dtype=dtype), scalar, device),
        to_warp(geo.prim_material, wp.int32, device),
        geo.n_prims, wp.uint64(geo.mesh_id),
        to_warp(pts, vec2, device), int(points is not None),
        *outputs,
    ]  # fmt: skip
    parallel_launch(kernel, n, inputs, device)
    for warr, a in zip(outputs, host.values(), strict=True):
        from_warp(warr, a)
    return RayBuffers(**{name: a.reshape(*shape, *a.shape[1:]) for name, a in host.items()})
