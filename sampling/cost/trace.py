"""Texel traces: every texel a lookup reads, in the order it reads them, with its filter weight."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sampling import _validate


@dataclass(frozen=True)
class TexelTrace:
    """One row per texel read, samples in order.

    Attributes:
        sample: (R,) int64, the sample each row belongs to, non-decreasing.
        level: (R,) int32 mip level.
        x, y: (R,) int32 texel column and row in the level after wrapping (−1 or the level's size:
            CLAMP_TO_BORDER's border colour, which reads no memory).
        face: (R,) int32 cube face (GL order), 0 for 2D textures.
        weight: (R,) float32 filter weight; a sample's weights sum to 1 (not for a SAT's entries).
        num_samples: samples the lookup took.
        level_sizes: (w, h) of every level of the texture's full mip chain (a SAT trace: the
            table's (Wt + 1, Ht + 1), one level).
        faces: 1 for a 2D texture, 6 for a cube map.
        sat_entry_bytes: 0 when the rows are texels; else the rows are entries (x, y) of a summed-area
            table (min_filter="sat") stored in this many bytes each (RGBA float64: 32), wider than
            any texel format, which a cache model prices at this size; their signed weights give
            the lookup as Σ weight · entry and do not sum to 1 (kernels/trace_sat.py).
        grid_shape: the shape of the sample grid the lookup was given (its coordinates' shape without
            the last axis; ``(H, W)`` for an image), or None where unknown (also where it does not
            hold ``num_samples``); ``simulate_cache`` checks its ``image_shape`` against it.
    """

    sample: np.ndarray
    level: np.ndarray
    x: np.ndarray
    y: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    num_samples: int
    level_sizes: tuple[tuple[int, int], ...]
    faces: int = 1
    sat_entry_bytes: int = 0
    grid_shape: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        dtypes = {"sample": np.int64, "level": np.int32, "x": np.int32, "y": np.int32, "face": np.int32,
                  "weight": np.float32}  # fmt: skip
        rows = np.shape(self.sample)[0] if np.ndim(self.sample) == 1 else -1
        for name, dtype in dtypes.items():
            arr = np.asarray(getattr(self, name))
            if arr.ndim != 1 or arr.shape[0] != rows:
                raise ValueError(f"{name}: expected a 1-D array as long as sample ({rows} rows), got {arr.shape}")
            if arr.dtype != dtype:
                if not np.can_cast(arr.dtype, dtype, "same_kind"):
                    raise TypeError(f"{name}: expected {np.dtype(dtype).name} values, got dtype {arr.dtype}")
                arr = arr.astype(dtype)
            object.__setattr__(self, name, np.ascontiguousarray(arr))
        # 0: the trace of an empty batch (sample() takes one too)
        object.__setattr__(self, "num_samples", _validate.non_negative_int(self.num_samples, "num_samples"))
        if self.sat_entry_bytes != 0:
            _validate.positive_int(self.sat_entry_bytes, "sat_entry_bytes")
        if self.faces not in (1, 6):
            raise ValueError(f"faces: expected 1 (2D) or 6 (cube map), got {self.faces!r}")
        sizes = tuple((int(w), int(h)) for w, h in self.level_sizes)
        if not sizes or min(min(s) for s in sizes) < 1:
            raise ValueError(f"level_sizes: expected (w, h) pairs >= 1, got {self.level_sizes!r}")
        object.__setattr__(self, "level_sizes", sizes)
        if self.grid_shape is not None:
            # an empty batch's grid has a 0 in it, as its coordinates' shape has
            grid = tuple(_validate.non_negative_int(n, "grid_shape") for n in self.grid_shape)
            # A trace rebuilt with other samples (dataclasses.replace) no longer has the grid it came from.
            object.__setattr__(self, "grid_shape", grid if int(np.prod(grid)) == self.num_samples else None)
        if rows == 0:
            return
        # Comparisons of neighbours and 1-D int32 gathers: a trace has millions of rows.
        sample = self.sample
        if sample[0] < 0 or sample[-1] >= self.num_samples or np.any(sample[1:] < sample[:-1]):
            raise ValueError(f"sample: expected non-decreasing indices in 0..{self.num_samples - 1}")
        _check_range(self.level, "level", 0, len(sizes) - 1)
        _check_range(self.face, "face", 0, self.faces - 1)
        for axis, (name, arr) in enumerate((("x", self.x), ("y", self.y))):
            size = np.asarray([s[axis] for s in sizes], dtype=np.int32)[self.level]
            if np.any(arr < -1) or np.any(arr > size):
                raise ValueError(f"{name}: texel indices outside −1..size of their level")

    def rebuilt(self, **changes) -> TexelTrace:
        """This trace with ``changes`` (fields), not checked again: for rows a caller derived from it.

        Reordering the rows of pixels, renumbering samples monotonically or concatenating checked
        traces of one texture keeps every invariant ``__post_init__`` checks; its passes over
        millions of rows are then pure cost. ``grid_shape`` is dropped unless given.
        """
        kept = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "grid_shape"}
        return TexelTrace.unchecked(**{**kept, **changes})

    @classmethod
    def unchecked(cls, **fields) -> TexelTrace:
        """A trace of ``fields`` (every field but the defaulted ones), none of them checked or converted.

        For the rows a trace kernel wrote (its tests check them against the lookup) and traces
        rebuilt from checked ones: the checks' passes over millions of rows would cost more than
        the kernel that wrote them.
        """
        out = object.__new__(cls)
        for f in dataclasses.fields(cls):
            object.__setattr__(out, f.name, fields[f.name] if f.name in fields else f.default)
        object.__setattr__(out, "level_sizes", tuple((int(w), int(h)) for w, h in out.level_sizes))
        return out

    @property
    def rows(self) -> int:
        """Texel reads in the trace."""
        return int(self.sample.shape[0])

    def row_starts(self) -> np.ndarray:
        """(num_samples + 1,) int64: the rows of sample s are ``row_starts[s]`` .. ``row_starts[s + 1]``."""
        counts = np.bincount(self.sample, minlength=self.num_samples)
        return np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def _check_range(arr: np.ndarray, name: str, low: int, high: int) -> None:
    if arr.min() < low or arr.max() > high:
        raise ValueError(f"{name}: expected values in {low}..{high}, got {arr.min()}..{arr.max()}")


@dataclass(frozen=True)
class IndexedRows:
    """Trace rows as the trace kernels write them: unit u's rows are ``start[u]`` .. ``start[u] + count[u]``.

    A unit is a sample (a trace kernel's output, before it is compacted into a :class:`TexelTrace`)
    or a pixel (what the cache simulation visits: a pixel's samples' rows, wherever the batches that
    shaded it put them). Rows outside every unit's range are unused; the arrays are never checked or
    copied, so they are only built from kernel output or from checked traces.

    Attributes:
        level, x, y, face, weight: (R,) as :class:`TexelTrace`'s.
        start: (U,) int32 first row of each unit; count: (U,) int32 its rows.
        level_sizes, faces, sat_entry_bytes, grid_shape: as :class:`TexelTrace`'s (the grid of the
            lookup's samples, where the units are they).
    """

    level: np.ndarray
    x: np.ndarray
    y: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    start: np.ndarray
    count: np.ndarray
    level_sizes: tuple[tuple[int, int], ...]
    faces: int = 1
    sat_entry_bytes: int = 0
    grid_shape: tuple[int, ...] | None = None

    @property
    def rows(self) -> int:
        """Rows the units hold (not counting unused ones)."""
        return int(self.count.sum(dtype=np.int64))

    @classmethod
    def of_trace(cls, trace: TexelTrace, samples_per_pixel: int = 1) -> IndexedRows:
        """``trace``'s rows by pixel: pixel p holds samples ``p·k`` .. ``p·k + k − 1`` (k: ``samples_per_pixel``)."""
        starts = trace.row_starts()[::samples_per_pixel]
        return cls(trace.level, trace.x, trace.y, trace.face, trace.weight, starts[:-1].astype(np.int32),
                   np.diff(starts).astype(np.int32), trace.level_sizes, trace.faces, trace.sat_entry_bytes)  # fmt: skip

    def trace(self) -> TexelTrace:
        """The :class:`TexelTrace` of these rows, one sample per unit, the unused rows dropped."""
        count = self.count.astype(np.int64)
        n = count.size
        ends = np.concatenate([self.start[1:], [self.level.shape[0]]]).astype(np.int64) if n else np.zeros(0, np.int64)
        rows = {name: getattr(self, name) for name in ("level", "x", "y", "face", "weight")}
        dense = n == 0 or (self.start[0] == 0 and np.array_equal(ends - self.start, count))
        if not dense:  # keep each unit's first count rows (the units' ranges are in order, as kernels write them)
            keep = np.repeat(self.start.astype(np.int64) - np.concatenate([[0], np.cumsum(count)[:-1]]), count)
            keep += np.arange(keep.size)
            rows = {name: arr[keep] for name, arr in rows.items()}
        return TexelTrace.unchecked(sample=np.repeat(np.arange(n, dtype=np.int64), count), **rows, num_samples=n,
                                    level_sizes=self.level_sizes, faces=self.faces,
                                    sat_entry_bytes=self.sat_entry_bytes, grid_shape=self.grid_shape)  # fmt: skip
