"""Distant environments: cube maps, lat-long and sphere maps, the procedural sky, HDR files, irradiance.

Below the scene layer and above the lookups: these modules build and sample environment maps with
``sampling.sample_cube`` and ``sampling.sample``, and know nothing of scenes or reports.
"""
