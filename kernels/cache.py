"""A texture cache in Warp: texel addresses under a memory layout, and an LRU set-associative cache.

Every texel a trace reads is first mapped to its *unit* (the texel itself, or its 4x4 block in a
block-compressed format), then to a byte address under one of three layouts, each mip level
(of each cube face) starting on a line boundary at ``base[face * L + level]`` (in lines):

* ``LINEAR``: units row-major, ``(uy · units_w + ux) · unit_bytes``.
* ``TILED``: a line holds a ``tile_w x tile_h`` rectangle of units, tiles row-major, so the line
  index is ``(uy / tile_h) · tiles_w + ux / tile_w``.
* ``MORTON``: units in Z-order: the low ``m`` bits of ux and uy interleaved (x in the even bits),
  the longer axis' remaining bits above them (``m`` = log2 of the shorter padded side), so a
  rectangular power-of-two level stays dense.

The cache keeps, per set, its resident lines in a recency list (most recently used first) and
evicts the list's last line (LRU); the lines themselves are the list's nodes, so an access costs
the same whatever the number of ways. Two passes: the address pass (one thread per pixel,
parallel over all cores) writes every cache's accesses as one contiguous stream of lines in
rasterisation order; then, since sets never interact, one thread simulates a contiguous range of
the sets of one cache: ``caches x partitions`` threads, each reading its cache's whole stream and
acting on its own sets' accesses, so the counts do not depend on ``partitions``.
"""

import enum
import functools

import warp as wp

from sampling.kernels.types import kernel_factory


class Layout(enum.IntEnum):
    """How a mip level's units are laid out in memory."""

    LINEAR = 0
    TILED = 1
    MORTON = 2


@wp.func
def spread_bits(v: int) -> wp.int64:
    """The low 16 bits of ``v`` moved to the even bit positions (Morton interleave, one axis)."""
    x = v & 0x0000FFFF
    x = (x ^ (x << 8)) & 0x00FF00FF
    x = (x ^ (x << 4)) & 0x0F0F0F0F
    x = (x ^ (x << 2)) & 0x33333333
    x = (x ^ (x << 1)) & 0x55555555
    return wp.int64(x)


@functools.cache
def make_line_func(layout: Layout):
    """``line_of(lv, base, ux, uy, unit_shift, line_shift, tile_w_shift, tile_h_shift) -> line`` for one layout.

    ``lv`` is the level's ``(w, h, units_w, param)``: ``param`` is ``tiles_w`` for TILED and the
    Morton ``m`` for MORTON; ``base`` the level's first line. Unit and line bytes and the tile's
    sides are powers of two, given as their log2 (shifts, where divisions cost ~20 cycles each).
    """
    if layout == Layout.LINEAR:

        @wp.func
        def line_of(lv: wp.vec4i, base: wp.int64, ux: int, uy: int, unit_shift: int, line_shift: int,
                    tile_w_shift: int, tile_h_shift: int) -> wp.int64:  # fmt: skip
            unit = wp.int64(uy) * wp.int64(lv[2]) + wp.int64(ux)
            return base + ((unit << wp.int64(unit_shift)) >> wp.int64(line_shift))

    elif layout == Layout.TILED:

        @wp.func
        def line_of(lv: wp.vec4i, base: wp.int64, ux: int, uy: int, unit_shift: int, line_shift: int,
                    tile_w_shift: int, tile_h_shift: int) -> wp.int64:  # fmt: skip
            return base + wp.int64(uy >> tile_h_shift) * wp.int64(lv[3]) + wp.int64(ux >> tile_w_shift)

    else:

        @wp.func
        def line_of(lv: wp.vec4i, base: wp.int64, ux: int, uy: int, unit_shift: int, line_shift: int,
                    tile_w_shift: int, tile_h_shift: int) -> wp.int64:  # fmt: skip
            m = lv[3]
            mask = (1 << m) - 1
            low = spread_bits(ux & mask) | (spread_bits(uy & mask) << wp.int64(1))
            high = wp.int64((ux >> m) + (uy >> m)) << wp.int64(2 * m)
            return base + (((low | high) << wp.int64(unit_shift)) >> wp.int64(line_shift))

    return line_of


@wp.struct
class AddressMap:
    """Everything that maps a trace row to its cache line (one texture, one layout and format)."""

    lv: wp.array(dtype=wp.vec4i)  # per level: (w, h, units_w, tiles_w or Morton m)
    base: wp.array(dtype=wp.int64)  # first line of (face, level), index face * levels + level
    texel_base: wp.array(dtype=wp.int64)  # first texel id of (face, level), for distinct-texel counts
    levels: int
    block_shift: int  # log2 of a unit's side in texels: 2 for 4x4 blocks, else 0
    unit_shift: int  # log2 of a unit's bytes
    line_shift: int  # log2 of a line's bytes
    tile_w_shift: int  # log2 of the tiled layout's units per line along x
    tile_h_shift: int


@wp.struct
class TraceRows:
    """A texel trace on the device, each pixel's rows wherever they lie, and the order pixels are visited in."""

    level: wp.array(dtype=wp.int32)
    x: wp.array(dtype=wp.int32)
    y: wp.array(dtype=wp.int32)
    face: wp.array(dtype=wp.int32)
    weight: wp.array(dtype=wp.float32)
    start: wp.array(dtype=wp.int32)  # rows of pixel p: start[p] .. start[p] + count[p]
    count: wp.array(dtype=wp.int32)
    order: wp.array(dtype=wp.int32)  # pixels, cache by cache, each cache's in rasterisation order
    stream_start: wp.array(dtype=wp.int32)  # where order[i]'s rows go in the line stream


@wp.struct
class CacheSets:
    """The cache's geometry and how its sets are split among threads."""

    sets: wp.int64  # sets of the model (set of a line: line mod sets)
    set_mask: wp.int64  # sets − 1 when sets is a power of two (the set is then the line's low bits)
    held_sets: wp.int64  # sets that can hold a line: min(sets, total_lines), the per-set arrays' length per cache
    ways: int
    partitions: int  # threads per cache, each owning a contiguous range of sets


@kernel_factory
def make_address_kernel(layout: Layout):
    """``addresses(rows, amap, collapse, weigh, lines, repeats, texel_seen, weighted, start)``: a thread a pixel.

    Thread i writes the lines of pixel ``order[i]``'s rows, in trace order, to
    ``lines[stream_start[i]:]`` (−1 for a border read, which touches no memory), so each cache's
    accesses form one contiguous stream; it raises the flags of the texels they read, and
    ``weighted`` of the texels read with a non-zero weight (every writer writes 1, so threads racing
    on a flag agree). Rows outside their level are CLAMP_TO_BORDER's border colour. (The lines read
    are those the LRU pass leaves a state for.)

    With ``collapse`` (non-zero), a read of the line the pixel's previous row read is written as −1
    and counted in ``repeats[i]`` instead: nothing came between the two accesses, so the second is a
    hit on its set's most recently used line, which changes no LRU state; the LRU pass is spared it.
    With ``weigh`` zero, ``weighted`` is left as it is (to measure what the resident tiles cost). Both
    are arguments, not specialisations: one kernel to compile.
    """
    line_of = make_line_func(layout)

    @wp.kernel(enable_backward=False, module="unique")
    def addresses(rows: TraceRows, amap: AddressMap, collapse: int, weigh: int, lines: wp.array(dtype=wp.int32),
                  repeats: wp.array(dtype=wp.int32), texel_seen: wp.array(dtype=wp.uint8),
                  weighted: wp.array(dtype=wp.uint8), start: int):  # fmt: skip
        i = wp.tid() + start
        pixel = rows.order[i]
        out = rows.stream_start[i]
        first = rows.start[pixel]
        levels, block_shift = amap.levels, amap.block_shift
        previous = wp.int64(-1)
        repeated = int(0)  # noqa: UP018 - a Warp variable the loop changes, not a constant
        for r in range(first, first + rows.count[pixel]):
            k = rows.level[r]
            lv = amap.lv[k]
            x = rows.x[r]
            y = rows.y[r]
            line = wp.int64(-1)
            if x >= 0 and y >= 0 and x < lv[0] and y < lv[1]:
                slot = rows.face[r] * levels + k
                line = line_of(lv, amap.base[slot], x >> block_shift, y >> block_shift, amap.unit_shift,
                               amap.line_shift, amap.tile_w_shift, amap.tile_h_shift)  # fmt: skip
                texel = int(amap.texel_base[slot] + wp.int64(y) * wp.int64(lv[0]) + wp.int64(x))
                texel_seen[texel] = wp.uint8(1)
                if weigh != 0 and rows.weight[r] != 0.0:
                    weighted[texel] = wp.uint8(1)
                if collapse != 0:
                    if line == previous:
                        repeated += 1
                        line = wp.int64(-1)
                    else:
                        previous = line
            lines[out] = int(line)
            out += 1
        repeats[i] = repeated

    return addresses


@wp.struct
class LruState:
    """Every cache's LRU state: per line a node of its set's recency list, per set the list's ends.

    Lines are the nodes (a line belongs to one set), so a hit, a miss and an eviction each cost a
    few loads and stores whatever the number of ways. Indices are per cache: line arrays at
    ``c · total_lines + line``, set arrays at ``c · held_sets + set``; links hold lines, −1 for none.
    """

    state: wp.array(dtype=wp.uint8)  # per line: 0 never held, 1 resident, 2 evicted
    newer: wp.array(dtype=wp.int32)  # per resident line: the next more recently used line of its set
    older: wp.array(dtype=wp.int32)  # per resident line: the next less recently used line of its set
    head: wp.array(dtype=wp.int32)  # per set: its most recently used line
    tail: wp.array(dtype=wp.int32)  # per set: its least recently used line (the next victim)
    count: wp.array(dtype=wp.int32)  # per set: resident lines


@wp.func
def push_front(st: LruState, lines0: wp.int64, s: wp.int64, line: int):
    """Make ``line`` (resident or not, unlinked) the most recently used of set ``s``."""
    first = st.head[s]
    st.newer[lines0 + wp.int64(line)] = -1
    st.older[lines0 + wp.int64(line)] = first
    if first >= 0:
        st.newer[lines0 + wp.int64(first)] = line
    else:
        st.tail[s] = line
    st.head[s] = line


@wp.func
def unlink(st: LruState, lines0: wp.int64, s: wp.int64, line: int):
    """Take resident ``line`` out of set ``s``'s recency list."""
    up = st.newer[lines0 + wp.int64(line)]
    down = st.older[lines0 + wp.int64(line)]
    if up >= 0:
        st.older[lines0 + wp.int64(up)] = down
    else:
        st.head[s] = down
    if down >= 0:
        st.newer[lines0 + wp.int64(down)] = up
    else:
        st.tail[s] = up


@kernel_factory
def make_lru_kernel(pow2_sets: bool):
    """``lru(lines, cache_start, geo, total_lines, st, counts, start)``.

    Thread ``c · partitions + p`` reads cache c's stream ``lines[cache_start[c]:cache_start[c + 1]]``
    and simulates its sets ``[p · held_sets / partitions, (p + 1) · held_sets / partitions)``
    (contiguous, so threads never share a CPU cache line of set state; 64-bit, since sets x
    partitions may pass 2^31); it writes ``counts[thread] = (accesses, hits, misses, cold
    misses)``, a cold miss being the first miss on a line in that cache. A line's set is below
    ``held_sets``: with ``sets`` > ``total_lines`` it is the line itself.
    """

    @wp.func
    def set_of(line: wp.int64, geo: CacheSets) -> wp.int64:
        if wp.static(pow2_sets):
            return line & geo.set_mask
        return line % geo.sets

    @wp.kernel(enable_backward=False, module="unique")
    def lru(lines: wp.array(dtype=wp.int32), cache_start: wp.array(dtype=wp.int32), geo: CacheSets,
            total_lines: wp.int64, st: LruState, counts: wp.array2d(dtype=wp.int64), start: int):  # fmt: skip
        item = wp.tid() + start
        c = item / geo.partitions
        p = wp.int64(item % geo.partitions)
        parts = wp.int64(geo.partitions)
        lo = p * geo.held_sets / parts
        hi = (p + wp.int64(1)) * geo.held_sets / parts
        lines0 = wp.int64(c) * total_lines
        sets0 = wp.int64(c) * geo.held_sets
        hits = wp.int64(0)
        misses = wp.int64(0)
        cold = wp.int64(0)
        for r in range(cache_start[c], cache_start[c + 1]):
            line = wp.int64(lines[r])
            set_index = set_of(line, geo)
            if line >= wp.int64(0) and set_index >= lo and set_index < hi:
                s = sets0 + set_index
                node = lines0 + line
                held = st.state[node]
                if held == wp.uint8(1):
                    hits += wp.int64(1)
                    if st.head[s] != int(line):
                        unlink(st, lines0, s, int(line))
                        push_front(st, lines0, s, int(line))
                else:
                    misses += wp.int64(1)
                    if held == wp.uint8(0):
                        cold += wp.int64(1)
                    if st.count[s] == geo.ways:  # full: the least recently used line leaves
                        victim = st.tail[s]
                        unlink(st, lines0, s, victim)
                        st.state[lines0 + wp.int64(victim)] = wp.uint8(2)
                    else:
                        st.count[s] = st.count[s] + 1
                    push_front(st, lines0, s, int(line))
                    st.state[node] = wp.uint8(1)
        counts[item, 0] = hits + misses
        counts[item, 1] = hits
        counts[item, 2] = misses
        counts[item, 3] = cold

    return lru
