"""texsim: a texture-sampling simulator.

GPU texture filtering (mipmaps, LOD selection, trilinear and anisotropic taps, cube maps,
irradiance maps) modelled exactly, per pixel, in NVIDIA Warp kernels.
"""

from sampling.mipmap import MipChain
from sampling.profiles import PROFILES, Profile, profile
from sampling.sample import SampleStats, sample
from sampling.sampler import Filter, Sampler, Wrap
from sampling.texture import Texture

__version__ = "0.1.0"

__all__ = [
    "PROFILES", "Filter", "MipChain", "Profile", "SampleStats", "Sampler", "Texture", "Wrap", "profile", "sample",
]
