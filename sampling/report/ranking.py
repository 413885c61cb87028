"""Which time ranks a report's configurations: the lookups the filter governs, apart from the rest.

A frame's texture time mixes the textured surfaces' lookups, whose cost the filter sets, with the
cube-map lookups of mirrors and the background, whose cost hardly depends on it, and the
irradiance lookups and the calls' fixed cost. The summary, the Pareto fronts and the time plots
rank by the textured surfaces' lookups (``time_s_textured``, per-round sums of those materials'
batches, so that its quartiles are those of the same rounds); the cube-map lookups are shown
apart (``time_s_cube``) and the whole frame stays in ``time_s``.
"""

from __future__ import annotations

from sampling.report.replay import LookupBatch
from sampling.report.timing import spread

RANK_WHAT = {
    "time_s_textured": "the textured surfaces' lookups (time_s_textured): the time the filter governs; the "
    "cube-map lookups of mirrors and the background (time_s_cube) are shown apart, the whole frame in time_s",
    "time_s": "the whole frame's lookups (time_s): the scene has no textured surface on screen",
}
"""What the summary, the Pareto fronts and the time plots rank configurations by, as the page states it."""


def lookup_kinds(batches: list[LookupBatch]) -> dict[str, str]:
    """Per recorded batch, what kind of lookup it makes.

    ``textured`` (a 2D texture), ``cube`` (the environment cube map: mirrors and the background) or
    ``other`` (irradiance, flat colours).
    """
    kinds = {}
    for b in batches:
        kind = getattr(b.request.material, "kind", "")
        kinds[b.name] = "textured" if kind == "textured" else "cube" if kind in ("mirror", "environment") else "other"
    return kinds


def kind_times(rounds: dict[str, list[float]], kinds: dict[str, str]) -> dict[str, float]:
    """``time_s_textured`` and ``time_s_cube`` (median, q1, q3 of the per-round sums), for the kinds present."""
    out = {}
    for kind in ("textured", "cube"):
        mine = [t for name, t in rounds.items() if kinds.get(name) == kind]
        if mine:
            total = spread([sum(r) for r in zip(*mine, strict=True)])
            out.update({f"time_s_{kind}": total.median, f"time_s_{kind}_q1": total.q1,
                        f"time_s_{kind}_q3": total.q3})  # fmt: skip
    return out
