"""The lookup pipeline behind ``sample()`` and ``sample_cube()``: inputs → plan → launch → stats.

- :mod:`~sampling.lookup.inputs`: the arguments checked once, as arrays of the kernel's precision.
- :mod:`~sampling.lookup.levels`: which mip levels a lookup reads (the only place that decides it).
- :mod:`~sampling.lookup.plan2d`, :mod:`~sampling.lookup.plancube`: which kernel, which levels,
  which outputs, for every filter and profile.
- :mod:`~sampling.lookup.plan`: the :class:`~sampling.lookup.plan.Plan` record and ``run``, which
  launches a plan (building levels a textureGrad lookup turns out to need) and assembles the
  colours and :class:`~sampling.lookup.outputs.SampleStats` (:mod:`~sampling.lookup.outputs`).
- :mod:`~sampling.lookup.stochastic`: the stochastic samplers' options and plans.
"""
