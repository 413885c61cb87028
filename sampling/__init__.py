"""texsim: a texture-sampling simulator.

GPU texture filtering (mipmaps, LOD selection, trilinear and anisotropic taps, cube maps,
irradiance maps) modelled exactly, per pixel, in NVIDIA Warp kernels.
"""

__version__ = "0.1.0"
