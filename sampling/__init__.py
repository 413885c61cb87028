"""texsim: a texture-sampling simulator.

GPU texture filtering (mipmaps, LOD selection, trilinear and anisotropic taps, cube maps,
irradiance maps) modelled exactly, per pixel, in NVIDIA Warp kernels.
"""

from sampling.mipmap import MipChain
from sampling.sample import SampleStats, sample
from sampling.sampler import Filter, Sampler, Wrap
from sampling.texture import Texture

__version__ = "0.1.0"

__all__ = ["Filter", "MipChain", "SampleStats", "Sampler", "Texture", "Wrap", "sample"]
