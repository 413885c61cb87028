"""The report's LOD sources: λ of each source against the exact ray differentials, as maps and percentiles.

Every source renders the same rays, so λ_source − λ_exact per pixel is what the source alone
changes: textured surfaces (the texture's λ), mirrors and the background (the cube map's λ).
Diffuse pixels make no filtered lookup and have no λ. The λ compared is that of one filter run
under every source, an anisotropic one first (:data:`LOD_FILTERS`): its λ = log2(ρmax/N) depends on
both axes of the footprint, where GL's isotropic λ = log2 ρmax sees only the major one (on which
``cone`` and ``cone_aniso`` agree by construction). Without such a filter, the bilinear base
renders' isotropic λ is compared.
"""

from __future__ import annotations

import numpy as np

from sampling.report.configs import LOD_SOURCES
from sampling.report.images import Scale, false_colour
from sampling.report.sections import colour_bar, display_zoom, esc, figure, num

LOD_FILTERS = ("aniso16-gl", "trilinear")
"""The filters whose λ maps compare the sources, in order of preference."""
PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
"""Percentiles of λ_source − λ_exact the report gives, over all pixels and per material."""


def lod_maps(runs, bases: dict) -> tuple[str, dict[str, np.ndarray]]:
    """(what λ is compared, λ map per source): a preferred filter's runs under every source, else the bases'."""
    sources = list(bases)
    for name in LOD_FILTERS:
        found = {r.config.derivatives: r.lod for r in runs if r.config.name.split("@")[0] == name}
        if all(s in found for s in sources):
            return f"λ of {name}", {s: found[s] for s in sources}
    return "GL's isotropic λ (bilinear renders)", {s: b.lod for s, b in bases.items()}


def _difference(cmp, source: str) -> tuple[np.ndarray, np.ndarray]:
    exact = cmp.lod_by_source["exact"].astype(np.float64)
    diff = cmp.lod_by_source[source].astype(np.float64) - exact
    return diff, np.isfinite(diff)


def _percentiles(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {}
    return {f"p{p}": float(v) for p, v in zip(PERCENTILES, np.percentile(values, PERCENTILES), strict=True)}


def lod_source_stats(cmp) -> list[dict]:
    """Per LOD source other than exact: percentiles of λ − λ_exact, over all pixels and per material."""
    rays = cmp.base.rays
    names = cmp.base.scene.material_names
    out = []
    for source in cmp.lod_by_source:
        if source == "exact":
            continue
        diff, ok = _difference(cmp, source)
        by_material = {}
        for m in np.unique(rays.material_id):
            name = names[int(m)] if m >= 0 else "background"
            sel = ok & (rays.material_id == m)
            if sel.any():
                by_material[name] = {"pixels": int(sel.sum()), **_percentiles(diff[sel])}
        out.append({
            "source": source,
            "label": LOD_SOURCES[source],
            "pixels": int(ok.sum()),
            "mean_abs": float(np.abs(diff[ok]).mean()) if ok.any() else None,
            **_percentiles(diff[ok]),
            "by_material": by_material,
        })  # fmt: skip
    return out


def lod_source_pictures(cmp, put) -> dict:
    """The λ-difference maps, one per source other than exact, on one symmetric scale (``put`` writes a PNG)."""
    sources = [s for s in cmp.lod_by_source if s != "exact"]
    if not sources:
        return {}
    diffs = {s: _difference(cmp, s) for s in sources}
    spans = [np.percentile(np.abs(d[ok]), 99) for d, ok in diffs.values() if ok.any()]
    half = max(0.1, float(np.ceil(max(spans, default=0.0) * 10.0) / 10.0))
    scale = Scale("RdBu_r", -half, half, False, "λ − λ of the exact ray differentials (red: blurrier)")
    maps = {s: put(f"lod_source_{s}", false_colour(d, scale, mask=ok)) for s, (d, ok) in diffs.items()}
    return {"scale": scale, "maps": maps}


def lod_sources_section(report: dict, pictures: dict) -> list[str]:
    """Maps and percentiles of each LOD source's λ against the exact ray differentials."""
    stats, shown = report.get("lod_sources") or [], pictures.get("lod_sources") or {}
    if not stats or not shown:
        return []
    w, h = report["settings"]["width"], report["settings"]["height"]
    what = report["settings"]["lod_sources"]["lambda"]
    z = display_zoom(w)
    out = [
        "<section id='lod-sources'><h2>LOD sources</h2><p>Each LOD source renders the same rays with its own "
        "derivatives (docs/scenes.md): 2x2-quad differences, the isotropic ray cone, the anisotropic cone. The maps "
        f"show {esc(what)} under the source minus the same under the exact ray differentials, per pixel (grey: no "
        "filtered lookup); the table gives its percentiles over all pixels and per material. Filters run under a "
        "source are named <code>filter@source</code> in the table and plots.</p><div class='grid'>",
    ]
    bar = colour_bar(shown["scale"], w * z)
    for s in stats:
        out.append(figure(shown["maps"][s["source"]], w * z, h * z, f"{s['source']}: {s['label']}", bar))
    out.append("</div>")
    heads = "".join(f"<th>p{p}</th>" for p in PERCENTILES)
    out.append(
        "<div class='scroll'><table><thead><tr><th>source</th><th>pixels</th><th>mean |Δλ|</th>"
        f"{heads}</tr></thead><tbody>"
    )
    for s in stats:
        rows = [("all pixels", s)] + list(s.get("by_material", {}).items())
        for k, (what, row) in enumerate(rows):
            label = f"<b>{esc(s['source'])}</b>" if k == 0 else f"&nbsp;&nbsp;{esc(what)}"
            mean = num(row.get("mean_abs"), 3) if k == 0 else ""
            cells = "".join(f"<td>{num(row.get(f'p{p}'), 3)}</td>" for p in PERCENTILES)
            out.append(f"<tr><td>{label}</td><td>{row.get('pixels', '')}</td><td>{mean}</td>{cells}</tr>")
    out.append("</tbody></table></div></section>")
    return out
