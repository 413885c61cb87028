"""From a SPEC to the sweep's tasks, every axis checked on the client before any task starts."""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass

from sampling.sweep.spec import PROCEDURAL_PREFIX, SpecError, SweepSpec, expand_textures
from sampling.sweep.tasks import Task, file_digest


@dataclass(frozen=True)
class TaskOptions:
    """The compare options every task of a sweep shares (``texsim compare``'s flags of the same names)."""

    truth_strata: int = 64
    cache: str = "32K,128,2,tiled,rgba8"
    device: str = "cpu"
    truth_cache: bool = True


def _field(exc: Exception, key: str) -> str:
    """A compare error's message with the sweep's field name in place of compare's flag."""
    text = str(exc)
    for flag in ("--filters: ", "--derivatives: ", "--size: ", "--scene: "):
        text = text.removeprefix(flag)
    return f"{key}: {text}"


def _scene_source(entry: str) -> tuple[str, str]:
    """(what a worker loads, digest of a scene file's bytes or "" for an embedded scene)."""
    from sampling.scene import SceneError
    from sampling.scene.loader import EMBEDDED_SCENES
    from sampling.scene.render import resolve_scene

    source = entry if entry in EMBEDDED_SCENES else os.path.abspath(os.path.expanduser(entry))
    try:
        resolve_scene(source)
    except (SceneError, OSError, ValueError) as exc:
        raise SpecError(f"scenes: {exc}") from None
    return source, ("" if source == entry else file_digest(source))


def _size(entry: str) -> tuple[int, int]:
    from sampling.cli import UsageError
    from sampling.commands.render import parse_size

    try:
        return parse_size(entry)
    except UsageError as exc:
        raise SpecError(_field(exc, "sizes")) from None


def _configs(filters: str, derivatives: str) -> tuple[str, ...]:
    from sampling.report import select_configs
    from sampling.report.configs import parse_sources, with_lod_sources

    try:
        chosen = select_configs(filters)
    except ValueError as exc:
        raise SpecError(_field(exc, "filters")) from None
    try:
        sources = parse_sources(derivatives)
    except ValueError as exc:
        raise SpecError(_field(exc, "derivatives")) from None
    return tuple(c.name for c in with_lod_sources(chosen, sources))


def compare_default(option: str):
    """``texsim compare``'s default value of ``option`` (its parser's own, so the two never differ)."""
    from sampling.cli import build_parser

    args = build_parser().parse_args(["compare"])
    if option == "repeats" and args.repeats is None:
        from sampling.report.runner import DEFAULT_REPEATS

        return DEFAULT_REPEATS
    return getattr(args, option)


def build_tasks(spec: SweepSpec, options: TaskOptions) -> list[Task]:
    """Every scene x texture x size of ``spec`` as a task, in that order.

    Raises:
        SpecError: one line naming the field or path that is wrong (nothing has started).
    """
    if options.truth_strata < 16:
        raise SpecError(f"--truth-strata: must be >= 16, got {options.truth_strata}")
    from sampling.cost import CacheModel

    try:
        CacheModel.parse(options.cache)
    except ValueError as exc:
        raise SpecError(f"--cache: {str(exc).removeprefix('spec: ')}") from None
    filters = ",".join(spec.filters) if spec.filters else compare_default("filters")
    derivatives = ",".join(spec.derivatives) if spec.derivatives else compare_default("derivatives")
    configs = _configs(filters, derivatives)
    repeats = spec.repeats if spec.repeats is not None else compare_default("repeats")
    scenes = [_scene_source(s) for s in spec.scenes]
    sizes = [_size(s) for s in (spec.sizes or [compare_default("size")])]
    textures: list[tuple[str | None, str]] = [(None, "")]
    if spec.textures:
        entries = expand_textures(spec.textures)
        textures = [(t, "" if t.startswith(PROCEDURAL_PREFIX) else file_digest(t)) for t in entries]
    tasks = []
    for (scene, scene_digest), (texture, texture_digest), (w, h) in itertools.product(scenes, textures, sizes):
        tasks.append(Task(scene, texture, w, h, filters, derivatives, configs, repeats, options.truth_strata,
                          options.cache, options.device, options.truth_cache,
                          fingerprint=f"{scene_digest}:{texture_digest}"))  # fmt: skip
    return tasks
