"""Warp kernels of texsim, importable as ``sampling.kernels``.

Small ``@wp.func`` building blocks composed into a few kernel factories that specialise a
kernel per sampler configuration, so each kernel holds only the code its filter runs.
"""
