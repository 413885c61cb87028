"""What a comparison ran on, in words: the scene's surfaces, materials, camera and sky, and the filters.

The report is read without the scene file at hand, so it restates the scene from the ``Scene``
object itself (the one the images were rendered from), not from the file it was loaded from.
"""

from __future__ import annotations

import numpy as np

# One paragraph per configuration family; docs/filters.md has the formulas.
FAMILY_TEXT = {
    "stochastic": (
        "Stochastic texture filtering (Pharr et al., I3D 2024): each lookup reads one texel, drawn with its weight "
        "in the filter (bilinear, the cubic B-spline, or EWA's Gaussian at EWA's level), the level drawn between "
        "the two λ picks; the "
        "mean over seeds is the deterministic filter. Shown at 1 spp; the stochastic section gives 1 to 64 spp."
    ),
    "gl": (
        "The six OpenGL 4.6 filters (§8.14): nearest or bilinear on level 0, or on the mip level(s) chosen by "
        "λ = log2 ρ, ρ the longer of the two screen derivatives in texels. Isotropic: one square footprint per "
        "pixel, so along a receding surface they either alias (too small) or blur (trilinear: too big across)."
    ),
    "bicubic": (
        "4x4 cubic reconstruction in each level instead of the 2x2 bilinear one, two levels blended by frac(λ): "
        "cubic is Catmull-Rom (VK_EXT_filter_cubic; interpolating, sharper, overshoots at edges), bspline the "
        "uniform cubic B-spline (non-negative weights, no overshoot, blurrier). 16 texels per level."
    ),
    "aniso": (
        "Anisotropic filtering: N trilinear probes along the footprint's long axis, each at the level of the short "
        "axis (λ' = log2(Pmax/N)). Schemes: gl (EXT_texture_filter_anisotropic: N = ceil(Pmax/Pmin) capped, axis = "
        "the longer derivative), vulkan (real-valued η), ellipse (the footprint's true major axis)."
    ),
    "approx": (
        "Approximations of EWA with trilinear probes along the ellipse's major axis, weighted by a Gaussian of "
        "their distance from the centre: feline (McCormack et al. 1999: N = round(2a/b - 1) probes over 2(a - b) at "
        "λ' = log2 b, weights exp(-2t²/a²)) and ewa-probes (after Mavridis & Papaioannou 2011: level, spacing and "
        "weights chosen so the probes' spread matches EWA's along both axes)."
    ),
    "ewa": (
        "Elliptical weighted average (Heckbert; PBRT-v4's blend of two levels): every texel inside the pixel's "
        "ellipse, weighted by a Gaussian of its elliptical distance. Its weight is the Gaussian pixel filter, so "
        "the Gaussian truth is the fair one to judge it by; the box truth favours box-shaped footprints (SAT)."
    ),
    "sat": (
        "Summed-area table (Crow): the exact mean of level 0 over the footprint's axis-aligned bounding box, from "
        "four table lookups per corner term. Exact for axis-aligned footprints, too blurry for diagonal ones."
    ),
    "cube": (
        "Trilinear on the textures, with the mirror's cube-map lookups made without seamless filtering (each face "
        "clamped at its edges): the same work as trilinear, a different result at cube-face seams."
    ),
    "profile": (
        "Trilinear as a hardware implementation approximates it (docs/profiles.md): fixed-point weights, "
        "brilinear level blending, quantised λ. Each row also gives its error against the exact (spec) trilinear."
    ),
}
FAMILY_DOCS = {
    "gl": "docs/filters.md#the-gl-filters-opengl-46-814815-samplingsample",
    "aniso": "docs/filters.md#anisotropic-filtering-samplermax_anisotropy--1-anisotropy",
    "ewa": "docs/filters.md#ewa-samplermin_filterewa-max_anisotropy",
    "sat": "docs/filters.md#summed-area-table-samplermin_filtersat",
    "cube": "docs/cubemaps.md",
    "profile": "docs/profiles.md",
    "stochastic": "docs/filters.md#stochastic-texture-filtering-samplerstochastic-sample-seed-spp-noise",
}


def _vec(v) -> str:
    return "(" + ", ".join(f"{float(x):g}" for x in v) + ")"


def _texture_text(tex) -> str:
    chain = tex.mipmaps()
    name = f"“{tex.name}” " if getattr(tex, "name", "") else ""
    return f"{name}{tex.width}x{tex.height} texels, {tex.channels} channel(s), {chain.num_levels} mip levels"


def _quad_text(p) -> str:
    eu, ev = np.asarray(p.edge_u, float), np.asarray(p.edge_v, float)
    return f"corner {_vec(p.corner)}, {np.linalg.norm(eu):g} x {np.linalg.norm(ev):g} (edges {_vec(eu)}, {_vec(ev)})"


# What each kind of material and primitive is, in words; a kind missing here is shown by name only.
MATERIAL_TEXT = {
    "textured": lambda m: _texture_text(m.texture),
    "mirror": lambda m: f"perfect mirror, tint {_vec(m.tint)}: reflects the environment through a cube map",
    "diffuse": lambda m: f"Lambertian, albedo {_vec(m.albedo)}: lit by the environment's irradiance map",
}
PRIMITIVE_TEXT = {
    "quad": _quad_text,
    "sphere": lambda p: f"centre {_vec(p.center)}, radius {float(p.radius):g}",
    "plane": lambda p: f"through {_vec(p.point)}, normal {_vec(p.normal)}, infinite",
}


def material_rows(scene) -> list[dict]:
    """One row per material: name, kind, and what it shows (texture and size, tint, albedo)."""
    rows = []
    for name, m in scene.materials.items():
        kind = getattr(m, "kind", type(m).__name__.lower())
        rows.append({"name": name, "kind": kind, "what": MATERIAL_TEXT.get(kind, lambda _m: "")(m)})
    return rows


def primitive_rows(scene) -> list[dict]:
    """One row per primitive: index, kind, where and how big, material, uv scale."""
    rows = []
    for k, p in enumerate(scene.primitives):
        kind = type(p).__name__.lower()
        scale = getattr(getattr(p, "uv", None), "scale", (1.0, 1.0))
        tiling = f"texture repeated {float(scale[0]):g} x {float(scale[1]):g} times" if tuple(scale) != (1, 1) else ""
        geo = PRIMITIVE_TEXT.get(kind, lambda _p: "")(p)
        rows.append({"index": k, "kind": kind, "geometry": geo, "material": p.material, "uv": tiling})
    return rows


def camera_text(scene) -> str:
    """The camera in one line."""
    c = scene.camera
    w, h = c.resolution
    return (
        f"pinhole at {_vec(c.position)} looking at {_vec(c.look_at)} (up {_vec(c.up)}), vertical field of view "
        f"{float(c.fov_y):g}°, {w}x{h} pixels"
    )


def environment_text(scene) -> str:
    """The environment and background in one line."""
    env = scene.environment
    bg = scene.background
    if env is None:
        sky = "no environment (mirrors and diffuse surfaces see black)"
    else:
        src = "the procedural sky (sun and sky dome, HDR)" if env.source == "sky" else f"the image {env.source}"
        sky = f"environment: {src}, intensity {float(env.intensity):g}"
    if getattr(bg, "kind", "") == "environment":
        back = "background: the environment seen directly"
    else:
        back = f"background: flat colour {_vec(getattr(bg, 'color', (0, 0, 0)))}"
    return f"{sky}; {back}"


def scene_summary(scene) -> str:
    """The scene in one sentence, as the summary at the top of a report says it."""
    kinds: dict[str, list[str]] = {}
    for p in scene.primitives:
        kinds.setdefault(type(p).__name__.lower(), []).append(p.material)
    parts = [f"{len(v)} {k}{'s' if len(v) > 1 else ''} ({', '.join(v)})" for k, v in kinds.items()]
    textured = [n for n, m in scene.materials.items() if getattr(m, "kind", "") == "textured"]
    tex = f"; textured materials: {', '.join(textured)}" if textured else ""
    return f"“{scene.name}”: {', '.join(parts)}{tex}; {environment_text(scene)}."


def zone_plate_material(scene) -> str | None:
    """The textured material showing a zone plate: by name, else the second textured material."""
    textured = [n for n, m in scene.materials.items() if getattr(m, "kind", "") == "textured"]
    for n in textured:
        tex_name = getattr(scene.materials[n].texture, "name", "") or ""
        if "zone" in n.lower() or "zone" in tex_name.lower():
            return n
    return textured[1] if len(textured) > 1 else None


def describe_scene(scene) -> dict:
    """The scene for results.json and the page: summary, camera, environment, primitives, materials."""
    return {
        "name": scene.name,
        "summary": scene_summary(scene),
        "camera": camera_text(scene),
        "environment": environment_text(scene),
        "primitives": primitive_rows(scene),
        "materials": material_rows(scene),
    }


def _ordinal(k: int) -> str:
    return f"{k}{'th' if 10 <= k % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def _standing(rows: list[dict], key: str, best: dict, truth: str) -> str:
    ranked = sorted((r for r in rows if np.isfinite(r.get(key, np.nan))), key=lambda r: r[key])
    rank = 1 + sum(r[key] < best[key] for r in ranked)
    if rank == 1:
        return f"the lowest error against the {truth} truth of the {len(ranked)} configurations ({best[key]:.4g})"
    better = ", ".join(f"{r['name']} {r[key]:.4g}" for r in ranked[: min(rank - 1, 3)])
    more = f" and {rank - 4} more" if rank - 1 > 3 else ""
    return f"{_ordinal(rank)} of {len(ranked)} against the {truth} truth ({best[key]:.4g}; lower: {better}{more})"


def accuracy_sentences(results: list[dict]) -> dict[str, str]:
    """Per family, one sentence on where its most accurate configuration ranked in this run.

    Descriptions of filters must not claim an accuracy the run's own numbers contradict, so what a
    family's text says about accuracy is computed here from the results, never written in advance.

    Args:
        results: the run's result rows, each a dict with ``name`` (str), ``family`` (str), ``rmse``
            (float, against the box-filtered truth) and optionally ``rmse_gaussian`` (float, against
            the Gaussian-filtered truth). Non-finite errors are left out of the ranking.

    Returns:
        ``{family: sentence}`` for every family with a finite ``rmse``, e.g. "In this run, ewa: 3rd
        of 42 against the box truth (0.0311; lower: sat 0.0287, aniso16-gl 0.0302); the lowest error
        against the Gaussian truth of the 42 configurations (0.0123)."
    """
    out = {}
    for fam in dict.fromkeys(r["family"] for r in results):
        members = [r for r in results if r["family"] == fam and np.isfinite(r.get("rmse", np.nan))]
        if not members:
            continue
        best = min(members, key=lambda r: r["rmse"])
        parts = [_standing(results, "rmse", best, "box")]
        if np.isfinite(best.get("rmse_gaussian", np.nan)):
            best_g = min((r for r in members if np.isfinite(r.get("rmse_gaussian", np.nan))),
                         key=lambda r: r["rmse_gaussian"])  # fmt: skip
            parts.append((f"{best_g['name']}: " if best_g is not best else "") +
                         _standing(results, "rmse_gaussian", best_g, "Gaussian"))
        out[fam] = f"In this run, {best['name']}: " + "; ".join(parts) + "."
    return out
