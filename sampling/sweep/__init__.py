"""Sweeps of filter comparisons over scenes, textures and sizes on Dask distributed (``texsim sweep``)."""
