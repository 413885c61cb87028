"""An independent texture-cache oracle in plain Python: addresses, rasterisation order and LRU sets.

Written from the model's definition (docs/cost.md), not from kernels/cache.py: per-texel loops,
tuple sort keys and an OrderedDict per set. ``policy="fifo"`` (insertion order, a hit refreshes
nothing) exists so that tests can show their traces tell LRU from another policy.
"""

from collections import OrderedDict

UNIT = {"rgba64f": (32, 1), "rgba32f": (16, 1), "rgba16f": (8, 1), "rgba8": (4, 1), "bc1": (8, 4), "bc7": (16, 4)}


def next_pow2(n):
    p = 1
    while p < n:
        p *= 2
    return p


def log2(n):
    k = 0
    while (1 << k) < n:
        k += 1
    return k


def tile_dims(units_per_line):
    bits = log2(units_per_line)
    tw = 2 ** ((bits + 1) // 2)
    return tw, units_per_line // tw


def interleave(x, y, bits):
    out = 0
    for b in range(bits):
        out += ((x >> b) & 1) << (2 * b)
        out += ((y >> b) & 1) << (2 * b + 1)
    return out


def level_layout(layout, fmt, line, w, h):
    """(lines of the level, function (x, y) -> line within the level)."""
    ub, side = UNIT[fmt]
    uw, uh = (w + side - 1) // side, (h + side - 1) // side
    if layout == "linear":
        return (uw * uh * ub + line - 1) // line, lambda ux, uy: (uy * uw + ux) * ub // line
    if layout == "tiled":
        tw, th = tile_dims(line // ub)
        tiles_w = (uw + tw - 1) // tw
        return tiles_w * ((uh + th - 1) // th), lambda ux, uy: (uy // th) * tiles_w + ux // tw
    pw, ph = next_pow2(uw), next_pow2(uh)
    m = min(log2(pw), log2(ph))

    def morton_line(ux, uy):
        low = interleave(ux % (1 << m), uy % (1 << m), m)
        high = (ux >> m) if pw >= ph else (uy >> m)
        return (low + (high << (2 * m))) * ub // line

    return (pw * ph * ub + line - 1) // line, morton_line


def line_map(layout, fmt, line, level_sizes, faces):
    """Function (face, level, x, y) -> global line, and the texture's total lines."""
    side = UNIT[fmt][1]
    bases, funcs, total = {}, {}, 0
    for f in range(faces):
        for k, (w, h) in enumerate(level_sizes):
            n, fn = level_layout(layout, fmt, line, w, h)
            bases[f, k], funcs[f, k] = total, fn
            total += n
    return (lambda f, k, x, y: bases[f, k] + funcs[f, k](x // side, y // side)), total


def raster(h, w, order, caches):
    """Pixel indices, each cache's in order, one list per cache."""
    tiles_w = (w + 7) // 8
    keyed = []
    for y in range(h):
        for x in range(w):
            tile = (y // 8) * tiles_w + x // 8
            if order == "scanline":
                key = (y, x)
            elif order == "tiles":
                key = (y // 8, x // 8, (y % 8) // 2, (x % 8) // 2, y % 2, x % 2)
            else:
                key = (interleave(x, y, 16),)
            keyed.append((tile % caches, key, y * w + x))
    keyed.sort()
    return [[p for c, _, p in keyed if c == k] for k in range(caches)]


def simulate(trace, size, line, ways, layout, fmt, image_shape, order, caches, policy="lru"):
    """Dict of accesses, hits, misses, cold_misses, distinct texels and distinct lines.

    ``size`` None: an unbounded cache (one set that never evicts).
    """
    h, w = image_shape
    spp = trace.num_samples // (h * w)
    to_line, _ = line_map(layout, fmt, line, trace.level_sizes, trace.faces)
    rows_of = {}
    for r, s in enumerate(trace.sample.tolist()):
        rows_of.setdefault(s, []).append(r)
    sets = 1 if size is None else size // (line * ways)
    out = dict(accesses=0, hits=0, misses=0, cold_misses=0)
    texels, lines = set(), set()
    for pixels in raster(h, w, order, caches):
        lru = [OrderedDict() for _ in range(sets)]
        seen = set()
        for p in pixels:
            for s in range(p * spp, (p + 1) * spp):
                for r in rows_of.get(s, []):
                    f, k, x, y = (int(trace.face[r]), int(trace.level[r]), int(trace.x[r]), int(trace.y[r]))
                    lw, lh = trace.level_sizes[k]
                    if not (0 <= x < lw and 0 <= y < lh):
                        continue
                    ln = to_line(f, k, x, y)
                    texels.add((f, k, x, y))
                    lines.add(ln)
                    out["accesses"] += 1
                    way = lru[ln % sets]
                    if ln in way:
                        out["hits"] += 1
                        if policy == "lru":
                            way.move_to_end(ln)
                        continue
                    out["misses"] += 1
                    if ln not in seen:
                        out["cold_misses"] += 1
                        seen.add(ln)
                    if size is not None and len(way) == ways:
                        way.popitem(last=False)
                    way[ln] = True
    out["texels"], out["lines"] = len(texels), len(lines)
    return out
