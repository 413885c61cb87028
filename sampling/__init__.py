"""texsim: a texture-sampling simulator.

GPU texture filtering (mipmaps, LOD selection, trilinear and anisotropic taps, cube maps,
irradiance maps) modelled exactly, per pixel, in NVIDIA Warp kernels.
"""

from sampling.footprint import Footprint, footprint
from sampling.mipmap import MipChain
from sampling.reference import Reference, TiltedPlane  # the function: sampling.reference.reference
from sampling.sample import SampleStats, sample
from sampling.sampler import Anisotropy, Filter, Sampler, Wrap
from sampling.texture import Texture

__version__ = "0.1.0"

__all__ = [
    "Anisotropy", "Filter", "Footprint", "MipChain", "Reference", "SampleStats", "Sampler", "Texture",
    "TiltedPlane", "Wrap", "footprint", "sample",
]  # fmt: skip
