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
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sampling.blockcomp import BLOCK_FORMATS
from sampling.cost import CacheModel, CacheStats, TexelTrace, simulate_cache
from sampling.cost.cache import simulate_rows
from sampling.cost.model import priced_model
from sampling.cost.texel_trace import SAT_ENTRY_BYTES, texel_rows
from sampling.cost.texel_trace_cube import texel_rows_cube
from sampling.cost.trace import IndexedRows
from sampling.environment.lighting import IRRADIANCE_SAMPLER
from sampling.report.replay import LookupBatch
from sampling.report.residency import flagged_tile_keys, residency_figures, residency_layout, tile_bytes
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


def _batch_lookup(batch: LookupBatch, overrides: dict, seamless: bool) -> _BatchLookup | None:
    """What the batch's shader looks up under ``overrides``; None for a batch that reads no texture."""
    request = batch.request
    material = request.material
    kind = getattr(material, "kind", None)
    environment = request.scene.environment
    buffers = request.buffer
    if kind == "textured":
        sampler = dataclasses.replace(material.sampler, **overrides)
        # The shader's lookup (materials.shade_textured), per-quad LOD aside: its stats are the trace's counts.
        same = request.precision == "float32" and not sampler.profile.per_quad_lod
        return _BatchLookup(material.texture, (sampler,), same, lambda stats: texel_rows(
            material.texture, sampler, buffers("uv"), buffers("duv_dx"), buffers("duv_dy"), device=request.device,
            lookup_stats=stats, **request.stochastic_args(sampler)))  # fmt: skip
    if environment is None or kind not in ("diffuse", *CUBE_LOOKUPS):  # the flat shaders read no texture
        return None
    light = lighting_for(environment)
    if kind == "diffuse":  # the same bilinear lookup whatever the filter: part of the frame's traffic all the same
        return _BatchLookup(light.irradiance, (IRRADIANCE_SAMPLER, light.seamless), False, lambda _: texel_rows_cube(
            light.irradiance, IRRADIANCE_SAMPLER, buffers("normal"), seamless=light.seamless, device=request.device))
    with warnings.catch_warnings():  # the replay has warned already of a filter cube maps lack
        warnings.simplefilter("ignore")
        sampler = cube_sampler(overrides)
    direction, ddx, ddy = (buffers(name) for name in CUBE_LOOKUPS[kind])
    on_seams = light.seamless and seamless
    same = request.precision == "float32" and not sampler.profile.per_quad_lod
    return _BatchLookup(light.environment, (sampler, on_seams), same, lambda stats: texel_rows_cube(
        light.environment, sampler, direction, ddx, ddy, seamless=on_seams, device=request.device, lookup_stats=stats,
        **request.stochastic_args(sampler)))  # fmt: skip


@dataclass(frozen=True)
class _BatchLookup:
    """One batch's lookups of one texture or cube map, to be traced.

    Attributes:
        source: the texture or cube map read.
        key: what, besides the source and the pixels, decides the rows (sampler, seamless).
        reports_stats: the shader's replay reports this lookup's own λ and texel counts (``Frame.lod``,
            ``Frame.texels``), which the trace can take instead of running the lookup again.
        rows: ``rows(lookup_stats or None)``: the rows per sample (the batch's pixels, in order).
    """

    source: object
    key: tuple
    reports_stats: bool
    rows: Callable[[tuple | None], IndexedRows]


def _frame_trace(batch: LookupBatch, overrides: dict, image_pixels: int,
                 seamless: bool) -> tuple[object, TexelTrace] | None:  # fmt: skip
    """(the texture or cube map read, the batch's trace, samples the image's pixels), None if it reads none."""
    lookup = _batch_lookup(batch, overrides, seamless)
    if lookup is None:
        return None
    trace = lookup.rows(None).trace()
    pixels = np.asarray(batch.request.pixels, dtype=np.int64)  # increasing: the samples stay in order
    return lookup.source, trace.rebuilt(sample=pixels[trace.sample], num_samples=image_pixels)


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


def pixel_rows(parts: list[tuple[np.ndarray, IndexedRows]], image_pixels: int) -> IndexedRows:
    """One texture's rows per pixel of the image, from batches of disjoint pixels (``(pixels, rows per sample)``).

    Nothing is reordered: each pixel's unit points at its sample's rows, the batches' rows one after another.
    """
    first = parts[0][1]
    capacities = [rows.level.shape[0] for _, rows in parts]
    if sum(capacities) >= 2**31:
        raise ValueError(f"the frame's trace of one texture would have {sum(capacities)} rows; at most 2^31 − 1")
    fields = {name: getattr(first, name) if len(parts) == 1 else np.concatenate([getattr(r, name) for _, r in parts])
              for name in ("level", "x", "y", "face", "weight")}  # fmt: skip
    start = np.zeros(image_pixels, np.int32)
    count = np.zeros(image_pixels, np.int32)
    offset = 0
    for (pixels, rows), capacity in zip(parts, capacities, strict=True):
        start[pixels] = rows.start + offset
        count[pixels] = rows.count
        offset += capacity
    return IndexedRows(**fields, start=start, count=count, level_sizes=first.level_sizes, faces=first.faces,
                       sat_entry_bytes=first.sat_entry_bytes)  # fmt: skip


@dataclass(frozen=True)
class _PricedTexture:
    """One texture's share of a frame's traffic and residency (its traced batches' rows together)."""

    stats: CacheStats | None  # None: no rows
    resident_bytes: int
    full_chain_bytes: int
    block_format: str | None
    traced: tuple[str, ...]
    untraced: tuple[str, ...]


def _price_texture(group: list, model: CacheModel, image_shape: tuple[int, int],
                   lookup_stats: tuple[np.ndarray, np.ndarray] | None) -> _PricedTexture:  # fmt: skip
    """Trace one texture's batches (``(batch, _BatchLookup)``), simulate its cache and find its tiles in one pass."""
    source = group[0][1].source
    fmt = getattr(source, "texel_format", None)
    fmt = fmt if fmt in BLOCK_FORMATS else None
    parts, traced, untraced = [], [], []
    for batch, lookup in group:
        stats = None
        if lookup_stats is not None and lookup.reports_stats:
            pixels = batch.request.pixels
            stats = tuple(np.asarray(a).reshape(-1)[pixels] for a in lookup_stats)
        try:
            rows = lookup.rows(stats)
        except NotImplementedError:
            untraced.append(batch.name)
            continue
        traced.append(batch.name)
        parts.append((np.asarray(batch.request.pixels, dtype=np.int64), rows))
    if not parts:
        return _PricedTexture(None, 0, 0, None, (), tuple(untraced))
    h, w = image_shape
    rows = pixel_rows(parts, h * w)
    layout = residency_layout(rows.level_sizes, rows.faces, rows.sat_entry_bytes, fmt, model.texel_format)
    stats, resident = None, 0
    if rows.rows:
        priced = model if fmt is None else dataclasses.replace(model, texel_format=fmt)
        sim = simulate_rows(rows, priced, image_shape=image_shape)
        stats, resident = sim.stats, tile_bytes(layout, flagged_tile_keys(layout, sim.weighted))
    return _PricedTexture(stats, resident, layout.full_chain_bytes, fmt, tuple(traced), tuple(untraced))


def _texture_groups(batches: list[LookupBatch], overrides: dict, seamless: bool,
                    model: CacheModel, image_shape: tuple[int, int]) -> list[tuple[tuple, list]]:  # fmt: skip
    """The textures a frame reads, in batch order: per texture a key of what decides its figures, and its batches."""
    reads: dict[int, list] = {}
    for batch in batches:
        lookup = _batch_lookup(batch, overrides, seamless)
        if lookup is not None:
            reads.setdefault(id(lookup.source), []).append((batch, lookup))
    return [((repr(model), image_shape, id(g[0][1].source), *((id(b.request), repr(lk.key)) for b, lk in g)), g)
            for g in reads.values()]  # fmt: skip


def _frame_figures(batches: list[LookupBatch], priced: list[_PricedTexture], model: CacheModel) -> dict:
    """The results.json cost fields of a frame from its textures' shares (see :func:`frame_traffic`)."""
    order = {b.name: k for k, b in enumerate(batches)}
    traced = tuple(sorted((n for p in priced for n in p.traced), key=order.get))
    untraced = tuple(sorted((n for p in priced for n in p.untraced), key=order.get))
    parts = [p.stats for p in priced if p.stats is not None]
    st = CacheStats.total(parts, model.line_bytes) if traced else None
    figures = dict.fromkeys(TRAFFIC_FIELDS) if st is None else dict(zip(TRAFFIC_FIELDS, (
        st.bytes_per_pixel, st.hit_rate, st.unique_texels_per_pixel), strict=True))  # fmt: skip
    out = figures if not untraced else dict.fromkeys(TRAFFIC_FIELDS)
    blocks = {p.block_format for p in priced if p.traced and p.block_format is not None}
    if blocks:  # the textures are stored in a block format (a -bc1 configuration, or --cache ...,bc1)
        out["texel_format"] = ",".join(sorted(blocks))
    out["traffic_untraced"] = list(untraced)
    out["traffic_partial"] = bool(untraced and traced)
    if out["traffic_partial"]:
        out["traffic_traced"] = {**figures, "batches": list(traced)}
    read = [p for p in priced if p.traced]
    tiles = residency_figures(sum(p.resident_bytes for p in read), sum(p.full_chain_bytes for p in read), len(read))
    out.update(tiles if not untraced else dict.fromkeys(tiles))
    if out["traffic_partial"]:
        out["traffic_traced"].update(tiles)
    return out


def frame_traffic(batches: list[LookupBatch], overrides: dict, image_shape: tuple[int, int],
                  model: CacheModel = DEFAULT_MODEL, seamless: bool = True, *,
                  lookup_stats: tuple[np.ndarray, np.ndarray] | None = None,
                  memo: dict | None = None) -> dict:  # fmt: skip
    """The results.json cost fields of one configuration.

    ``resident_mb`` and ``resident_share`` are the traced lookups' 64 KB tiles against the full
    chains (:func:`~sampling.report.residency.frame_residency`'s figures, from the same pass).
    ``dram_bytes_per_pixel``, ``cache_hit_rate`` and ``unique_texels_per_pixel`` are the whole
    frame's, or None where any batch's lookups have no texel trace, so that no plot or table shows
    an undercount. ``traffic_untraced`` lists those batches, ``traffic_partial`` is true where some
    were traced and some not, and ``traffic_traced`` then holds the traced batches' figures.

    Args:
        batches: the frame's recorded lookups.
        overrides: the configuration's sampler fields.
        image_shape: (height, width).
        model: the cache model.
        seamless: the configuration's seamless setting for cube maps.
        lookup_stats: ``(lod, texels)``, (H, W) each: the frame's λ and texel counts per pixel from
            the replay of ``batches`` under ``overrides`` (``Frame.lod``, ``Frame.texels``); the
            lookups whose shaders report them are then not run again to count their rows.
        memo: a dict the caller keeps across one report's configurations: a texture whose lookups
            (the same batches, sampler and seamless setting) were already priced under ``model`` is
            not traced again (the irradiance lookups, the same for every filter; the cube lookups of
            configurations that differ only where cube maps do not look).
    """
    image_shape = (int(image_shape[0]), int(image_shape[1]))
    priced = []
    for key, group in _texture_groups(batches, overrides, seamless, model, image_shape):
        found = memo.get(key) if memo is not None else None
        if found is None:
            # The entry keeps the group (its source and requests) alive: no id in its key is reused meanwhile.
            found = (_price_texture(group, model, image_shape, lookup_stats), group)
            if memo is not None:
                memo[key] = found
        priced.append(found[0])
    return _frame_figures(batches, priced, model)


@dataclass(frozen=True)
class TrafficJob:
    """One configuration's frame for :func:`frames_traffic` (arguments as :func:`frame_traffic`'s)."""

    batches: list[LookupBatch]
    overrides: dict
    seamless: bool = True
    lookup_stats: tuple[np.ndarray, np.ndarray] | None = None


def frames_traffic(jobs: list[TrafficJob], image_shape: tuple[int, int], model: CacheModel = DEFAULT_MODEL,
                   progress: Callable[[float], None] | None = None) -> list[dict]:  # fmt: skip
    """:func:`frame_traffic` of several configurations' frames, their textures priced on every core at once.

    Each texture of each frame (a texture the frames read under the same lookups once) is one task;
    the tasks, the largest first, go to one worker thread per core, each running its launches on
    its own thread: no thread waits on another's share of a launch, and the cache simulation reads
    its line stream once instead of once per set partition. The figures are :func:`frame_traffic`'s.

    Args:
        jobs: the frames.
        image_shape: (height, width) of every frame.
        model: the cache model.
        progress: called with the fraction of the tasks done after each.

    Returns:
        Per job, :func:`frame_traffic`'s fields.
    """
    from concurrent.futures import ThreadPoolExecutor, as_completed

    from sampling._launch import cpu_threads, launch_threads

    image_shape = (int(image_shape[0]), int(image_shape[1]))
    groups = [_texture_groups(j.batches, j.overrides, j.seamless, model, image_shape) for j in jobs]
    tasks: dict[tuple, tuple] = {}
    for job, job_groups in zip(jobs, groups, strict=True):
        for key, group in job_groups:
            tasks.setdefault(key, (group, job.lookup_stats))

    def size(task) -> int:  # the rows it will trace, as far as the render's counts tell
        group, stats = task
        if stats is None:
            return 0
        texels = np.asarray(stats[1]).reshape(-1)
        return int(sum(int(texels[b.request.pixels].sum()) for b, lk in group if lk.reports_stats))

    def price(task) -> _PricedTexture:
        with launch_threads(1):
            return _price_texture(task[0], model, image_shape, task[1])

    threads = cpu_threads()
    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="texsim-traffic")
    try:
        futures = {key: pool.submit(price, task) for key, task in sorted(tasks.items(), key=lambda kt: -size(kt[1]))}
        for done, future in enumerate(as_completed(futures.values()), 1):
            future.result()
            if progress is not None:
                progress(done / len(futures))
        priced = {key: f.result() for key, f in futures.items()}
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return [_frame_figures(job.batches, [priced[key] for key, _ in job_groups], model)
            for job, job_groups in zip(jobs, groups, strict=True)]  # fmt: skip
