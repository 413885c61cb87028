"""The conservativeness of GL_NV_shader_texture_footprint's mask per filter and granularity (docs/residency.md).

Ratio = Σ texels inside the mask's groups / Σ distinct texels read with nonzero weight, over the fine
and the coarse query of every lookup; "enlarged" = share of queries whose group size grew past the
requested one. Lookups: 4000 seeded random uv in [0.05, 0.95]² on a 512² texture, CLAMP_TO_EDGE,
footprints of major axis 0.5 .. 64 texels (log-uniform) and anisotropy 1 .. 16.

    python bench/residency_footprint_table.py
"""

import numpy as np

import sampling
from sampling.residency import footprint

FILTERS = {
    "nearest": dict(min_filter="nearest", mag_filter="nearest"),
    "bilinear": dict(min_filter="linear", mag_filter="linear"),
    "trilinear": dict(min_filter="linear_mipmap_linear", mag_filter="linear"),
    "aniso4": dict(min_filter="linear_mipmap_linear", mag_filter="linear", max_anisotropy=4),
    "aniso16": dict(min_filter="linear_mipmap_linear", mag_filter="linear", max_anisotropy=16),
    "cubic": dict(min_filter="cubic_mipmap_linear", mag_filter="cubic"),
    "ewa": dict(min_filter="ewa", max_anisotropy=16),
}
GRANULARITIES = ((2, 2), (4, 4), (8, 8), (16, 16))


def lookups(n=4000, size=512, seed=26):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(0.05, 0.95, (n, 2))
    ang = rng.random(n) * 2 * np.pi
    major = np.exp(rng.uniform(np.log(0.5), np.log(64.0), n)) / size
    minor = major / np.exp(rng.uniform(0, np.log(16.0), n))
    dx = np.stack([np.cos(ang), np.sin(ang)], -1) * major[:, None]
    dy = np.stack([-np.sin(ang), np.cos(ang)], -1) * minor[:, None]
    return uv, dx, dy


def main():
    tex = sampling.Texture(np.random.default_rng(0).random((512, 512, 4)).astype(np.float32))
    uv, dx, dy = lookups()
    print("| filter | " + " | ".join(f"{g[0]}x{g[1]}" for g in GRANULARITIES) + " |")
    print("|---|" + "---|" * len(GRANULARITIES))
    for name, fields in FILTERS.items():
        sampler = sampling.Sampler(wrap_u="clamp_to_edge", wrap_v="clamp_to_edge", **fields)
        cells = []
        for g in GRANULARITIES:
            covered = weighted = enlarged = queries = 0
            for coarse in (False, True):
                fp = footprint(tex, sampler, uv, dx, dy, granularity=g, coarse=coarse)
                read = fp.mask != 0
                covered += int(fp.covered.sum())
                weighted += int(fp.weighted.sum())
                enlarged += int((fp.granularity[read] != 0).sum())
                queries += int(read.sum())
            share = f" ({100 * enlarged / queries:.0f} % enl.)" if enlarged else ""
            cells.append(f"{covered / weighted:.2f}{share}")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
