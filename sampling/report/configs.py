"""Filter configurations a comparison report runs: a small record per configuration.

Every configuration is a name plus the ``Sampler`` fields it sets: the six GL filters, the two
mipmapped cubic filters (Catmull-Rom, B-spline), the three anisotropic probe schemes at 2-16x, the
Gaussian-weighted probes (Feline, EWA probes) at 16x, EWA, SAT, trilinear on a clamped cube map, and
the implementation profiles and their single knobs on trilinear. Each configuration also names the
LOD source its lookups' derivatives come from (``derivatives``: the ray caster's modes);
:func:`with_lod_sources` runs chosen configurations under several sources.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from sampling.profiles import PROFILES
from sampling.sampler import Sampler

GL_FILTERS = {
    "nearest": {"min_filter": "nearest", "mag_filter": "nearest"},
    "bilinear": {"min_filter": "linear", "mag_filter": "linear"},
    "nearest_mipmap_nearest": {"min_filter": "nearest_mipmap_nearest", "mag_filter": "nearest"},
    "linear_mipmap_nearest": {"min_filter": "linear_mipmap_nearest", "mag_filter": "linear"},
    "nearest_mipmap_linear": {"min_filter": "nearest_mipmap_linear", "mag_filter": "nearest"},
    "trilinear": {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"},
}
# 4x4 cubic taps on two mip levels (and on level 0 when magnifying): Catmull-Rom and the B-spline.
CUBIC_FILTERS = {
    "cubic": ({"min_filter": "cubic_mipmap_linear", "mag_filter": "cubic"},
              "Catmull-Rom 4x4 on two mip levels (VK_EXT_filter_cubic with mipmapMode LINEAR)"),
    "bspline": ({"min_filter": "bspline_mipmap_linear", "mag_filter": "bspline"},
                "cubic B-spline 4x4 on two mip levels (non-negative weights)"),
}  # fmt: skip
ANISO_DEGREES = (2, 4, 8, 16)
# The Gaussian-weighted probe schemes between GL's equal probes and EWA (docs/filters.md).
APPROXIMATIONS = {
    "feline16": ("feline", "Feline: Gaussian-weighted probes on the ellipse's major axis (McCormack et al. 1999)"),
    "ewa-probes16": ("ewa_probes", "EWA probes: trilinear probes with EWA's moments (after Mavridis & Papaioannou)"),
}


@dataclass(frozen=True)
class FilterConfig:
    """One filter configuration of a report.

    Attributes:
        name: unique, URL- and file-name-safe (``trilinear``, ``aniso16-gl``, ``ewa``, ...).
        family: ``gl``, ``bicubic``, ``aniso``, ``approx``, ``ewa``, ``sat``, ``cube`` or ``profile``:
            groups rows and colours.
        sampler: ``Sampler`` fields of the textured (and mirror) lookups.
        seamless: cube-map seamless filtering for mirror pixels.
        description: one line for the table.
        derivatives: the LOD source: the ray caster's derivative mode whose uv, direction and
            reflection derivatives the lookups get (``exact`` ray differentials by default).
        texel_format: None, or a block format (``"bc1"``) the scene's textures are stored in for
            this configuration: its lookups sample the decoded texels a GPU would, its error
            includes the compression's, and its traffic is priced in that format.
    """

    name: str
    family: str
    sampler: dict[str, Any] = field(default_factory=dict)
    seamless: bool = True
    description: str = ""
    derivatives: str = "exact"
    texel_format: str | None = None

    @property
    def lookups_key(self) -> str:
        """Which recorded lookups it replays: its LOD source's, over textures in its texel format."""
        return self.derivatives if self.texel_format is None else f"{self.derivatives}+{self.texel_format}"

    def make_sampler(self, **base: Any) -> Sampler:
        """A ``Sampler`` with ``base`` fields overridden by this configuration's."""
        return Sampler(**{**base, **self.sampler})


def available_configs() -> list[FilterConfig]:
    """Every configuration a report runs, in report order."""
    configs = [FilterConfig(n, "gl", s, description=f"GL {s['min_filter'].upper()}") for n, s in GL_FILTERS.items()]
    configs += [FilterConfig(n, "bicubic", s, description=text) for n, (s, text) in CUBIC_FILTERS.items()]
    trilinear = GL_FILTERS["trilinear"]
    configs += [
        FilterConfig(f"aniso{n}-{scheme}", "aniso", {**trilinear, "max_anisotropy": float(n), "anisotropy": scheme},
                     description=f"{n}x anisotropic, {scheme} probes")
        for scheme in ("gl", "vulkan", "ellipse")
        for n in ANISO_DEGREES
    ]  # fmt: skip
    configs += [
        FilterConfig(name, "approx", {**trilinear, "max_anisotropy": 16.0, "anisotropy": scheme}, description=text)
        for name, (scheme, text) in APPROXIMATIONS.items()
    ]
    configs += [
        FilterConfig("ewa", "ewa", {"min_filter": "ewa", "mag_filter": "linear", "max_anisotropy": 16.0},
                     description="elliptical weighted average (Gaussian)"),
        FilterConfig("sat", "sat", {"min_filter": "sat", "mag_filter": "linear"}, description="summed-area table box"),
    ]  # fmt: skip
    for base in ("trilinear", "aniso16-gl"):
        c = next(c for c in configs if c.name == base)
        configs.append(replace(c, name=f"{base}-bc1", texel_format="bc1",
                               description=f"{c.description}, textures in BC1 (8 bytes per 4x4 texels)"))  # fmt: skip
    configs.append(FilterConfig("cube-clamped", "cube", trilinear, seamless=False,
                                description="trilinear, cube map without seamless filtering"))  # fmt: skip
    return configs + stochastic_configs() + profile_configs(trilinear)


def stochastic_configs() -> list[FilterConfig]:
    """The stochastic filters at one estimate per pixel, stochastic LOD (one texel read per lookup).

    The report runs each further at 1 to 64 spp, white and blue noise (sampling/report/stochastic.py).
    """
    from sampling.scene.render import stochastic_fields

    return [
        FilterConfig(f"stochastic-{kind}", "stochastic", stochastic_fields(kind, f"{kind}-lod"),
                     description=f"stochastic {kind}: one texel per lookup drawn with its {kind} weight, 1 spp")
        for kind in ("bilinear", "bspline", "ewa")
    ]  # fmt: skip


# Single profile knobs on the exact path, so a report shows what each shortcut saves and loses.
KNOBS = {
    "brilinear2": ({"brilinear": 2.0}, "brilinear (factor 2): two levels only near frac(λ) = 1/2"),
    "weights8": ({"weight_bits": 8}, "bilinear weights rounded to 8 fractional bits"),
    "mipfrac8": ({"mip_fraction_bits": 8}, "mip blend fraction floored to 8 bits"),
}


def profile_configs(trilinear: dict) -> list[FilterConfig]:
    """The named implementation profiles, then single knobs, each on trilinear."""
    out = [
        FilterConfig(f"profile-{name}", "profile", {**trilinear, "profile": name},
                     description=f"trilinear as the {name} profile approximates it")
        for name in PROFILES
        if name != "spec"
    ]  # fmt: skip
    for name, (knobs, text) in KNOBS.items():
        prof = PROFILES["spec"].replace(name=name, **knobs)
        out.append(FilterConfig(f"profile-{name}", "profile", {**trilinear, "profile": prof}, description=text))
    return out


def _items(spec: str) -> list[tuple[str, str]]:
    """The non-empty entries of a comma-separated list: (as written, stripped; lower case)."""
    return [(raw.strip(), raw.strip().lower()) for raw in spec.split(",") if raw.strip()]


def select_configs(spec: str | None) -> list[FilterConfig]:
    """Configurations named by a comma-separated list (``all`` or None: every one).

    Names may be given exactly or as a family (``aniso``, ``gl``, ``profile``) or prefix (``aniso16``).

    Raises:
        ValueError: naming the unknown entry and listing the valid names.
    """
    configs = available_configs()
    if spec is None or spec.strip().lower() == "all":
        return configs
    chosen: list[FilterConfig] = []
    for raw, item in _items(spec):
        # An exact name is that configuration alone ("ewa" is not also "ewa-probes16").
        matches = [c for c in configs if c.name == item] or [
            c for c in configs if c.family == item or c.name.startswith(item + "-")
        ]
        if not matches:
            names = ", ".join(c.name for c in configs)
            raise ValueError(f"--filters: unknown filter {raw!r}; valid: all, {names}")
        chosen += [c for c in matches if c not in chosen]
    if not chosen:
        raise ValueError("--filters: no filter named")
    return chosen


DEFAULT_FILTERS = (
    *GL_FILTERS, "cubic", "aniso4-gl", "aniso8-gl", "aniso16-gl", "aniso16-vulkan", "aniso16-ellipse",
    *APPROXIMATIONS, "ewa", "sat", "stochastic-bilinear",
)
"""What a plain ``texsim compare`` runs: the configurations that answer "which filter, at what cost,
how wrong" (GL's six, cubic, the anisotropic schemes at the counts a GPU offers, Feline and EWA
probes, EWA, SAT, one stochastic filter), each under exact derivatives."""


@dataclass(frozen=True)
class Study:
    """A deeper study a comparison runs on request (``--study NAME``), beside the default set.

    Attributes:
        name: what ``--study`` takes.
        what: one line for the report's list of studies.
        configs: names of the configurations it adds to the default set.
    """

    name: str
    what: str
    configs: tuple[str, ...] = ()


def _study_list() -> list[Study]:
    names = [c.name for c in available_configs()]
    aniso = tuple(n for n in names if n.startswith("aniso") and "-bc" not in n and n not in DEFAULT_FILTERS)
    return [
        Study("perceptual", "SSIM and FLIP of every configuration against the box truth (perceptual scores)"),
        Study("lod-sources", "trilinear and aniso16-gl under 2x2-quad differences and ray cones, with λ maps "
              "against the exact ray differentials"),
        Study("stochastic", "every stochastic filter, and each at 1 to 64 spp with white and blue noise: error, "
              "bias and noise against spp", ("stochastic-bspline", "stochastic-ewa")),
        Study("bc", "trilinear and aniso16-gl over BC1-compressed textures: traffic and error",
              ("trilinear-bc1", "aniso16-gl-bc1")),
        Study("profiles", "trilinear as each implementation profile approximates it, and single profile knobs",
              tuple(n for n in names if n.startswith("profile-"))),
        Study("aniso", "every anisotropic probe scheme (gl, vulkan, ellipse) at 2, 4, 8 and 16x", aniso),
        Study("bspline", "the cubic B-spline filter beside Catmull-Rom", ("bspline",)),
        Study("cube-clamped", "trilinear on a cube map without seamless filtering", ("cube-clamped",)),
        Study("residency", "error against the texture-memory budget for trilinear, aniso16 and EWA, from every "
              "demanded tile down to the packed tails, and the MinMip feedback maps (docs/residency.md)"),
    ]  # fmt: skip


def studies() -> dict[str, Study]:
    """Every study by name, in the order the report lists them."""
    return {s.name: s for s in _study_list()}


def parse_studies(spec: str | None, every: bool = False) -> tuple[str, ...]:
    """``"bc,profiles"`` → those study names in registry order (``every``: all of them).

    Raises:
        ValueError: one line naming the unknown study and listing the valid ones.
    """
    known = studies()
    if every:
        return tuple(known)
    chosen = set()
    for raw, item in _items(spec or ""):
        if item not in known:
            raise ValueError(f"--study: unknown study {raw!r}; valid: {', '.join(known)}")
        chosen.add(item)
    return tuple(n for n in known if n in chosen)


def default_configs(chosen: tuple[str, ...] = ()) -> list[FilterConfig]:
    """The default set plus what the ``chosen`` studies add, in report order, exact derivatives."""
    known = studies()
    wanted = set(DEFAULT_FILTERS).union(*(known[n].configs for n in chosen))
    return [c for c in available_configs() if c.name in wanted]


def studies_of(configs: list[FilterConfig]) -> tuple[str, ...]:
    """The studies a list of configurations amounts to (for a library call that named none).

    The perceptual scores are always among them: a library caller gets every figure.
    """
    names = {c.name for c in configs}
    ran = ["perceptual"] + [s.name for s in _study_list() if s.configs and names & set(s.configs)]
    if any(c.derivatives != "exact" for c in configs):
        ran.append("lod-sources")
    if any(c.family == "stochastic" for c in configs):
        ran.append("stochastic")
    return tuple(n for n in studies() if n in ran)


LOD_SOURCES = {
    "exact": "exact ray differentials",
    "coarse": "2x2-quad differences (coarse)",
    "fine": "2x2-quad differences (fine)",
    "cone": "ray cone (isotropic)",
    "cone_aniso": "ray cone (anisotropic ellipse)",
}
"""The LOD sources a comparison can run, with how the report names them."""
DEFAULT_SOURCES = ("exact", "fine", "cone", "cone_aniso")
DEFAULT_SOURCE_FILTERS = ("trilinear", "aniso16-gl")
"""With no ``--derivatives``: these filters run under every default source, the others exact only."""


def parse_sources(spec: str | None) -> tuple[str, ...] | None:
    """``"exact,fine,cone"`` → the sources in that order (None or ``"default"``: None).

    Raises:
        ValueError: naming the unknown source and listing the valid ones.
    """
    if spec is None or spec.strip().lower() == "default":
        return None
    sources: list[str] = []
    for raw, item in _items(spec):
        if item not in LOD_SOURCES:
            raise ValueError(f"--derivatives: unknown LOD source {raw!r}; valid: {', '.join(LOD_SOURCES)}")
        if item not in sources:
            sources.append(item)
    if not sources:
        raise ValueError("--derivatives: no LOD source named")
    return tuple(sources)


def with_lod_sources(configs: list[FilterConfig], sources: tuple[str, ...] | None) -> list[FilterConfig]:
    """Each configuration once per LOD source, the sources of one filter next to each other.

    ``sources`` None: :data:`DEFAULT_SOURCES` for :data:`DEFAULT_SOURCE_FILTERS`, exact for the
    rest. A run under a source other than ``exact`` is named ``<filter>@<source>``.
    """
    out = []
    for c in configs:
        chosen = sources or (DEFAULT_SOURCES if c.name in DEFAULT_SOURCE_FILTERS else ("exact",))
        for src in chosen:
            if src == "exact":
                out.append(c)
            else:
                out.append(replace(c, name=f"{c.name}@{src}", derivatives=src,
                                   description=f"{c.description}; LOD from the {LOD_SOURCES[src]}"))  # fmt: skip
    return out
