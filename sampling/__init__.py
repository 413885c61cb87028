"""texsim: a texture-sampling simulator.

GPU texture filtering (mipmaps, LOD selection, trilinear and anisotropic taps, cube maps,
irradiance maps) modelled exactly, per pixel, in NVIDIA Warp kernels.
"""

from sampling.cost import CacheModel, CacheStats, TexelTrace, simulate_cache, texel_trace, texel_trace_cube
from sampling.environment.cubemap import CubeMap
from sampling.environment.irradiance import irradiance_map, sh9
from sampling.environment.latlong import LatLongMap, SphereMap, sample_latlong, sample_sphere, texel_solid_angles
from sampling.environment.lighting import EnvironmentLighting
from sampling.footprint import Footprint, footprint
from sampling.lookup.prepared import PreparedLookup, prepare, prepare_cube
from sampling.mipmap import MipChain
from sampling.profiles import PROFILES, Profile, profile
from sampling.reference import Reference, TiltedPlane  # the function: sampling.reference.reference
from sampling.sample import SampleStats, sample
from sampling.sample_cube import sample_cube
from sampling.sampler import Anisotropy, Filter, Sampler, Wrap
from sampling.texture import Texture

__version__ = "0.1.0"

# Scene names load on first use: sampling.scene imports Warp, `import sampling` stays light.
_SCENE_NAMES = ("Camera", "RenderResult", "Scene", "SceneError", "load_scene", "render")

__all__ = [
    "PROFILES", "Anisotropy", "CacheModel", "CacheStats", "CubeMap", "EnvironmentLighting", "Filter", "Footprint",
    "LatLongMap", "MipChain", "PreparedLookup", "Profile", "Reference", "SampleStats", "Sampler", "SphereMap",
    "TexelTrace", "Texture", "TiltedPlane", "Wrap", "footprint", "irradiance_map", "prepare", "prepare_cube",
    "profile", "sample", "sample_cube", "sample_latlong", "sample_sphere", "sh9", "simulate_cache",
    "texel_solid_angles", "texel_trace", "texel_trace_cube",
    *_SCENE_NAMES,
]  # fmt: skip


def __getattr__(name: str):
    if name in _SCENE_NAMES:
        from sampling import scene

        return getattr(scene, name)
    raise AttributeError(f"module 'sampling' has no attribute {name!r}")
