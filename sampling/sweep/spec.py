"""A sweep's SPEC: the axes it crosses, read from TOML or JSON and checked before anything starts.

Keys: ``scenes`` (embedded names or scene files), ``textures`` (image files, globs, or
``procedural:NAME[:SIZE]``), ``sizes`` (``WxH``), ``filters`` (``texsim compare --filters`` names),
``derivatives`` (LOD sources) and ``repeats``. Every key but ``scenes`` may be left out. Scenes x
textures x sizes are the tasks; filters and derivatives name the configurations every task
compares against its own truth, as one ``texsim compare`` would.
"""

from __future__ import annotations

import glob
import json
import os
from dataclasses import dataclass, field

KEYS = ("scenes", "textures", "sizes", "filters", "derivatives", "repeats")
PROCEDURAL_PREFIX = "procedural:"
PROCEDURAL_SIZE = 512
"""Texels per side of a procedural texture named without a size."""
# Formats Pillow cannot identify from their header; their reader decides when the task loads them.
_NON_PILLOW = (".hdr", ".exr", ".npy")


class SpecError(ValueError):
    """A bad SPEC or axis flag; the message is one line naming the field or path."""


@dataclass(frozen=True)
class SweepSpec:
    """The axes of a sweep, as written (lists of strings; ``repeats`` an int or None for compare's default).

    Attributes:
        scenes: embedded scene names or scene files.
        textures: image files, globs or ``procedural:NAME[:SIZE]``; empty: each scene's own textures.
        sizes: ``WxH`` strings; empty: ``texsim compare``'s default size.
        filters: ``--filters`` entries, joined with commas for each task (empty: compare's default).
        derivatives: LOD sources (empty: compare's default).
        repeats: timed replays per configuration (None: compare's default).
    """

    scenes: list[str]
    textures: list[str] = field(default_factory=list)
    sizes: list[str] = field(default_factory=list)
    filters: list[str] = field(default_factory=list)
    derivatives: list[str] = field(default_factory=list)
    repeats: int | None = None


def _strings(value, key: str) -> list[str]:
    """A list of non-empty strings from a string (comma-separated) or a list of strings."""
    if isinstance(value, str):
        value = [v for v in value.split(",")]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise SpecError(f"{key}: expected a list of strings or a comma-separated string, got {value!r}")
    items = [v.strip() for v in value if v.strip()]
    if not items:
        raise SpecError(f"{key}: empty")
    return list(dict.fromkeys(items))


def spec_from_dict(data: dict, where: str = "SPEC") -> SweepSpec:
    """A :class:`SweepSpec` from a parsed SPEC file's table.

    Raises:
        SpecError: an unknown key, a missing ``scenes``, or a value of the wrong type.
    """
    if not isinstance(data, dict):
        raise SpecError(f"{where}: expected a table of keys {', '.join(KEYS)}")
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise SpecError(f"{where}: unknown key {unknown[0]!r}; valid: {', '.join(KEYS)}")
    if "scenes" not in data:
        raise SpecError(f"{where}: scenes: missing (the one key a SPEC must have)")
    repeats = data.get("repeats")
    if repeats is not None and (isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1):
        raise SpecError(f"repeats: expected an integer >= 1, got {repeats!r}")
    lists = {k: _strings(data[k], k) for k in KEYS[:-1] if k in data}
    return SweepSpec(repeats=repeats, **lists)


def load_spec(path: str) -> SweepSpec:
    """Read a SPEC file: ``.toml`` through tomllib, anything else as JSON.

    Raises:
        SpecError: naming the file when it cannot be read or parsed, or the field that is wrong.
    """
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise SpecError(f"SPEC: cannot read {path}: {exc.strerror or exc}") from None
    try:
        if path.lower().endswith(".toml"):
            try:
                import tomllib
            except ModuleNotFoundError:  # Python 3.10
                import tomli as tomllib
            data = tomllib.loads(raw.decode("utf-8"))
        else:
            data = json.loads(raw.decode("utf-8"))
    except (ValueError, UnicodeDecodeError) as exc:
        raise SpecError(f"SPEC: {path} is not valid {'TOML' if path.endswith('.toml') else 'JSON'}: {exc}") from None
    return spec_from_dict(data, f"SPEC {path}")


def with_flags(spec: SweepSpec | None, flags: dict) -> SweepSpec:
    """``spec`` with each axis a command-line flag gives (comma-separated) in place of the SPEC's."""
    data = {} if spec is None else {k: getattr(spec, k) for k in KEYS if getattr(spec, k) not in (None, [])}
    for key in KEYS:
        value = flags.get(key)
        if value is not None:
            data[key] = value
    return spec_from_dict(data, "sweep")


def expand_textures(entries: list[str], base: str = ".") -> list[str]:
    """Each entry as files (a glob expanded, sorted) or a ``procedural:`` name; checked readable.

    Raises:
        SpecError: a glob that matches nothing, a missing or unreadable file, a file that is not an
            image, an unknown procedural texture or size.
    """
    from sampling.procedural import PROCEDURALS

    out: list[str] = []
    for entry in entries:
        if entry.startswith(PROCEDURAL_PREFIX):
            name, _, size = entry[len(PROCEDURAL_PREFIX) :].partition(":")
            if name not in PROCEDURALS:
                raise SpecError(f"textures: unknown procedural texture {name!r}; valid: {', '.join(PROCEDURALS)}")
            if size and (not size.isdigit() or int(size) < 1):
                raise SpecError(f"textures: {entry!r}: the size after the name must be a positive integer")
            out.append(f"{PROCEDURAL_PREFIX}{name}:{int(size) if size else PROCEDURAL_SIZE}")
            continue
        pattern = os.path.join(base, os.path.expanduser(entry))
        matches = sorted(glob.glob(pattern)) if glob.has_magic(entry) else [pattern]
        if not matches:
            raise SpecError(f"textures: {entry!r} matches no file")
        for path in matches:
            check_image(path)
            out.append(os.path.abspath(path))
    return list(dict.fromkeys(out))


def check_image(path: str) -> None:
    """Fail with one line naming ``path`` unless it is a readable file an image reader recognises."""
    if not os.path.isfile(path):
        raise SpecError(f"textures: {path}: no such file")
    try:
        with open(path, "rb") as fh:
            fh.read(1)
    except OSError as exc:
        raise SpecError(f"textures: {path}: cannot read it: {exc.strerror or exc}") from None
    if path.lower().endswith(_NON_PILLOW):
        return
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path):
            pass  # the header only: decoding waits for the task
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise SpecError(f"textures: {path}: not a readable image ({exc})") from None
