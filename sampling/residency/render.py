"""render(): a 2D lookup within a texture-memory budget, clamped per sample to the finest resident level.

The unconstrained lookup's trace gives the tiles the frame reads; :mod:`~sampling.residency.budget`
chooses what is resident. Each sample then takes the finest integer clamp ``c`` at which every
texel it reads is resident, as a shader does with ARB_sparse_texture_clamp / D3D12's
``Sample(..., clamp)`` and a residency retry (sparseTexelsResidentARB, CheckAccessFullyMapped):
start at 0, and while a read misses, clamp to one level past the coarsest missed level. The clamp is
the sampler's min_lod (λ ≥ c), which is what textureClamp does; a filter without mipmaps (NEAREST,
LINEAR) clamped to c > 0 reads level c with its own texel filter (λ = c on ``*_mipmap_nearest``).
The packed tail is always resident, so the loop ends by the tail's first level.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sampling.cost.texel_trace import texel_trace
from sampling.cost.trace import TexelTrace
from sampling.residency.budget import Budget, check_fits, choose, demand
from sampling.residency.feedback import read_rows
from sampling.residency.layout import ChainLayout, texture_chain, trace_layout
from sampling.residency.tiles import TileSet, keys_to_tiles, touched_keys
from sampling.sample import sample
from sampling.sampler import Filter, Sampler
from sampling.texture import Texture


@dataclass(frozen=True)
class ResidencyRender:
    """A lookup rendered within a budget, next to the unconstrained one.

    Attributes:
        image: (S..., C) float32, the constrained lookup's colours.
        unconstrained: (S..., C) float32, the same lookup with the whole chain resident.
        clamp: (S...) int32, each sample's clamp level (0: unclamped).
        needed: the tiles the unconstrained lookup reads (zero-weight reads included).
        resident: the tiles resident under the budget (packed tail included).
        demand_bytes: bytes of the demanded tiles (``needed`` and every coarser tile above them):
            the budget at which nothing is clamped under the ``"demand"`` policy.
        trace: the constrained lookup's texel trace (every row resident).
        budget: the budget.
        rmse_unconstrained: RMSE (linear, all channels) of ``image`` against ``unconstrained``.
        rmse_truth, rmse_truth_unconstrained: RMSE of ``image`` and of ``unconstrained`` against
            the ``truth`` given to :func:`render` (None without one).
    """

    image: np.ndarray
    unconstrained: np.ndarray
    clamp: np.ndarray
    needed: TileSet
    resident: TileSet
    demand_bytes: int
    trace: TexelTrace
    budget: Budget
    rmse_unconstrained: float
    rmse_truth: float | None = None
    rmse_truth_unconstrained: float | None = None


def clamped_sampler(sampler: Sampler, clamp: int) -> Sampler:
    """``sampler`` with λ clamped to >= ``clamp``: min_lod, or for a filter without mipmaps, level ``clamp`` itself."""
    if clamp <= 0:
        return sampler
    if sampler.min_filter in (Filter.NEAREST, Filter.LINEAR):
        return dataclasses.replace(sampler, min_filter=f"{sampler.min_filter.name.lower()}_mipmap_nearest",
                                   min_lod=float(clamp), max_lod=float(clamp))  # fmt: skip
    return dataclasses.replace(sampler, min_lod=max(sampler.min_lod, float(clamp)),
                               max_lod=max(sampler.max_lod, float(clamp)))  # fmt: skip


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    d = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return float(np.sqrt(np.mean(d * d))) if d.size else 0.0


def _subset(arr: np.ndarray | None, idx: np.ndarray) -> np.ndarray | None:
    return None if arr is None else arr[idx]


def render(texture: Texture, sampler: Sampler, uv: np.ndarray, duv_dx: np.ndarray | None = None,
           duv_dy: np.ndarray | None = None, *, residency: Budget, truth: np.ndarray | None = None,
           lod: float | np.ndarray | None = None, device: str | None = "cpu") -> ResidencyRender:  # fmt: skip
    """``sample(texture, sampler, uv, duv_dx, duv_dy)`` with only ``residency``'s tiles of the chain resident.

    Args:
        texture: the 2D ``Texture`` (its texel format prices the tiles).
        sampler: any 2D ``Sampler`` with a mip chain to clamp in (a SAT reads its table: refused).
        uv: (S..., 2) texture coordinates, as :func:`sampling.sample`.
        duv_dx: (S..., 2) ∂uv/∂x, or None.
        duv_dy: (S..., 2) ∂uv/∂y, or None.
        lod: an explicit λ (scalar or (S...)) instead of derivatives, or None.
        residency: the :class:`~sampling.residency.budget.Budget`.
        truth: optional (S..., C') ground truth to report the error against (C' = the channels
            compared: the first C' of the lookup's).
        device: the Warp device.

    Returns:
        A :class:`ResidencyRender`.

    Raises:
        ValueError: naming ``residency`` (not a Budget, or below the packed tail), ``sampler`` (SAT,
            stochastic) or ``truth`` (shape).
    """
    if not isinstance(residency, Budget):
        raise ValueError(f"residency: expected a sampling.residency.Budget, got {type(residency).__name__}")
    _check_truth(truth, np.shape(uv)[:-1])
    frame = BudgetFrame(texture, sampler, uv, duv_dx, duv_dy, lod=lod, device=device, check=residency)
    return frame.render(residency, truth)


def _check_truth(truth: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray | None:
    if truth is None:
        return None
    truth = np.asarray(truth)
    if truth.shape[:-1] != tuple(shape) or truth.ndim != len(shape) + 1:
        raise ValueError(f"truth: expected shape {tuple(shape)} + (channels,), got {truth.shape}")
    return truth


class BudgetFrame:
    """One 2D lookup prepared for rendering under many budgets: its unconstrained colours, trace and demand.

    Arguments as :func:`render` (``check``: a budget to check against the packed tail before any lookup).
    """

    def __init__(self, texture: Texture, sampler: Sampler, uv: np.ndarray, duv_dx: np.ndarray | None = None,
                 duv_dy: np.ndarray | None = None, *, lod: float | np.ndarray | None = None,
                 device: str | None = "cpu", check: Budget | None = None):  # fmt: skip
        if not isinstance(sampler, Sampler):
            raise TypeError(f"sampler: expected sampling.Sampler, got {type(sampler).__name__}")
        if sampler.min_filter == Filter.SAT or sampler.stochastic is not None:
            raise ValueError("sampler: a SAT lookup reads its table and a stochastic one draws per call; "
                             "neither has one mip chain to clamp per sample")  # fmt: skip
        if not isinstance(texture, Texture):
            raise TypeError(f"texture: expected a 2D sampling.Texture, got {type(texture).__name__}")
        sizes, _, fmt = texture_chain(texture)
        if check is not None:
            check_fits(check, ChainLayout.of(sizes, 1, fmt))
        self.texture, self.sampler, self.device = texture, sampler, device
        uv = np.asarray(uv)
        self.shape = uv.shape[:-1]
        self.flat = [None if a is None else np.asarray(a).reshape(-1, 2) for a in (uv, duv_dx, duv_dy)]
        self.lod = lod if lod is None or np.isscalar(lod) else np.asarray(lod).reshape(-1)
        every = np.arange(self.flat[0].shape[0])
        self.unconstrained = self.lookup(sampler, every, False)
        self.trace = self.lookup(sampler, every, True)
        self.layout = trace_layout(self.trace, texture)
        self.keys = touched_keys(self.trace, self.layout, zero_weight=True)
        self.demand = demand(self.layout, self.keys, self.trace.weight[_read_mask(self.trace)])

    @property
    def demand_bytes(self) -> int:
        """Bytes of the demanded tiles: the budget at which the ``"demand"`` policy clamps nothing."""
        return TileSet(keys_to_tiles(self.layout, np.flatnonzero(self.demand > 0)), self.layout).resident_bytes

    def lookup(self, s: Sampler, idx: np.ndarray, trace: bool):
        """``sample()`` (or with ``trace`` its texel trace) of the samples ``idx`` under ``s``."""
        flat, lod = self.flat, self.lod
        args = (self.texture, s, flat[0][idx], _subset(flat[1], idx), _subset(flat[2], idx))
        lod_i = lod if lod is None or np.isscalar(lod) else lod[idx]
        if trace:
            return texel_trace(*args, lod=lod_i, device=self.device)
        return np.asarray(sample(*args, lod=lod_i, device=self.device))

    def render(self, residency: Budget, truth: np.ndarray | None = None) -> ResidencyRender:
        """The lookup under ``residency`` (see :func:`render`)."""
        if not isinstance(residency, Budget):
            raise ValueError(f"residency: expected a sampling.residency.Budget, got {type(residency).__name__}")
        shape, layout, sampler = self.shape, self.layout, self.sampler
        truth = _check_truth(truth, shape)
        resident = choose(residency, layout, self.demand)
        every = np.arange(self.flat[0].shape[0])
        clamp = np.zeros(every.size, np.int32)
        work, done = [(every, self.trace)], []
        while work:  # a sample clamped past a missed read is looked up again at its new clamp
            idx, trace = work.pop()
            missing = _missing_levels(trace, layout, resident)
            bad = missing >= 0
            ok = ~bad[trace.sample]
            done.append((idx[trace.sample[ok]], trace, ok))
            if bad.any():
                again = idx[bad]
                clamp[again] = missing[bad] + 1  # > the current clamp: no read lies below it
                for c in np.unique(clamp[again]):
                    sub = again[clamp[again] == c]
                    work.append((sub, self.lookup(clamped_sampler(sampler, int(c)), sub, True)))
        image = np.empty_like(self.unconstrained)
        for c in np.unique(clamp):
            idx = np.flatnonzero(clamp == c)
            image[idx] = self.unconstrained[idx] if c == 0 else self.lookup(clamped_sampler(sampler, int(c)), idx,
                                                                             False)  # fmt: skip
        image = image.reshape(*shape, -1)
        unconstrained = self.unconstrained.reshape(*shape, -1)
        result = dict(image=image, unconstrained=unconstrained, clamp=clamp.reshape(shape),
                      needed=TileSet(keys_to_tiles(layout, np.unique(self.keys)), layout),
                      resident=TileSet(keys_to_tiles(layout, np.flatnonzero(resident)), layout),
                      demand_bytes=self.demand_bytes, trace=_merge(done, every.size, self.trace.level_sizes),
                      budget=residency, rmse_unconstrained=_rmse(image, unconstrained))  # fmt: skip
        if truth is not None:
            c = truth.shape[-1]
            result.update(rmse_truth=_rmse(image[..., :c], truth),
                          rmse_truth_unconstrained=_rmse(unconstrained[..., :c], truth))  # fmt: skip
        return ResidencyRender(**result)


def _read_mask(trace: TexelTrace) -> np.ndarray:
    return read_rows(trace, zero_weight=True)


def _missing_levels(trace: TexelTrace, layout, resident: np.ndarray) -> np.ndarray:
    """Int (num_samples,): the coarsest level of a non-resident read per sample, −1 where all are resident."""
    keep = _read_mask(trace)
    keys = touched_keys(trace, layout, zero_weight=True)
    miss = ~resident[keys]
    out = np.full(trace.num_samples, -1, np.int64)
    np.maximum.at(out, trace.sample[keep][miss], trace.level[keep][miss].astype(np.int64))
    return out


def _merge(parts: list, num_samples: int, level_sizes) -> TexelTrace:
    """One trace of the rows kept from every retry, each row renamed to its sample of the whole lookup."""
    sample = np.concatenate([g for g, _, _ in parts])
    order = np.argsort(sample, kind="stable")
    fields = {n: np.concatenate([getattr(t, n)[ok] for _, t, ok in parts])[order]
              for n in ("level", "x", "y", "face", "weight")}  # fmt: skip
    return TexelTrace(sample=sample[order], num_samples=num_samples, level_sizes=level_sizes, **fields)
