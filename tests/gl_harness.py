"""Render textureGrad lookups with a real OpenGL driver (Mesa llvmpipe / softpipe) for cross-checks.

The GL side runs in a subprocess per driver: Mesa picks the Gallium driver (``GALLIUM_DRIVER``) once
per process, when the EGL display is first initialised, so a second context in the same process
gets the first driver whatever the environment says by then (measured: softpipe then "llvmpipe"
gives softpipe twice). One subprocess renders a whole batch of cases, so its start-up cost (Python,
moderngl, Mesa: ~0.3 s) is paid once per driver per test.

A case is a texture (explicit mip levels, 2D or cube, RGBA32F), GL sampler state, and a
:class:`RowMapping`: a closed-form screen-to-texture mapping written so that the fragment shader
evaluates it with exact float32 arithmetic. For pixel column ``i`` and row ``j`` of the target,
with ``X = i + 1/2 - cx``,

    coord      = origin + X * K[j] + L[j]
    d coord/dx = K[j]
    d coord/dy = X * M[j] + N[j]

with per-row coefficient vectors ``K, L, M, N`` (a small RGBA32F table read with ``texelFetch``).
Affine maps have constant rows; a perspective ground plane has per-row ``1/w`` terms. Every
coefficient is rounded to a short dyadic number and :func:`RowMapping.coordinates` checks that the
float32 evaluation equals the float64 one, so operation order, fused multiply-adds or a driver's
reassociation cannot change a coordinate: the comparison measures sampling, not rounding.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import pickle
import subprocess
import sys
from collections.abc import Sequence

import numpy as np

DRIVERS = ("llvmpipe", "softpipe")

# GL enums used below (from the GL 4.6 core headers).
GL_TEXTURE_2D = 0x0DE1
GL_TEXTURE_CUBE_MAP = 0x8513
GL_TEXTURE_CUBE_MAP_POSITIVE_X = 0x8515
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
GL_TEXTURE0 = 0x84C0
GL_RGBA32F = 0x8814
GL_RGBA = 0x1908
GL_FLOAT = 0x1406
GL_TEXTURE_MIN_FILTER = 0x2801
GL_TEXTURE_MAG_FILTER = 0x2800
GL_TEXTURE_WRAP_S = 0x2802
GL_TEXTURE_WRAP_T = 0x2803
GL_TEXTURE_WRAP_R = 0x8072
GL_TEXTURE_MIN_LOD = 0x813A
GL_TEXTURE_MAX_LOD = 0x813B
GL_TEXTURE_BASE_LEVEL = 0x813C
GL_TEXTURE_MAX_LEVEL = 0x813D
GL_TEXTURE_LOD_BIAS = 0x8501
GL_TEXTURE_BORDER_COLOR = 0x1004
GL_TEXTURE_MAX_ANISOTROPY = 0x84FE
GL_UNPACK_ALIGNMENT = 0x0CF5

FILTERS = {
    "nearest": 0x2600,
    "linear": 0x2601,
    "nearest_mipmap_nearest": 0x2700,
    "linear_mipmap_nearest": 0x2701,
    "nearest_mipmap_linear": 0x2702,
    "linear_mipmap_linear": 0x2703,
}
WRAPS = {
    "repeat": 0x2901,
    "clamp_to_edge": 0x812F,
    "clamp_to_border": 0x812D,
    "mirrored_repeat": 0x8370,
    "mirror_clamp_to_edge": 0x8743,
}


K_GRID = 2.0**-13  # ∂coord/∂x and the per-row slopes: multiples of this
L_GRID = 2.0**-14  # per-row offsets
TIE_OFFSET = 2.0**-15  # added to the origin: coordinates become odd multiples of 2^-15
# |coord| < 512 on the 2^-15 grid: at most 24 significant bits, so the shader's coordinate is exact.
# coord·W is then exact for power-of-two W <= 64 but not for 37 or 23 once |coord| >= 8: where the
# drivers form texel coordinates in float32 (softpipe under repeat) that rounding is theirs to show.
MAX_COORD = 512.0


def quantize(x: np.ndarray | float, bits: int) -> np.ndarray:
    """Round to ``bits`` significant bits (a short dyadic number), in float64."""
    x = np.asarray(x, dtype=np.float64)
    mant, exp = np.frexp(x)
    return np.ldexp(np.round(mant * 2.0**bits), exp - bits)


def to_grid(x: np.ndarray | float, step: float) -> np.ndarray:
    """Round to the nearest multiple of ``step`` (a power of two)."""
    return np.round(np.asarray(x, dtype=np.float64) / step) * step


@dataclasses.dataclass(frozen=True)
class RowMapping:
    """Closed-form mapping from target pixels to texture coordinates (see the module docstring).

    Attributes:
        width: Target width in pixels.
        height: Target height in pixels.
        cx: Integer column offset of ``X`` (``X = i + 1/2 - cx``).
        origin: Coordinate at ``X = 0`` (2 or 3 components), a multiple of 2^-15.
        rows: float64 array (height, 4, 4): per row the vectors K, L, M, N (xyz used, w = 0).
    """

    width: int
    height: int
    cx: int
    origin: tuple[float, ...]
    rows: np.ndarray

    @property
    def dims(self) -> int:
        """Number of coordinate components (2 for 2D textures, 3 for cube-map directions)."""
        return len(self.origin)

    def coordinates(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (coord, d/dx, d/dy), each float64 (height, width, dims), all float32-exact.

        Raises:
            AssertionError: if a value or an intermediate is not exactly representable in float32,
                or a coordinate is too large for ``coord * W`` to be exact (W <= 64).
        """
        n = self.dims
        X = (np.arange(self.width) + 0.5 - self.cx)[None, :, None]
        K, L, M, N = (self.rows[:, None, k, :n] for k in range(4))
        origin = np.asarray(self.origin, dtype=np.float64)
        XK, XM = X * K, X * M
        coord = origin + XK + L
        ddx = np.broadcast_to(K, coord.shape)
        ddy = XM + N
        # What the shader computes in float32, in one operation order; equality with float64 shows
        # every product and sum is exact, so any other order or fused form gives the same bits.
        f = np.float32
        coord32 = (f(origin) + X.astype(f) * K.astype(f)) + L.astype(f)
        ddy32 = X.astype(f) * M.astype(f) + N.astype(f)
        for name, a64, a32 in (("coord", coord, coord32), ("d/dy", ddy, ddy32), ("X*K", XK, XK.astype(f)),
                               ("X*M", XM, XM.astype(f)), ("rows", self.rows, self.rows.astype(f))):
            if not np.array_equal(a64, np.asarray(a32, dtype=np.float64)):
                raise AssertionError(f"mapping {name} is not exact in float32; use fewer bits")
        if np.abs(coord).max() >= MAX_COORD or np.any(np.mod(coord, 2.0**-15) != 0):
            raise AssertionError(f"coordinates must be multiples of 2^-15 below {MAX_COORD:g} in magnitude")
        return coord, np.array(ddx), ddy


def _finish(size: int, cx: int, origin: Sequence[float], rows: np.ndarray, tie_free: bool) -> RowMapping:
    rows = rows.copy()
    rows[:, 0] = to_grid(rows[:, 0], K_GRID)
    rows[:, 1] = to_grid(rows[:, 1], L_GRID)
    rows[:, 2:] = quantize(rows[:, 2:], 12)
    org = to_grid(np.asarray(origin, dtype=np.float64), L_GRID) + (TIE_OFFSET if tie_free else 0.0)
    return RowMapping(size, size, cx, tuple(float(o) for o in org), rows)


def affine_mapping(size: int, origin: Sequence[float], ddx: Sequence[float], ddy: Sequence[float],
                   *, cx: int | None = None, tie_free: bool = True) -> RowMapping:
    """A constant-derivative mapping: coord = origin + X*ddx + Y*ddy (Y = j + 1/2 - cx).

    ``ddx`` and ``ddy`` are rounded to multiples of 2^-13 and ``origin`` to 2^-14. With
    ``tie_free`` the origin moves by 2^-15 so that no sample falls exactly on a texel edge or centre
    at any level (both Mesa drivers break such ties differently from the spec in mirrored modes;
    docs/profiles.md).
    """
    cx = size // 2 if cx is None else cx
    n = len(origin)
    rows = np.zeros((size, 4, 4))
    Y = np.arange(size) + 0.5 - cx
    ddx_q, ddy_q = to_grid(ddx, K_GRID), to_grid(ddy, K_GRID)
    rows[:, 0, :n] = ddx_q
    rows[:, 1, :n] = Y[:, None] * ddy_q
    rows[:, 3, :n] = ddy_q
    return _finish(size, cx, origin, rows, tie_free)


def ground_plane_mapping(size: int, tilt_deg: float, scale: float, *, origin: Sequence[float] = (0.5, 0.5),
                         yaw: tuple[float, float] = (1.0, 0.0), focal: float = 64.0,
                         cx: int | None = None, cy: int | None = None, tie_free: bool = True) -> RowMapping:
    """A perspective view of a textured ground plane tilted by ``tilt_deg`` from facing the viewer.

    Camera at the origin looking along +z; the plane through (0, 0, 1) is rotated by θ about the x
    axis, so a screen point (x, y) = (X, Y)/focal, Y = j + 1/2 − cy (cy = size: the horizon just
    above the top row), sees plane coordinates a = x·cosθ/w, b = y/w with w = cosθ − y·sinθ.
    Texture coordinates are origin + scale·R·(a, b), R the rotation ((c, −s), (s, c)) given by
    ``yaw``. Derivatives are the analytic ones: ∂a/∂X = cosθ/(w·focal), ∂a/∂Y =
    X·cosθ·sinθ/(w²·focal²), ∂b/∂Y = cosθ/(w²·focal). The per-row factors are then rounded (slopes
    to 2^-13, offsets to 2^-14, derivative terms to 12 bits) so that the shader's float32 evaluation
    is exact; the mapping is exactly what the rounded table says.
    """
    cx = size // 2 if cx is None else cx
    cy = size if cy is None else cy
    th = math.radians(tilt_deg)
    cos_t, sin_t = math.cos(th), math.sin(th)
    c, s = yaw
    Y = (np.arange(size) + 0.5 - cy) / focal
    w = cos_t - Y * sin_t
    if np.any(w <= 0):
        raise ValueError("the horizon is inside the target; lower tilt_deg, raise focal or cy")
    ka = scale * cos_t / (w * focal)  # scale·a = X·ka
    lb = scale * Y / w  # scale·b
    ma = scale * cos_t * sin_t / (w**2 * focal**2)  # ∂(scale·a)/∂Y = X·ma
    nb = scale * cos_t / (w**2 * focal)  # ∂(scale·b)/∂Y
    rows = np.zeros((size, 4, 4))
    # (u, v) = origin + R·(X·ka, lb); d/dx = R·(ka, 0); d/dy = R·(X·ma, nb)
    rows[:, 0, 0], rows[:, 0, 1] = c * ka, s * ka
    rows[:, 1, 0], rows[:, 1, 1] = -s * lb, c * lb
    rows[:, 2, 0], rows[:, 2, 1] = c * ma, s * ma
    rows[:, 3, 0], rows[:, 3, 1] = -s * nb, c * nb
    return _finish(size, cx, origin, rows, tie_free)


@dataclasses.dataclass(frozen=True)
class PixelMapping:
    """Per-pixel float32 coordinates and derivatives, read by the shader with ``texelFetch``.

    The shader does no arithmetic on them, so both sides sample at the same float32 values however
    many mantissa bits those carry (a :class:`RowMapping` keeps them short and dyadic instead).

    Attributes:
        coord: float32 (height, width, 2): the coordinate of each target pixel (row j, column i).
        ddx: float32 (height, width, 2): its derivative along x.
        ddy: float32 (height, width, 2): along y.
    """

    coord: np.ndarray
    ddx: np.ndarray
    ddy: np.ndarray

    @property
    def width(self) -> int:
        return self.coord.shape[1]

    @property
    def height(self) -> int:
        return self.coord.shape[0]

    @property
    def dims(self) -> int:
        return self.coord.shape[2]

    def coordinates(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (coord, d/dx, d/dy), each float64 (height, width, dims), float32-exact."""
        return tuple(np.asarray(a, np.float32).astype(np.float64) for a in (self.coord, self.ddx, self.ddy))

    def table(self) -> np.ndarray:
        """The (height, 3·width, 4) RGBA32F image the shader reads: texels 3i, 3i+1, 3i+2 of row j."""
        out = np.zeros((self.height, self.width, 3, 4), np.float32)
        for k, a in enumerate((self.coord, self.ddx, self.ddy)):
            out[:, :, k, : self.dims] = a
        return out.reshape(self.height, 3 * self.width, 4)


def _off_texel_edges(s: np.ndarray, sizes: Sequence[int]) -> np.ndarray:
    """``s`` moved up by whole ulps until no s·n lands exactly on a texel edge, for n in ``sizes``.

    An edge is an integer s·n, exact or in float32 (on s or on s − floor(s)): NEAREST picks a texel
    by its floor, and drivers break such ties differently (docs/profiles.md). At |s| ~ 1e3, 1 in 256
    float32 coordinates is one.
    """
    f = np.float32
    for _ in range(64):
        fr = np.minimum((s - np.floor(s)).astype(f), f(1 - 2**-24))
        tie = np.zeros(s.shape, bool)
        for n in sizes:
            for x in (s.astype(np.float64) * n, (s * f(n)).astype(f), (fr * f(n)).astype(f)):
                tie |= x == np.floor(x)
        if not tie.any():
            return s
        s = np.where(tie, np.nextafter(s, f(np.inf)), s).astype(f)
    raise AssertionError("could not move the coordinates off texel edges")


def float32_plane_mapping(size: int, tilt_deg: float, scale: float, *, origin: Sequence[float] = (0.5, 0.5),
                          yaw: tuple[float, float] = (1.0, 0.0), focal: float = 64.0,
                          tie_free_sizes: Sequence[int] = ()) -> PixelMapping:
    """:func:`ground_plane_mapping`'s perspective plane evaluated in float32, as a shader would.

    No rounding to a short grid: coordinates use all 24 mantissa bits, so s·size and s·size − 1/2
    round in float32 on the unreduced s (|s| up to |origin| + the plane's extent), which is what
    tells a driver that reduces s first from one that does not. ``tie_free_sizes``: level sizes
    whose texel edges no coordinate may hit (:func:`_off_texel_edges`).
    """
    f = np.float32
    th = math.radians(tilt_deg)
    cos_t, sin_t, c, s = f(math.cos(th)), f(math.sin(th)), f(yaw[0]), f(yaw[1])
    X = ((np.arange(size, dtype=f) + f(0.5) - f(size // 2)) / f(focal))[None, :]
    Y = ((np.arange(size, dtype=f) + f(0.5) - f(size)) / f(focal))[:, None]
    w = cos_t - Y * sin_t
    if np.any(w <= 0):
        raise ValueError("the horizon is inside the target; lower tilt_deg or raise focal")
    sc = f(scale)
    a, b = sc * X * cos_t / w, sc * Y / w  # plane coordinates, scaled
    da_x = np.broadcast_to(sc * cos_t / (w * f(focal)), a.shape)
    da_y = sc * X * cos_t * sin_t / (w * w * f(focal))
    db_y = np.broadcast_to(sc * cos_t / (w * w * f(focal)), a.shape)
    o = np.asarray(origin, f)
    coord = np.stack([o[0] + c * a - s * b, o[1] + s * a + c * b], axis=-1)
    if tie_free_sizes:
        coord = _off_texel_edges(coord, tie_free_sizes)
    ddx = np.stack([c * da_x, s * da_x], axis=-1)
    ddy = np.stack([c * da_y - s * db_y, s * da_y + c * db_y], axis=-1)
    return PixelMapping(*(np.ascontiguousarray(v, dtype=f) for v in (coord, ddx, ddy)))


@dataclasses.dataclass(frozen=True)
class GLCase:
    """One full-screen textureGrad pass.

    Attributes:
        levels: Explicit mip levels, float32; 2D: each (h, w, 4); cube: each (6, s, s, 4), GL face order.
        mapping: Where each pixel samples (2 components for 2D, 3 for cube directions); a
            :class:`PixelMapping` for 2D textureGrad only.
        min_filter: One of :data:`FILTERS`.
        mag_filter: ``"nearest"`` or ``"linear"``.
        wrap_s: One of :data:`WRAPS` (ignored by seamless cube maps).
        wrap_t: As ``wrap_s``.
        lod_bias: GL_TEXTURE_LOD_BIAS.
        min_lod: GL_TEXTURE_MIN_LOD.
        max_lod: GL_TEXTURE_MAX_LOD.
        border_color: GL_TEXTURE_BORDER_COLOR.
        max_anisotropy: GL_TEXTURE_MAX_ANISOTROPY (1 = off).
        seamless: Enable GL_TEXTURE_CUBE_MAP_SEAMLESS (cube maps only).
        lookup: ``"grad"`` (textureGrad with the mapping's derivatives) or ``"implicit"`` (texture():
            the driver's own screen-space derivatives of the interpolated-free coordinate).
    """

    levels: tuple[np.ndarray, ...]
    mapping: RowMapping | PixelMapping
    min_filter: str = "linear_mipmap_linear"
    mag_filter: str = "linear"
    wrap_s: str = "repeat"
    wrap_t: str = "repeat"
    lod_bias: float = 0.0
    min_lod: float = -1000.0
    max_lod: float = 1000.0
    border_color: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    max_anisotropy: float = 1.0
    seamless: bool = True
    lookup: str = "grad"

    @property
    def cube(self) -> bool:
        """Whether the texture is a cube map (levels of shape (6, s, s, 4))."""
        return self.levels[0].ndim == 4


class GLUnavailableError(RuntimeError):
    """No usable EGL device / driver; the message says why (tests skip with it)."""


# ----------------------------------------------------------------------------------------------
# Parent side


def _worker_env(driver: str) -> dict[str, str]:
    env = dict(os.environ)
    env.update(EGL_PLATFORM="surfaceless", GALLIUM_DRIVER=driver, LIBGL_ALWAYS_SOFTWARE="1",
               LP_NUM_THREADS="1", MESA_SHADER_CACHE_DISABLE="false")
    return env


def _run_worker(driver: str, request: dict, timeout: float = 120.0) -> dict:
    if driver not in DRIVERS:
        raise ValueError(f"driver must be one of {DRIVERS}, got {driver!r}")
    proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--worker"], input=pickle.dumps(request),
                          capture_output=True, env=_worker_env(driver), timeout=timeout, check=False)
    if proc.returncode != 0 or not proc.stdout:
        raise GLUnavailableError(f"GL worker for {driver} failed (rc {proc.returncode}): "
                            f"{proc.stderr.decode(errors='replace').strip()[-800:]}")
    reply = pickle.loads(proc.stdout)
    if "error" in reply:
        raise GLUnavailableError(f"{driver}: {reply['error']}")
    return reply


@functools.cache
def probe(driver: str) -> str:
    """Return the GL_RENDERER string for ``driver``, or raise :class:`GLUnavailableError` with the reason."""
    reply = _run_worker(driver, {"cases": []}, timeout=60.0)
    return reply["renderer"]


def unavailable_reason(driver: str) -> str | None:
    """None when ``driver`` renders here, else a sentence saying why not (for ``pytest.skip``)."""
    try:
        probe(driver)
    except GLUnavailableError as exc:
        return f"no EGL device for Mesa {driver}: {exc}"
    except (OSError, subprocess.SubprocessError) as exc:
        return f"cannot start the GL worker for {driver}: {exc}"
    return None


def render(driver: str, cases: Sequence[GLCase]) -> list[np.ndarray]:
    """Render every case with ``driver`` in one subprocess; return float32 (height, width, 4) images.

    Image row ``j`` is target row ``j`` (gl_FragCoord.y = j + 1/2), column ``i`` likewise.
    """
    reply = _run_worker(driver, {"cases": [dataclasses.asdict(c) for c in cases]})
    return reply["images"]


# ----------------------------------------------------------------------------------------------
# Worker side (runs in the subprocess, with the driver's environment)

_VERTEX = """
#version 330
const vec2 pos[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
void main() { gl_Position = vec4(pos[gl_VertexID], 0.0, 1.0); }
"""

_FRAGMENT = """
#version 330
uniform SAMPLER tex;
uniform sampler2D rows;
uniform float cx;
uniform VEC origin;
out vec4 color;
void main() {
    int j = int(gl_FragCoord.y);
    float X = gl_FragCoord.x - cx;
    VEC K = texelFetch(rows, ivec2(0, j), 0).SW;
    VEC L = texelFetch(rows, ivec2(1, j), 0).SW;
    VEC M = texelFetch(rows, ivec2(2, j), 0).SW;
    VEC N = texelFetch(rows, ivec2(3, j), 0).SW;
    VEC coord = origin + X * K + L;
    LOOKUP
}
"""


_FRAGMENT_PIXELS = """
#version 330
uniform sampler2D tex;
uniform sampler2D pixels;
out vec4 color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec2 coord = texelFetch(pixels, ivec2(3 * p.x, p.y), 0).xy;
    vec2 dx = texelFetch(pixels, ivec2(3 * p.x + 1, p.y), 0).xy;
    vec2 dy = texelFetch(pixels, ivec2(3 * p.x + 2, p.y), 0).xy;
    color = textureGrad(tex, coord, dx, dy);
}
"""


def _fragment_source(cube: bool, lookup: str) -> str:
    if lookup == "pixels":
        return _FRAGMENT_PIXELS
    vec, sw = ("vec3", "xyz") if cube else ("vec2", "xy")
    call = {"grad": "color = textureGrad(tex, coord, K, X * M + N);",
            "implicit": "color = texture(tex, coord);"}[lookup]
    src = _FRAGMENT.replace("SAMPLER", "samplerCube" if cube else "sampler2D")
    return src.replace("VEC", vec).replace("SW", sw).replace("LOOKUP", call)


class _GL:
    """The few raw GL entry points moderngl does not expose (explicit levels, LOD state, wraps)."""

    def __init__(self) -> None:
        import ctypes

        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        u, i, f, p = ctypes.c_uint, ctypes.c_int, ctypes.c_float, ctypes.c_void_p
        sigs = {
            "glGenTextures": (i, p), "glBindTexture": (u, u), "glActiveTexture": (u,),
            "glTexImage2D": (u, i, i, i, i, i, u, u, p), "glTexParameteri": (u, u, i),
            "glTexParameterf": (u, u, f), "glTexParameterfv": (u, u, p), "glEnable": (u,),
            "glDisable": (u,), "glPixelStorei": (u, i), "glDeleteTextures": (i, p),
        }
        for name, args in sigs.items():
            addr = egl.eglGetProcAddress(name.encode())
            if not addr:
                raise RuntimeError(f"eglGetProcAddress({name}) failed")
            setattr(self, name[2:], ctypes.CFUNCTYPE(None, *args)(addr))
        self.ctypes = ctypes

    def new_texture(self, unit: int, target: int) -> int:
        name = self.ctypes.c_uint(0)
        self.GenTextures(1, self.ctypes.byref(name))
        self.ActiveTexture(GL_TEXTURE0 + unit)
        self.BindTexture(target, name.value)
        return name.value

    def image(self, target: int, level: int, data: np.ndarray) -> None:
        data = np.ascontiguousarray(data, dtype=np.float32)
        h, w = data.shape[:2]
        self.TexImage2D(target, level, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, data.ctypes.data)


def _render_case(ctx, gl: _GL, programs: dict, case: GLCase) -> np.ndarray:
    m = case.mapping
    pixels = isinstance(m, PixelMapping)
    key = (case.cube, "pixels" if pixels else case.lookup)
    if key not in programs:
        programs[key] = ctx.program(vertex_shader=_VERTEX, fragment_shader=_fragment_source(*key))
    prog = programs[key]
    target = GL_TEXTURE_CUBE_MAP if case.cube else GL_TEXTURE_2D
    names = []
    names.append(gl.new_texture(0, target))
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1)
    for level, data in enumerate(case.levels):
        if case.cube:
            for face in range(6):
                gl.image(GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, level, data[face])
        else:
            gl.image(GL_TEXTURE_2D, level, data)
    gl.TexParameteri(target, GL_TEXTURE_BASE_LEVEL, 0)
    gl.TexParameteri(target, GL_TEXTURE_MAX_LEVEL, len(case.levels) - 1)
    gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, FILTERS[case.min_filter])
    gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, FILTERS[case.mag_filter])
    for pname, wrap in ((GL_TEXTURE_WRAP_S, case.wrap_s), (GL_TEXTURE_WRAP_T, case.wrap_t),
                        (GL_TEXTURE_WRAP_R, case.wrap_t)):
        gl.TexParameteri(target, pname, WRAPS[wrap])
    gl.TexParameterf(target, GL_TEXTURE_MIN_LOD, case.min_lod)
    gl.TexParameterf(target, GL_TEXTURE_MAX_LOD, case.max_lod)
    gl.TexParameterf(target, GL_TEXTURE_LOD_BIAS, case.lod_bias)
    border = np.asarray(case.border_color, dtype=np.float32)
    gl.TexParameterfv(target, GL_TEXTURE_BORDER_COLOR, border.ctypes.data)
    if case.max_anisotropy > 1.0:
        gl.TexParameterf(target, GL_TEXTURE_MAX_ANISOTROPY, case.max_anisotropy)
    (gl.Enable if case.seamless else gl.Disable)(GL_TEXTURE_CUBE_MAP_SEAMLESS)

    # PixelMapping: a 3·width x height image of (coord, d/dx, d/dy); RowMapping: (height, 4, 4) = 4 x height
    table = m.table() if pixels else np.ascontiguousarray(m.rows.astype(np.float32))
    names.append(gl.new_texture(1, GL_TEXTURE_2D))
    gl.image(GL_TEXTURE_2D, 0, table)
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, 0)
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, FILTERS["nearest"])
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, FILTERS["nearest"])

    prog["tex"].value = 0
    if pixels:
        prog["pixels"].value = 1
    else:
        prog["rows"].value = 1
        prog["cx"].value = float(m.cx)
        prog["origin"].value = tuple(float(np.float32(o)) for o in m.origin)
    color = ctx.renderbuffer((m.width, m.height), 4, dtype="f4")
    fbo = ctx.framebuffer(color_attachments=[color])
    fbo.use()
    fbo.clear(float("nan"), float("nan"), float("nan"), float("nan"))
    vao = ctx.vertex_array(prog, [])
    vao.render(mode=ctx.TRIANGLES, vertices=3)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
    out = out.reshape(m.height, m.width, 4).copy()
    for obj in (vao, fbo, color):
        obj.release()
    arr = (gl.ctypes.c_uint * len(names))(*names)
    gl.DeleteTextures(len(names), arr)
    return out


def _mapping(fields: dict) -> RowMapping | PixelMapping:
    return PixelMapping(**fields) if "coord" in fields else RowMapping(**fields)


def _worker_main() -> int:
    request = pickle.loads(sys.stdin.buffer.read())
    try:
        import moderngl

        ctx = moderngl.create_standalone_context(backend="egl")
        renderer = ctx.info["GL_RENDERER"]
        wanted = os.environ.get("GALLIUM_DRIVER", "")
        if wanted not in renderer:
            raise RuntimeError(f"asked for {wanted}, got renderer {renderer!r}")
        gl = _GL()
    except Exception as exc:  # noqa: BLE001 - any failure here means "no GL"; the parent skips with it
        sys.stdout.buffer.write(pickle.dumps({"error": f"{type(exc).__name__}: {exc}"}))
        return 0
    programs: dict = {}
    cases = [GLCase(**{**d, "levels": tuple(d["levels"]), "mapping": _mapping(d["mapping"])})
             for d in request["cases"]]
    images = [_render_case(ctx, gl, programs, case) for case in cases]
    sys.stdout.buffer.write(pickle.dumps({"renderer": renderer, "images": images}))
    return 0


if __name__ == "__main__" and "--worker" in sys.argv:
    sys.exit(_worker_main())
