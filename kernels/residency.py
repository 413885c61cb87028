"""Which tiles of a tiled mip chain a texel trace touches: one thread per trace row.

Tile keys are dense per face: standard level k's tiles are ``base[k] + ty · across[k] + tx`` with
``tx = x / tile_w``, ``ty = y / tile_h``; every level from ``packed_first`` on is the packed tail,
key ``base[packed_first]``; face f adds ``f · per_face``. A row outside its level (a border texel,
which reads no memory) or, unless ``zero_weight``, of weight 0 marks nothing.
"""

import warp as wp

# Rows a thread marks: a row is a few loads and one store, too little work to be a thread of its own.
ROWS_PER_THREAD = 256


@wp.func
def tile_key(level: int, x: int, y: int, base: wp.array(dtype=wp.int32), across: wp.array(dtype=wp.int32),
             tile_w: int, tile_h: int, packed_first: int) -> int:  # fmt: skip
    """The tile key of texel (x, y) of ``level`` within one face."""
    if level >= packed_first:
        return base[packed_first]
    return base[level] + (y / tile_h) * across[level] + x / tile_w


@wp.kernel(enable_backward=False)
def mark_tiles_kernel(level: wp.array(dtype=wp.int32), x: wp.array(dtype=wp.int32), y: wp.array(dtype=wp.int32),
                      face: wp.array(dtype=wp.int32), weight: wp.array(dtype=wp.float32),
                      widths: wp.array(dtype=wp.int32), heights: wp.array(dtype=wp.int32),
                      base: wp.array(dtype=wp.int32), across: wp.array(dtype=wp.int32), tile_w: int, tile_h: int,
                      packed_first: int, per_face: int, faces: int, zero_weight: int,
                      touched: wp.array(dtype=wp.int32), start: int):  # fmt: skip
    first = (wp.tid() + start) * ROWS_PER_THREAD
    last = wp.min(first + ROWS_PER_THREAD, level.shape[0])
    for i in range(first, last):
        lv = level[i]
        f = face[i]
        if lv >= 0 and lv < widths.shape[0] and f >= 0 and f < faces:
            xi = x[i]
            yi = y[i]
            inside = xi >= 0 and yi >= 0 and xi < widths[lv] and yi < heights[lv]
            if inside and (zero_weight != 0 or weight[i] != 0.0):
                touched[f * per_face + tile_key(lv, xi, yi, base, across, tile_w, tile_h, packed_first)] = 1


mark_tiles_kernel.samples_per_thread = ROWS_PER_THREAD
