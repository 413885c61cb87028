"""The suite's quicker-to-compile kernels (tests/conftest.py) give the same bits as Warp's own flags.

The suite compiles every kernel without Warp's raised LLVM inlining thresholds; users run Warp's
flags. Inlining must not change a result: one lookup of each kernel family, on coordinates and
derivatives that use all 24 mantissa bits, is run here and in a process with Warp's own flags.
The texel traces of GL's filters, the cubic, stochastic and cube-map filters compile without the
raised thresholds for users too (sampling/kernels/build.py), beside lookups that keep them: their
rows must not depend on which flags the lookup whose λ and texel counts they take had.
"""

import os
import pathlib
import subprocess
import sys

import numpy as np
from child_env import user_environment

import sampling
from sampling._warp import CPU_FLAGS_VARIABLE

TESTS = pathlib.Path(__file__).resolve().parent
SAMPLERS = {
    "trilinear": dict(min_filter="linear_mipmap_linear", wrap_u="mirrored_repeat", wrap_v="clamp_to_border",
                      border_color=(0.9, 0.2, 0.4, 1.0), lod_bias=0.3),
    "aniso16": dict(min_filter="linear_mipmap_linear", max_anisotropy=16.0),
    "feline": dict(min_filter="linear_mipmap_nearest", max_anisotropy=8.0, anisotropy="feline"),
    "ewa": dict(min_filter="ewa", max_anisotropy=16.0, wrap_u="clamp_to_edge"),
    "cubic": dict(min_filter="cubic_mipmap_linear", mag_filter="cubic"),
    "stochastic": dict(min_filter="linear_mipmap_linear", stochastic="bilinear"),
}


def lookups() -> dict[str, np.ndarray]:
    """Every family's result (float32, and float64 for trilinear), and a seamless trilinear cube lookup."""
    rng = np.random.default_rng(2024)
    texture = sampling.Texture(rng.random((37, 23, 3)).astype(np.float32))
    n = 300
    uv = (rng.random((n, 2)) * 3 - 1).astype(np.float32)
    scale = np.exp2(rng.uniform(-3, 5, (n, 1))) / 32
    dx = (rng.normal(size=(n, 2)) * scale).astype(np.float32)
    dy = (dx[:, ::-1] * [1, -1] / np.exp2(rng.uniform(0, 4, (n, 1)))).astype(np.float32)
    out = {}
    for name, kw in SAMPLERS.items():
        extra = dict(seed=3, spp=2) if "stochastic" in kw else {}
        out[name] = sampling.sample(texture, sampling.Sampler(**kw), uv, dx, dy, stats=True, **extra)[0]
    out["trilinear64"] = sampling.sample(texture, sampling.Sampler(**SAMPLERS["trilinear"]), uv, dx, dy, stats=True,
                                         precision="float64")[0]  # fmt: skip
    cube = sampling.CubeMap(rng.random((6, 8, 8, 3)).astype(np.float32))
    d = rng.normal(size=(n, 3)).astype(np.float32)
    ddx, ddy = ((rng.normal(size=(n, 3)) * 0.05).astype(np.float32) for _ in range(2))
    out["cube"] = sampling.sample_cube(cube, sampling.Sampler(), d, ddx, ddy, seamless=True, stats=True)[0]
    traces = {f"trace_{name}": sampling.texel_trace(texture, sampling.Sampler(**SAMPLERS[name]), uv, dx, dy,
                                                    **(dict(seed=3, spp=2) if name == "stochastic" else {}))
              for name in ("trilinear", "cubic", "stochastic")}  # fmt: skip
    for name, kw in (("cube", {}), ("cube_aniso16", SAMPLERS["aniso16"])):
        traces[f"trace_{name}"] = sampling.texel_trace_cube(cube, sampling.Sampler(**kw), d, ddx, ddy, seamless=True)
    for name, trace in traces.items():
        out[name] = np.stack([trace.sample, trace.level, trace.x, trace.y, trace.face]).astype(np.int64)
        out[name + "_weight"] = trace.weight
    return out


def test_warp_flags_give_the_same_bits(tmp_path):
    here = lookups()
    script = f"import sys; sys.path.insert(0, {str(TESTS)!r}); import numpy as np, test_kernel_flags as t; " \
             f"np.savez({str(tmp_path / 'warp.npz')!r}, **t.lookups())"
    env = user_environment(**{CPU_FLAGS_VARIABLE: ""})  # empty: Warp's own flags
    proc = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=900,
                          check=False)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    there = np.load(tmp_path / "warp.npz")
    assert set(there.files) == set(here)
    for name, got in here.items():
        assert np.isfinite(got).all(), name
        np.testing.assert_array_equal(got, there[name], err_msg=f"{name}: {os.environ.get(CPU_FLAGS_VARIABLE)!r}")
