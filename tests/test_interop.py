"""Warp arrays and DLPack arrays (torch) at the lookup boundary: read in place, results in kind.

Every lookup here is compared with the same lookup on NumPy inputs, whose results are the
reference (the kernels are checked against float64 models elsewhere): the values must be
bit-identical, the inputs must be read where they are (the checked coordinates share the caller's
memory), and the results must come back as the coordinates' kind of array.
"""

import numpy as np
import pytest
import warp as wp
from requires import unavailable

import sampling
from sampling.cost import texel_trace
from sampling.lookup.inputs import cube_inputs, texture_inputs
from sampling.procedural import checkerboard

TRILINEAR = sampling.Sampler(min_filter="linear_mipmap_linear", mag_filter="linear")


def torch_or_unavailable():
    try:
        import torch
    except ImportError as exc:
        unavailable(f"torch is not installed ({exc}); .ci/run installs its CPU build")
    return torch


@pytest.fixture(scope="module")
def texture():
    return sampling.Texture(checkerboard(8).raster(64))


@pytest.fixture(scope="module")
def cube():
    rng = np.random.default_rng(7)
    return sampling.CubeMap(rng.random((6, 16, 16, 3)).astype(np.float32))


def lookup_args(seed: int, shape=(6, 7), dim: int = 2):
    """Full-mantissa coordinates and derivatives of a minified view (λ between 1 and 3 on 64²)."""
    rng = np.random.default_rng(seed)
    coords = rng.random((*shape, dim)).astype(np.float32)
    dx = (rng.random((*shape, dim)) * 0.05 + 0.01).astype(np.float32)
    dy = (rng.random((*shape, dim)) * 0.05 + 0.01).astype(np.float32)
    return coords, dx, dy


def assert_same_stats(got, ref, as_numpy) -> None:
    for name in ("lod", "probes", "texels", "levels"):
        np.testing.assert_array_equal(as_numpy(getattr(got, name)), getattr(ref, name), err_msg=name)


def test_warp_arrays_are_read_in_place_and_give_warp_arrays(texture):
    uv, dx, dy = lookup_args(1)
    ref, ref_stats = sampling.sample(texture, TRILINEAR, uv, dx, dy, stats=True)
    w_uv, w_dx, w_dy = (wp.array(a, dtype=wp.float32, device="cpu") for a in (uv, dx, dy))
    got, stats = sampling.sample(texture, TRILINEAR, w_uv, w_dx, w_dy, stats=True)
    assert isinstance(got, wp.array) and got.device.is_cpu and got.shape == ref.shape
    np.testing.assert_array_equal(got.numpy(), ref)
    assert isinstance(stats.lod, wp.array)
    assert_same_stats(stats, ref_stats, lambda a: a.numpy())
    checked = texture_inputs(texture, w_uv, w_dx, w_dy, None, False, "float32", "cpu")
    assert np.shares_memory(checked.coords, w_uv.numpy()) and np.shares_memory(checked.dx, w_dx.numpy())


def test_warp_vector_arrays_and_prepared_lookups_keep_their_kind(texture):
    uv, dx, dy = lookup_args(2)
    ref = sampling.sample(texture, TRILINEAR, uv, dx, dy)
    vectors = [wp.array(a.reshape(-1, 2), dtype=wp.vec2f, device="cpu") for a in (uv, dx, dy)]
    got = sampling.sample(texture, TRILINEAR, *vectors)
    np.testing.assert_array_equal(got.numpy(), ref.reshape(-1, ref.shape[-1]))
    prepared = sampling.prepare(*vectors)
    for _ in range(2):  # the second lookup reuses the prepared buffers
        again = sampling.sample(texture, TRILINEAR, prepared)
        assert isinstance(again, wp.array)
        np.testing.assert_array_equal(again.numpy(), ref.reshape(-1, ref.shape[-1]))


def test_torch_tensors_are_read_in_place_and_give_tensors(texture, cube):
    torch = torch_or_unavailable()
    uv, dx, dy = lookup_args(3)
    ref, ref_stats = sampling.sample(texture, TRILINEAR, uv, dx, dy, stats=True)
    t_uv, t_dx, t_dy = (torch.from_numpy(a.copy()) for a in (uv, dx, dy))
    got, stats = sampling.sample(texture, TRILINEAR, t_uv, t_dx, t_dy, stats=True)
    assert isinstance(got, torch.Tensor) and got.device.type == "cpu" and tuple(got.shape) == ref.shape
    np.testing.assert_array_equal(got.numpy(), ref)
    assert isinstance(stats.texels, torch.Tensor)
    assert_same_stats(stats, ref_stats, lambda a: a.numpy())
    checked = texture_inputs(texture, t_uv, t_dx, t_dy, None, False, "float32", "cpu")
    assert np.shares_memory(checked.coords, t_uv.numpy())

    d, ddx, ddy = lookup_args(4, dim=3)
    ref_cube = sampling.sample_cube(cube, TRILINEAR, d - 0.5, ddx, ddy)
    t_dir = torch.from_numpy(d - 0.5)
    got_cube = sampling.sample_cube(cube, TRILINEAR, t_dir, torch.from_numpy(ddx), torch.from_numpy(ddy))
    assert isinstance(got_cube, torch.Tensor)
    np.testing.assert_array_equal(got_cube.numpy(), ref_cube)
    assert np.shares_memory(cube_inputs(t_dir, None, None, None, False, "float32", "cpu").coords, t_dir.numpy())

    prepared = sampling.prepare(t_uv, t_dx, t_dy)
    assert isinstance(sampling.sample(texture, TRILINEAR, prepared), torch.Tensor)


def test_torch_float64_and_strided_tensors_are_converted_as_numpy_would_be(texture):
    torch = torch_or_unavailable()
    uv, dx, dy = lookup_args(5)
    padded = np.zeros((*uv.shape[:-1], 4))
    padded[..., ::2] = uv
    wide = torch.from_numpy(padded)[..., ::2]  # float64 and strided: converted, as a NumPy view would be
    got = sampling.sample(texture, TRILINEAR, wide, torch.from_numpy(dx), torch.from_numpy(dy))
    np.testing.assert_array_equal(got.numpy(), sampling.sample(texture, TRILINEAR, uv, dx, dy))


def test_texel_traces_take_warp_and_torch_coordinates(texture):
    uv, dx, dy = lookup_args(6)
    ref = texel_trace(texture, TRILINEAR, uv, dx, dy)
    kinds = [lambda a: wp.array(a, dtype=wp.float32, device="cpu")]
    try:
        import torch

        kinds.append(torch.from_numpy)
    except ImportError:
        pass
    for make in kinds:
        got = texel_trace(texture, TRILINEAR, make(uv), make(dx), make(dy))
        for field in ("sample", "level", "x", "y", "weight"):
            np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), err_msg=field)


def test_a_generic_dlpack_array_is_read_and_numpy_comes_back(texture):
    uv, dx, dy = lookup_args(8)

    class Exported:  # a DLPack producer of no library texsim knows
        def __init__(self, array):
            self.array = array

        def __dlpack__(self, **kwargs):
            return self.array.__dlpack__(**kwargs)

        def __dlpack_device__(self):
            return self.array.__dlpack_device__()

    got = sampling.sample(texture, TRILINEAR, Exported(uv), Exported(dx), Exported(dy))
    assert isinstance(got, np.ndarray)
    np.testing.assert_array_equal(got, sampling.sample(texture, TRILINEAR, uv, dx, dy))


def test_bad_arrays_of_other_kinds_get_numpys_messages(texture):
    torch = torch_or_unavailable()
    uv, dx, dy = lookup_args(9)
    bad = uv.copy()
    bad[2, 3, 0] = np.nan
    with pytest.raises(ValueError, match=r"^uv: contains 1 non-finite"):
        sampling.sample(texture, TRILINEAR, torch.from_numpy(bad))
    with pytest.raises(ValueError, match=r"^duv_dx: contains 1 non-finite"):
        sampling.sample(texture, TRILINEAR, wp.array(uv, dtype=wp.float32), wp.array(bad, dtype=wp.float32),
                        wp.array(dy, dtype=wp.float32))  # fmt: skip
    with pytest.raises(ValueError, match=r"^uv: expected shape \(\.\.\., 2\)"):
        sampling.sample(texture, TRILINEAR, torch.zeros((4, 3)))
    with pytest.raises(TypeError, match=r"^uv: a Tensor that cannot be read through DLPack"):
        sampling.sample(texture, TRILINEAR, torch.zeros((4, 2), requires_grad=True))
    with pytest.raises(TypeError, match=r"^uv: expected real numbers"):
        sampling.sample(texture, TRILINEAR, torch.zeros((4, 2), dtype=torch.bool))
