"""The memory traffic of a frame: the texel traces of a render's lookups through the cache model.

Every batch whose shader samples a texture is traced: textured materials (``sample``), mirrors and
the environment background (``sample_cube`` on the environment's cube map, with the cube
lookups' sampler and seamless setting) and diffuse materials (the irradiance map's bilinear
lookup). The traces of one texture or cube map, whichever batches read it, go through one cache
(their pixels merged in raster order); each texture has its own.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

import numpy as np

from sampling.blockcomp import BLOCK_FORMATS
from sampling.cost import CacheModel, CacheStats, TexelTrace, simulate_cache, texel_trace, texel_trace_cube
from sampling.cost.model import priced_model
from sampling.cost.texel_trace import SAT_ENTRY_BYTES
from sampling.environment.lighting import IRRADIANCE_SAMPLER
from sampling.report.replay import LookupBatch
from sampling.report.residency import frame_residency
from sampling.scene.environment_shading import cube_sampler, lighting_for

# The model texsim compare reports under: Hakura & Gupta's 32 KB 2-way cache of 128-byte lines over
# a tiled rgba8 layout, pixels in 8x8 tiles of 2x2 quads, one cache.
DEFAULT_MODEL = CacheModel()
DEFAULT_ORDER = "tiles"
# The ray buffers each cube-map shader passes to sample_cube (sampling/scene/environment_shading.py):
# direction, its x and y differentials.
CUBE_LOOKUPS = {"mirror": ("reflected", "drefl_dx", "drefl_dy"), "environment": ("direction", "ddir_dx", "ddir_dy")}
_TRACE_ROWS = ("sample", "level", "x", "y", "face", "weight")
TRAFFIC_FIELDS = ("dram_bytes_per_pixel", "cache_hit_rate", "unique_texels_per_pixel")


def model_label(model: dict) -> str:
    """A cache model's parameters (``CacheModel.as_dict()``) in a few words, for a plot's axis."""
    size = "unbounded" if model["size_bytes"] is None else f"{model['size_bytes'] / 1024:g} KB {model['ways']}-way"
    return f"{size}, {model['line_bytes']} B lines, {model['layout']} {model['texel_format']}"


def check_priced_models(model: CacheModel, configs) -> None:
    """Check, before any work, that ``model`` can price every configuration's traces.

    A configuration's block format (``texel_format``) and a summed-area table's wider entries change
    the unit the model addresses; a line narrower than that unit cannot hold one.

    Raises:
        ValueError: naming the first configuration that cannot be priced, and why.
    """
    for config in configs:
        try:
            fmt = config.texel_format
            priced = model if fmt is None else dataclasses.replace(model, texel_format=fmt)
            if config.sampler.get("min_filter") == "sat":
                priced_model(priced, SAT_ENTRY_BYTES)
        except ValueError as exc:
            raise ValueError(f"{exc}, which the {config.name} configuration needs") from None


def _frame_trace(batch: LookupBatch, overrides: dict, image_pixels: int,
                 seamless: bool) -> tuple[object, TexelTrace] | None:  # fmt: skip
    """(the texture or cube map read, the batch's trace, samples the image's pixels), None if it reads none."""
    request = batch.request
    material = request.material
    kind = getattr(material, "kind", None)
    environment = request.scene.environment
    if kind == "textured":
        sampler = dataclasses.replace(material.sampler, **overrides)
        source, trace = material.texture, texel_trace(material.texture, sampler, request.buffer("uv"),
                                                      request.buffer("duv_dx"), request.buffer("duv_dy"),
                                                      device=request.device)  # fmt: skip
    elif environment is None or kind not in ("diffuse", *CUBE_LOOKUPS):  # the flat shaders read no texture
        return None
    elif kind == "diffuse":  # the same bilinear lookup whatever the filter: part of the frame's traffic all the same
        light = lighting_for(environment)
        source, trace = light.irradiance, texel_trace_cube(light.irradiance, IRRADIANCE_SAMPLER,
                                                           request.buffer("normal"), seamless=light.seamless,
                                                           device=request.device)  # fmt: skip
    else:
        light = lighting_for(environment)
        with warnings.catch_warnings():  # the replay has warned already of a filter cube maps lack
            warnings.simplefilter("ignore")
            sampler = cube_sampler(overrides)
        direction, ddx, ddy = (request.buffer(name) for name in CUBE_LOOKUPS[kind])
        source, trace = light.environment, texel_trace_cube(light.environment, sampler, direction, ddx, ddy,
                                                            seamless=light.seamless and seamless,
                                                            device=request.device)  # fmt: skip
    pixels = np.asarray(batch.request.pixels, dtype=np.int64)  # increasing: the samples stay in order
    return source, trace.rebuilt(sample=pixels[trace.sample], num_samples=image_pixels)


def frame_trace(batch: LookupBatch, overrides: dict, image_pixels: int, seamless: bool = True) -> TexelTrace | None:
    """The trace of one batch's lookups under ``overrides``, its samples the image's pixels.

    None for a batch that reads no texture (flat shaders, a color background).

    Raises:
        NotImplementedError: where the lookups the batch makes have no texel trace.
    """
    traced = _frame_trace(batch, overrides, image_pixels, seamless)
    return None if traced is None else traced[1]


def merge_traces(traces: list[TexelTrace]) -> TexelTrace:
    """One texture's traces from batches of disjoint pixels as one trace, pixels in order."""
    if len(traces) == 1:
        return traces[0]
    # The stable sort of the concatenated rows by sample, in O(rows): each trace's rows go to their
    # sample's slot after the rows earlier traces put there (each trace's samples are in order).
    n = traces[0].num_samples
    counts = [np.bincount(t.sample, minlength=n) for t in traces]
    filled = np.concatenate([[0], np.cumsum(sum(counts))[:-1]]).astype(np.int64)  # each sample's next free row
    total = sum(t.rows for t in traces)
    fields = {name: np.empty(total, dtype=getattr(traces[0], name).dtype) for name in _TRACE_ROWS}
    for t, count in zip(traces, counts, strict=True):
        first = np.concatenate([[0], np.cumsum(count)[:-1]])  # each sample's first row in t
        dest = filled[t.sample] + (np.arange(t.rows) - first[t.sample])
        for name in _TRACE_ROWS:
            fields[name][dest] = getattr(t, name)
        filled += count
    return traces[0].rebuilt(**fields)


@dataclass(frozen=True)
class FrameCost:
    """A frame's memory traffic, and which batches' lookups it leaves out.

    Attributes:
        stats: the traced batches' traffic over the whole image (None: nothing was traced).
        traced: names of the batches whose lookups it counts.
        untraced: names of the batches that read a texture through lookups without a texel trace
            (their traffic is missing from ``stats``).
    """

    stats: CacheStats | None
    traced: tuple[str, ...]
    untraced: tuple[str, ...]


@dataclass(frozen=True)
class FrameTraces:
    """A frame's texel traces, one per texture or cube map read (its batches' rows merged).

    Attributes:
        traces: one trace per texture read, samples the image's pixels.
        traced: names of the batches whose lookups they hold.
        untraced: names of the batches that read a texture through lookups without a texel trace.
        formats: per trace, the block format its texture is stored in (``"bc1"``), or None for an
            uncompressed one, which is priced in the cache model's texel format.
    """

    traces: tuple[TexelTrace, ...]
    traced: tuple[str, ...]
    untraced: tuple[str, ...]
    formats: tuple[str | None, ...]

    def cost(self, model: CacheModel, image_shape: tuple[int, int], order: str = DEFAULT_ORDER,
             caches: int = 1) -> FrameCost:  # fmt: skip
        """The traced lookups' traffic, each texture through its own ``model`` caches.

        A block-compressed texture is priced in its own format, the others in ``model``'s.
        """
        parts = [simulate_cache(t, model if fmt is None else dataclasses.replace(model, texel_format=fmt),
                                image_shape=image_shape, order=order, caches=caches)
                 for t, fmt in zip(self.traces, self.formats, strict=True) if t.rows]  # fmt: skip
        stats = CacheStats.total(parts, model.line_bytes) if self.traced else None
        return FrameCost(stats, self.traced, self.untraced)


def frame_traces(batches: list[LookupBatch], overrides: dict, image_pixels: int, seamless: bool = True,
                 kinds: tuple[str, ...] | None = None) -> FrameTraces:  # fmt: skip
    """Every batch's trace under ``overrides``, merged per texture; ``kinds``: only those material kinds.

    A batch whose lookups have no texel trace is listed in ``untraced``.
    """
    by_texture: dict[int, list[TexelTrace]] = {}
    formats: dict[int, str | None] = {}
    traced, untraced = [], []
    for batch in batches:
        if kinds is not None and getattr(batch.request.material, "kind", None) not in kinds:
            continue
        try:
            found = _frame_trace(batch, overrides, image_pixels, seamless)
        except NotImplementedError:
            untraced.append(batch.name)
            continue
        if found is not None:
            traced.append(batch.name)
            by_texture.setdefault(id(found[0]), []).append(found[1])
            fmt = getattr(found[0], "texel_format", None)
            formats[id(found[0])] = fmt if fmt in BLOCK_FORMATS else None
    return FrameTraces(tuple(merge_traces(ts) for ts in by_texture.values()), tuple(traced), tuple(untraced),
                       tuple(formats[k] for k in by_texture))  # fmt: skip


def frame_cost_parts(batches: list[LookupBatch], overrides: dict, image_shape: tuple[int, int],
                     model: CacheModel = DEFAULT_MODEL, order: str = DEFAULT_ORDER, caches: int = 1,
                     seamless: bool = True) -> FrameCost:  # fmt: skip
    """DRAM traffic of every traced lookup of a frame, each texture through its own ``model`` caches.

    A batch whose lookups have no texel trace is listed in ``untraced``, not counted.
    """
    traces = frame_traces(batches, overrides, image_shape[0] * image_shape[1], seamless)
    return traces.cost(model, image_shape, order, caches)


def frame_cost(batches: list[LookupBatch], overrides: dict, image_shape: tuple[int, int],
               model: CacheModel = DEFAULT_MODEL, order: str = DEFAULT_ORDER, caches: int = 1,
               seamless: bool = True) -> CacheStats:  # fmt: skip
    """DRAM traffic of every texture lookup of a frame, each texture through its own ``model`` caches.

    Raises:
        NotImplementedError: naming the batches whose lookups have no texel trace.
    """
    cost = frame_cost_parts(batches, overrides, image_shape, model, order, caches, seamless)
    if cost.untraced:
        raise NotImplementedError(f"no texel trace of the lookups of {', '.join(cost.untraced)} under {overrides}")
    return cost.stats if cost.stats is not None else CacheStats.total([], model.line_bytes)


def frame_traffic(batches: list[LookupBatch], overrides: dict, image_shape: tuple[int, int],
                  model: CacheModel = DEFAULT_MODEL, seamless: bool = True) -> dict:  # fmt: skip
    """The results.json cost fields of one configuration.

    ``resident_mb`` and ``resident_share`` are the traced lookups' 64 KB tiles against the full
    chains (:func:`~sampling.report.residency.frame_residency`).
    ``dram_bytes_per_pixel``, ``cache_hit_rate`` and ``unique_texels_per_pixel`` are the whole
    frame's, or None where any batch's lookups have no texel trace, so that no plot or table shows
    an undercount. ``traffic_untraced`` lists those batches, ``traffic_partial`` is true where some
    were traced and some not, and ``traffic_traced`` then holds the traced batches' figures.
    """
    traces = frame_traces(batches, overrides, image_shape[0] * image_shape[1], seamless)
    cost = traces.cost(model, image_shape)
    st = cost.stats
    figures = dict.fromkeys(TRAFFIC_FIELDS) if st is None else dict(zip(TRAFFIC_FIELDS, (
        st.bytes_per_pixel, st.hit_rate, st.unique_texels_per_pixel), strict=True))  # fmt: skip
    out = figures if not cost.untraced else dict.fromkeys(TRAFFIC_FIELDS)
    blocks = {fmt for fmt in traces.formats if fmt is not None}
    if blocks:  # the textures are stored in a block format (a -bc1 configuration, or --cache ...,bc1)
        out["texel_format"] = ",".join(sorted(blocks))
    out["traffic_untraced"] = list(cost.untraced)
    out["traffic_partial"] = bool(cost.untraced and cost.traced)
    if out["traffic_partial"]:
        out["traffic_traced"] = {**figures, "batches": list(cost.traced)}
    tiles = frame_residency(traces, model.texel_format)  # the same traces' tiles (docs/residency.md)
    out.update(tiles if not cost.untraced else dict.fromkeys(tiles))
    if out["traffic_partial"]:
        out["traffic_traced"].update(tiles)
    return out
