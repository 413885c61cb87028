"""The benchmark workload and its peers (shared by the pytest-benchmark suite and
``bench/perf_table.py``).

Workload: a 2048x2048 RGBA float32 texture sampled over a 1920x1080 grid with three UV patterns:
``axis`` (u, v along the screen axes), ``rotated`` (smooth, rotated 20°) and ``random`` (uniform).
All use 1.5 texels per pixel (λ = log2 1.5 ≈ 0.585, so trilinear blends levels 0 and 1).
"""

from __future__ import annotations

import functools

import numpy as np

TEX_SIZE = 2048
SCREEN = (1920, 1080)
SCALE = 1.5 / TEX_SIZE  # uv per pixel
PATTERNS = ("axis", "rotated", "random")


@functools.cache
def texture_data() -> np.ndarray:
    return np.random.default_rng(0).random((TEX_SIZE, TEX_SIZE, 4), dtype=np.float32)


@functools.cache
def pattern(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(uv, duv_dx, duv_dy), each (H*W, 2) float32, for pattern ``name``."""
    w, h = SCREEN
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    angle = np.deg2rad(20.0) if name == "rotated" else 0.0
    c, s = np.cos(angle), np.sin(angle)
    if name == "random":
        uv = np.random.default_rng(1).random((h * w, 2))
    else:
        uv = np.stack([(c * x - s * y) * SCALE + 0.1, (s * x + c * y) * SCALE + 0.1], -1).reshape(-1, 2)
    dx = np.broadcast_to([c * SCALE, s * SCALE], uv.shape)
    dy = np.broadcast_to([-s * SCALE, c * SCALE], uv.shape)
    return tuple(np.ascontiguousarray(a, dtype=np.float32) for a in (uv, dx, dy))


LOD = float(np.log2(1.5))


# ---- texsim -----------------------------------------------------------------------------------


@functools.cache
def texsim_texture():
    import sampling

    tex = sampling.Texture(texture_data())
    tex.mipmaps().ensure(1)
    return tex


def texsim(filter_name: str, pat: str):
    """A callable running texsim's bilinear or trilinear lookup (textureGrad) on ``pat``."""
    import sampling

    tex = texsim_texture()
    uv, dx, dy = pattern(pat)
    if filter_name == "bilinear":
        s = sampling.Sampler(min_filter="linear", mag_filter="linear")
        return lambda: sampling.sample(tex, s, uv)
    s = sampling.Sampler(min_filter="linear_mipmap_linear")
    return lambda: sampling.sample(tex, s, uv, dx, dy)


# ---- Warp's built-in texture sampler -------------------------------------------------------------


@functools.cache
def _warp_builtin_kernel():
    import warp as wp

    @wp.kernel(enable_backward=False)
    def builtin_sample(tex: wp.Texture2D, uv: wp.array(dtype=wp.vec2f), lod: float, out: wp.array(dtype=wp.vec4f)):
        i = wp.tid()
        out[i] = wp.texture_sample(tex, uv[i], dtype=wp.vec4f, lod=lod)

    return builtin_sample


@functools.cache
def _warp_texture(mipmapped: bool):
    import warp as wp

    kw = dict(filter_mode=wp.TextureFilterMode.LINEAR, address_mode=wp.TextureAddressMode.WRAP, device="cpu")
    if mipmapped:
        kw.update(num_mip_levels=2, mip_filter_mode=wp.TextureFilterMode.LINEAR)
    return wp.Texture2D(texture_data(), **kw)


def warp_builtin(filter_name: str, pat: str):
    import warp as wp

    uv = wp.array(pattern(pat)[0], dtype=wp.vec2f, device="cpu")
    out = wp.empty(uv.shape[0], dtype=wp.vec4f, device="cpu")
    tex = _warp_texture(filter_name == "trilinear")
    lod = LOD if filter_name == "trilinear" else -1.0
    kernel = _warp_builtin_kernel()
    return lambda: wp.launch(kernel, dim=uv.shape[0], inputs=[tex, uv, lod, out], device="cpu")


# ---- NumPy ------------------------------------------------------------------------------------


def numpy_bilinear_level(level: np.ndarray, uv: np.ndarray) -> np.ndarray:
    h, w, _ = level.shape
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    a = (x - x0)[:, None]
    b = (y - y0)[:, None]
    i0 = x0.astype(np.int64) % w
    j0 = y0.astype(np.int64) % h
    i1 = (i0 + 1) % w
    j1 = (j0 + 1) % h
    top = (1 - a) * level[j0, i0] + a * level[j0, i1]
    bottom = (1 - a) * level[j1, i0] + a * level[j1, i1]
    return (1 - b) * top + b * bottom


def numpy_impl(filter_name: str, pat: str):
    uv = pattern(pat)[0]
    tex = texsim_texture()
    l0 = tex.mipmaps().level(0)
    if filter_name == "bilinear":
        return lambda: numpy_bilinear_level(l0, uv)
    l1 = tex.mipmaps().level(1)
    f = LOD - np.floor(LOD)
    return lambda: (1 - f) * numpy_bilinear_level(l0, uv) + f * numpy_bilinear_level(l1, uv)


# ---- OpenCV and PyTorch (bilinear only: neither has a mip-mapped lookup) ------------------------------


def cv2_remap(pat: str):
    import cv2

    w, h = SCREEN
    uv = pattern(pat)[0]
    map_x = np.ascontiguousarray((uv[:, 0] * TEX_SIZE - 0.5).reshape(h, w))
    map_y = np.ascontiguousarray((uv[:, 1] * TEX_SIZE - 0.5).reshape(h, w))
    img = texture_data()
    return lambda: cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)


def drjit_texture(pat: str):
    """Dr.Jit's LLVM texture (``drjit.llvm.Texture2f``): linear filter, repeat wrap, GL's texel centres."""
    import drjit as dr
    from drjit.llvm import Array2f, TensorXf, Texture2f

    tex = Texture2f(TensorXf(texture_data()), filter_mode=dr.FilterMode.Linear, wrap_mode=dr.WrapMode.Repeat)
    uv = pattern(pat)[0]
    pos = Array2f(np.ascontiguousarray(uv[:, 0]), np.ascontiguousarray(uv[:, 1]))

    def run():
        out = tex.eval(pos)
        dr.eval(out)
        dr.sync_thread()
        return out

    return run


def torch_grid_sample(pat: str):
    import torch

    w, h = SCREEN
    uv = pattern(pat)[0]
    img = torch.from_numpy(texture_data()).permute(2, 0, 1)[None].contiguous()
    # align_corners=False maps -1..1 to the outer texel edges: the same texel centres as GL
    grid = torch.from_numpy((uv * 2.0 - 1.0).reshape(1, h, w, 2))

    def run():
        with torch.no_grad():
            return torch.nn.functional.grid_sample(img, grid, mode="bilinear", padding_mode="reflection",
                                                   align_corners=False)  # fmt: skip

    return run


def peers(filter_name: str, pat: str) -> dict:
    """Every implementation of ``filter_name`` on ``pat`` that is installed: name -> callable."""
    impls = {"texsim": texsim(filter_name, pat), "warp builtin": warp_builtin(filter_name, pat),
             "numpy": numpy_impl(filter_name, pat)}  # fmt: skip
    if filter_name == "bilinear":
        try:
            impls["cv2.remap"] = cv2_remap(pat)
        except ImportError:
            pass
        try:
            impls["torch grid_sample"] = torch_grid_sample(pat)
        except ImportError:
            pass
        try:
            impls["drjit"] = drjit_texture(pat)
        except ImportError:
            pass
    return impls
