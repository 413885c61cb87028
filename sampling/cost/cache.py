"""simulate_cache(): a texel trace through LRU texture caches, pixels in a rasterisation order."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sampling import _validate
from sampling._buffers import to_warp
from sampling._launch import cpu_threads, parallel_launch
from sampling._warp import init_warp
from sampling.cost.model import CacheModel, address_tables, priced_model
from sampling.cost.trace import IndexedRows, TexelTrace

ORDERS = ("tiles", "scanline", "morton")
SCREEN_TILE = 8  # pixels per side of the screen tiles GPUs rasterise (and deal to their SMs)


@dataclass(frozen=True)
class CacheStats:
    """What a trace cost under one cache model (summed over every simulated cache).

    Attributes:
        accesses: texel reads that touch memory (CLAMP_TO_BORDER's border reads none).
        hits, misses: cache hits and misses among them.
        cold_misses: misses on a line that cache had never held (compulsory misses).
        hit_rate: hits / accesses (1.0 for a trace without accesses).
        dram_bytes: misses x line size, the traffic the caches pull from memory.
        bytes_per_pixel: dram_bytes per pixel of the image.
        unique_texels_per_pixel: distinct texels of the whole trace per pixel (the texel-to-pixel
            ratio: how much of the texture the frame needs at all).
        lines_per_pixel: distinct lines of the whole trace per pixel: the compulsory traffic in lines,
            what one unbounded cache would pull (``bytes_per_pixel`` / line size can only be larger).
    """

    accesses: int
    hits: int
    misses: int
    cold_misses: int
    hit_rate: float
    dram_bytes: int
    bytes_per_pixel: float
    unique_texels_per_pixel: float
    lines_per_pixel: float

    @classmethod
    def total(cls, parts: list[CacheStats], line_bytes: int) -> CacheStats:
        """The stats of several textures' traces over one image, each texture through its own caches.

        Counts add; the per-pixel figures add too (every part is over the same pixels).
        """
        accesses, hits, misses, cold = (sum(getattr(p, f) for p in parts) for f in
                                        ("accesses", "hits", "misses", "cold_misses"))  # fmt: skip
        return cls(accesses=accesses, hits=hits, misses=misses, cold_misses=cold,
                   hit_rate=hits / accesses if accesses else 1.0, dram_bytes=misses * line_bytes,
                   bytes_per_pixel=sum(p.bytes_per_pixel for p in parts),
                   unique_texels_per_pixel=sum(p.unique_texels_per_pixel for p in parts),
                   lines_per_pixel=sum(p.lines_per_pixel for p in parts))  # fmt: skip


def _visit(grid: np.ndarray) -> np.ndarray:
    """The pixel indices of ``grid`` (−1 for padding) in the order its axes are listed, padding dropped."""
    flat = grid.ravel()
    return flat[flat >= 0]


def _screen_order(h: int, w: int, order: str) -> np.ndarray:
    """Every pixel index (row-major) once, in ``order``; built by reshaping, where a sort would cost O(n log n)."""
    if order == "scanline":
        return np.arange(h * w, dtype=np.int64)
    if order == "tiles":
        side = SCREEN_TILE
        ph, pw = -(-h // side) * side, -(-w // side) * side
    else:  # each axis padded to its own power of two: at most 4 x the pixels, however long and thin the image
        by, bx = ((n - 1).bit_length() for n in (h, w))
        ph, pw = 1 << by, 1 << bx
    grid = np.full((ph, pw), -1, dtype=np.int64)
    grid[:h, :w] = np.arange(h * w).reshape(h, w)
    if order == "tiles":  # axes (tile y, quad y, pixel y, tile x, quad x, pixel x) -> tiles, quads, pixels
        q = SCREEN_TILE // 2
        return _visit(grid.reshape(ph // side, q, 2, pw // side, q, 2).transpose(0, 3, 1, 4, 2, 5))
    # Z-order: the longer axis' bits above the shorter's reach first, then y and x bits interleaved
    # from the most significant down (x in the even bits); the same order as a square Z-order of the
    # padded square, whose extra bits are zeros.
    both = min(by, bx)
    y_axes, x_axes = list(range(by)), list(range(by, by + bx))
    axes = y_axes[: by - both] + x_axes[: bx - both]
    axes += [a for k in range(both) for a in (y_axes[by - both + k], x_axes[bx - both + k])]
    return _visit(grid.reshape((2,) * (by + bx)).transpose(axes)) if axes else grid.ravel()


@functools.lru_cache(maxsize=8)  # every texture of every configuration of a report visits the same pixels
def pixel_order(image_shape: tuple[int, int], order: str, caches: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (row-major indices) cache by cache, and where each cache's pixels start.

    ``"scanline"``: rows in order. ``"tiles"``: 8x8 screen tiles row-major, 2x2 quads row-major inside
    a tile, the quad's pixels row-major. ``"morton"``: Z-order over the screen (x in the even bits).
    With ``caches`` > 1 the screen tiles are dealt round-robin (tile t to cache t mod caches), each
    cache's pixels keeping the order among themselves.
    """
    h, w = image_shape
    pixels = _screen_order(h, w, order)
    if caches == 1:
        return _frozen(pixels.astype(np.int32)), _frozen(np.array([0, h * w], dtype=np.int32))
    y, x = np.divmod(pixels, w)
    cache = (((y // SCREEN_TILE) * -(-w // SCREEN_TILE) + x // SCREEN_TILE) % caches).astype(np.int32)
    pixels = pixels[np.argsort(cache, kind="stable")]
    starts = np.searchsorted(np.sort(cache), np.arange(caches + 1))
    return _frozen(pixels.astype(np.int32)), _frozen(starts.astype(np.int32))


def _frozen(arr: np.ndarray) -> np.ndarray:
    """``arr`` made read-only: :func:`pixel_order` hands the same arrays to every caller."""
    arr.flags.writeable = False
    return arr


def _image_shape(image_shape: object, trace: TexelTrace) -> tuple[int, int, int]:
    """(H, W, samples per pixel) after checking that the trace's samples fill whole pixels."""
    if not isinstance(image_shape, (tuple, list)) or len(image_shape) != 2:
        raise ValueError(f"image_shape: expected (height, width), got {image_shape!r}")
    h, w = (_validate.positive_int(v, "image_shape") for v in image_shape)
    if trace.num_samples % (h * w):
        raise ValueError(f"image_shape: {h}x{w} pixels do not divide the trace's {trace.num_samples} samples")
    grid = trace.grid_shape
    if grid is not None and len(grid) == 2 and trace.num_samples == h * w and grid != (h, w):
        raise ValueError(f"image_shape: expected the trace's sample grid {grid} (height, width), got {(h, w)}")
    return h, w, trace.num_samples // (h * w)


def _check_types(trace: object, model: object) -> None:
    if not isinstance(trace, TexelTrace):
        raise TypeError(f"trace: expected a TexelTrace, got {type(trace).__name__}")
    if not isinstance(model, CacheModel):
        raise TypeError(f"model: expected a CacheModel, got {type(model).__name__}")


def _address_pass(rows: IndexedRows, model: CacheModel, tables, image_shape: tuple[int, int], order: str,
                  caches: int, dev, collapse: bool = True, weigh: bool = True) -> tuple:  # fmt: skip
    """The line stream in ``order`` (cache by cache), the repeats, the flags, and where each cache's stream starts.

    The flags: texels read, and texels read with a non-zero weight. ``rows`` holds one unit per
    pixel (row-major over ``image_shape``). ``collapse``: a pixel's repeated reads of the line it
    read last are −1 in the stream and counted per pixel in the repeats (``make_address_kernel``);
    without ``weigh`` the weighted-texel flags stay zero.
    """
    import warp as wp

    from sampling.kernels.cache import AddressMap, Layout, TraceRows, make_address_kernel

    h, w = image_shape
    pixels, starts = pixel_order((h, w), order, caches)
    count = np.ascontiguousarray(rows.count, dtype=np.int32)
    visited = count[pixels]
    stream_start = np.concatenate([[0], np.cumsum(visited, dtype=np.int64)])
    cache_start = stream_start[starts]
    # Only the pixels with rows get a thread (a texture covers part of the screen): the stream is the same.
    keep = np.flatnonzero(visited)
    pixels, stream_start, visited = pixels[keep], stream_start[keep], visited[keep]
    dev_rows = TraceRows()
    for name in ("level", "x", "y", "face"):
        setattr(dev_rows, name, to_warp(getattr(rows, name), wp.int32, dev))
    dev_rows.weight = to_warp(rows.weight, wp.float32, dev)
    dev_rows.start = to_warp(np.ascontiguousarray(rows.start, dtype=np.int32), wp.int32, dev)
    dev_rows.count = to_warp(count, wp.int32, dev)
    dev_rows.order = to_warp(pixels, wp.int32, dev)
    dev_rows.stream_start = to_warp(stream_start.astype(np.int32), wp.int32, dev)
    amap = AddressMap()
    amap.lv = to_warp(tables.lv, wp.vec4i, dev)
    amap.base = to_warp(tables.base, wp.int64, dev)
    amap.texel_base = to_warp(tables.texel_base, wp.int64, dev)
    amap.levels = len(rows.level_sizes)
    amap.block_shift = model.unit_texels.bit_length() - 1
    amap.unit_shift = model.unit_bytes.bit_length() - 1
    amap.line_shift = model.line_bytes.bit_length() - 1
    amap.tile_w_shift, amap.tile_h_shift = (side.bit_length() - 1 for side in model.tile_shape)
    if tables.total_lines >= 2**31:  # the stream and the LRU links hold lines as int32
        raise ValueError(f"model: the texture takes {tables.total_lines} lines; at most 2^31 − 1 are supported")
    lines = wp.empty(int(cache_start[-1]), dtype=wp.int32, device=dev)
    repeats = wp.zeros(pixels.size, dtype=wp.int32, device=dev)
    texel_seen = wp.zeros(tables.total_texels, dtype=wp.uint8, device=dev)
    weighted = wp.zeros(tables.total_texels, dtype=wp.uint8, device=dev)
    kernel = make_address_kernel(Layout[model.layout.upper()])
    parallel_launch(kernel, pixels.size, [dev_rows, amap, int(collapse), int(weigh), lines,
                    repeats, texel_seen, weighted], dev, work=visited)  # fmt: skip
    return lines, repeats, texel_seen, weighted, to_warp(cache_start.astype(np.int32), wp.int32, dev)


def trace_lines(trace: TexelTrace, model: CacheModel, *, device: object = "cpu") -> np.ndarray:
    """(R,) int64: the cache line each row of ``trace`` reads under ``model`` (−1: a border read, no memory).

    Lines are numbered over the whole texture (faces, then levels, each level line-aligned), as the
    cache simulation numbers them; for working-set studies (bench/cache_order.py).
    """
    import warp as wp

    _check_types(trace, model)
    init_warp(device)
    model = priced_model(model, trace.sat_entry_bytes)
    tables = address_tables(model, trace.level_sizes, trace.faces)
    # One "pixel" per sample in scanline order: the stream is then the rows in trace order.
    lines, *_ = _address_pass(IndexedRows.of_trace(trace), model, tables, (1, trace.num_samples), "scanline", 1,
                              wp.get_device(device), collapse=False)  # fmt: skip
    return lines.numpy().astype(np.int64)


STATE_BYTES_PER_LINE = 9  # LRU state per line of each cache: a state byte and two int32 links
STATE_BYTES_PER_SET = 12  # per set that can hold a line: head, tail and count


def cache_sets(model: CacheModel, total_lines: int):
    """The LRU pass's ``CacheSets`` for ``model`` over a texture of ``total_lines`` lines (partitions unset).

    Only sets that can hold a line get state: with more sets than lines, each line has a set of its own
    (the set of line l is l itself), so the state grows with the texture, not the model. An unbounded
    cache is that case: one line a set, nothing ever evicted. Ways past a set's lines never fill.
    """
    from sampling.kernels.cache import CacheSets

    sets = max(total_lines, 1) if model.unbounded else model.sets
    held = min(sets, max(total_lines, 1))
    geo = CacheSets()
    geo.sets, geo.held_sets = sets, held
    geo.set_mask = sets - 1 if sets & (sets - 1) == 0 else -1
    geo.ways = 1 if model.unbounded else min(model.ways, max(total_lines, 1))  # int32 in the kernel
    return geo


def check_state_bytes(caches: int, total_lines: int, held_sets: int) -> None:
    """Refuse, naming ``caches``, a simulation whose LRU state would not fit in memory."""
    from sampling import _memory

    need = caches * (total_lines * STATE_BYTES_PER_LINE + held_sets * STATE_BYTES_PER_SET)
    try:
        _memory.check(f"caches: {caches} caches of a {total_lines}-line texture", need)
    except MemoryError as exc:
        raise ValueError(str(exc)) from None


def simulate_cache(trace: TexelTrace, model: CacheModel, *, image_shape: tuple[int, int], order: str = "tiles",
                   caches: int = 1, device: object = "cpu", partitions: int | None = None) -> CacheStats:  # fmt: skip
    """Run ``trace`` through ``caches`` LRU set-associative caches of ``model``.

    Sample s belongs to pixel ``s // k`` (row-major over ``image_shape``, ``k`` samples per pixel);
    pixels are visited in ``order`` and each pixel's rows in trace order.

    Args:
        trace: the texel reads.
        model: cache, layout and texel format.
        image_shape: (height, width) of the image the trace's samples cover.
        order: ``"tiles"`` (8x8 tiles of 2x2 quads, as GPUs shade), ``"scanline"`` or ``"morton"``.
        caches: independent caches (one per simulated SM); screen tiles are dealt round-robin.
        device: Warp device.
        partitions: threads per cache (each simulates a contiguous range of its sets); default: enough
            to keep every CPU thread busy. The counts do not depend on it.

    Returns:
        The :class:`CacheStats` of all caches together.
    """
    _check_types(trace, model)
    h, w, spp = _image_shape(image_shape, trace)
    _validate.choice(order, "order", ORDERS)
    caches = _validate.positive_int(caches, "caches")
    if partitions is not None:
        _validate.positive_int(partitions, "partitions")
    if trace.rows >= 2**31:
        raise ValueError(f"trace: {trace.rows} rows; at most 2^31 − 1 are supported")
    rows = IndexedRows.of_trace(trace, spp)
    return simulate_rows(rows, model, image_shape=(h, w), order=order, caches=caches, device=device,
                         partitions=partitions).stats  # fmt: skip


@dataclass(frozen=True)
class SimulatedRows:
    """What :func:`simulate_rows` found: the stats, and which texels were read with a non-zero weight.

    Attributes:
        stats: the :class:`CacheStats`.
        weighted: (total texels,) uint8 flags, 1 where a row of non-zero weight read the texel; texel
            ids as the model's :class:`~sampling.cost.model.AddressTables` number them (face, level,
            row-major), which do not depend on the model.
    """

    stats: CacheStats
    weighted: np.ndarray


def simulate_rows(rows: IndexedRows, model: CacheModel, *, image_shape: tuple[int, int], order: str = "tiles",
                  caches: int = 1, device: object = "cpu", partitions: int | None = None,
                  weigh: bool = True) -> SimulatedRows:  # fmt: skip
    """:func:`simulate_cache` of rows held per pixel (``rows``: one unit per pixel of ``image_shape``, row-major).

    The rows of several batches of one texture need not be merged: each pixel's rows are read where
    they lie. Arguments and stats as :func:`simulate_cache`'s; ``weigh``: flag the texels read with a
    non-zero weight (:attr:`SimulatedRows.weighted`; all zero without it).
    """
    import warp as wp

    from sampling.kernels.cache import LruState, make_lru_kernel

    if not isinstance(model, CacheModel):
        raise TypeError(f"model: expected a CacheModel, got {type(model).__name__}")
    h, w = (_validate.positive_int(v, "image_shape") for v in image_shape)
    if rows.count.size != h * w:
        raise ValueError(f"rows: expected one unit per pixel of {h}x{w}, got {rows.count.size}")
    _validate.choice(order, "order", ORDERS)
    caches = _validate.positive_int(caches, "caches")
    if partitions is not None:
        partitions = _validate.positive_int(partitions, "partitions")
    if rows.rows >= 2**31:
        raise ValueError(f"rows: {rows.rows} rows; at most 2^31 − 1 are supported")
    model = priced_model(model, rows.sat_entry_bytes)  # a SAT's entries: wider than any texel
    tables = address_tables(model, rows.level_sizes, rows.faces)
    geo = cache_sets(model, tables.total_lines)
    threads = cpu_threads()
    partitions = threads // math.gcd(caches, threads) if partitions is None else partitions
    geo.partitions = min(partitions, geo.held_sets)
    check_state_bytes(caches, tables.total_lines, geo.held_sets)

    init_warp(device)
    dev = wp.get_device(device)
    lines, repeats, texel_seen, weighted, cache_start = _address_pass(rows, model, tables, (h, w), order, caches,
                                                                        dev, weigh=weigh)  # fmt: skip

    st = LruState()
    st.state = wp.zeros(caches * tables.total_lines, dtype=wp.uint8, device=dev)
    st.newer = wp.empty(caches * tables.total_lines, dtype=wp.int32, device=dev)  # written before read
    st.older = wp.empty(caches * tables.total_lines, dtype=wp.int32, device=dev)
    st.head = wp.full(caches * geo.held_sets, -1, dtype=wp.int32, device=dev)
    st.tail = wp.full(caches * geo.held_sets, -1, dtype=wp.int32, device=dev)
    st.count = wp.zeros(caches * geo.held_sets, dtype=wp.int32, device=dev)
    counts = wp.zeros((caches * geo.partitions, 4), dtype=wp.int64, device=dev)
    inputs = [lines, cache_start, geo, tables.total_lines, st, counts]
    parallel_launch(make_lru_kernel(geo.set_mask >= 0), caches * geo.partitions, inputs, dev, min_items_per_tile=1)
    accesses, hits, misses, cold = (int(v) for v in counts.numpy().sum(axis=0))
    repeated = int(repeats.numpy().sum(dtype=np.int64))  # hits the address pass kept from the LRU pass
    accesses, hits = accesses + repeated, hits + repeated
    texels = int(np.count_nonzero(texel_seen.numpy()))
    # A line any row read has a state in the cache that read it (resident or evicted, never 0).
    distinct_lines = int(np.count_nonzero(st.state.numpy().reshape(caches, -1).any(axis=0)))
    n_pixels = h * w
    stats = CacheStats(
        accesses=accesses,
        hits=hits,
        misses=misses,
        cold_misses=cold,
        hit_rate=hits / accesses if accesses else 1.0,
        dram_bytes=misses * model.line_bytes,
        bytes_per_pixel=misses * model.line_bytes / n_pixels,
        unique_texels_per_pixel=texels / n_pixels,
        lines_per_pixel=distinct_lines / n_pixels,
    )
    return SimulatedRows(stats, weighted.numpy())
