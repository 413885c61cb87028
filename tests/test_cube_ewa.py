"""EWA on cube maps against the float64 NumPy model in cube_ewa_ref (written from the formulas)."""

import numpy as np
import pytest
from cube_ewa_ref import cube_ewa_model, st_derivative
from cube_ref import cube_levels, st_derivative_fd

from sampling import Sampler
from sampling.environment.cubemap import CubeMap
from sampling.sample_cube import sample_cube


def edge_heavy_directions(rng, n):
    """A third random, a third within 10^-4..10^-1 of an edge, a third as close to a corner; random scale."""
    k = n // 3
    rand = rng.normal(size=(n - 2 * k, 3))
    near = []
    for corner in (False, True):
        eps = 10.0 ** rng.uniform(-4, -1, size=(k, 2))
        v = np.stack([np.ones(k), 1 - eps[:, 0], (1 - eps[:, 1]) if corner else rng.uniform(-0.9, 0.9, k)], -1)
        v *= rng.choice([-1.0, 1.0], size=(k, 3))
        near.append(np.stack([row[rng.permutation(3)] for row in v]))
    d = np.concatenate([rand, *near])
    return d * rng.uniform(0.2, 5, size=(n, 1))


def footprints(rng, d, lo=-7.0, hi=-2.0, max_ratio=32.0):
    """Derivatives with a long and a short axis (ratio up to max_ratio), scaled with |d|."""
    r = np.linalg.norm(d, axis=1, keepdims=True)
    major = r * 2.0 ** rng.uniform(lo, hi, size=(len(d), 1))
    ratio = 2.0 ** rng.uniform(0, np.log2(max_ratio), size=(len(d), 1))
    return rng.normal(size=d.shape) * major, rng.normal(size=d.shape) * major / ratio


def random_cube(rng, size, channels=3):
    """A random cube with box-filtered levels given explicitly in float32, and those levels in float64."""
    faces = rng.uniform(0, 1, size=(6, size, size, channels)).astype(np.float32)
    levels = [lv.astype(np.float32) for lv in cube_levels(faces)]
    return CubeMap(faces, mip_levels=levels[1:]), [lv.astype(np.float64) for lv in levels]


def test_reference_derivative_is_the_finite_difference():
    rng = np.random.default_rng(0)
    d = edge_heavy_directions(rng, 300)
    dd = rng.normal(size=d.shape)
    np.testing.assert_allclose(st_derivative(d, dd), st_derivative_fd(d, dd, eps=1e-7), rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("seamless", [True, False])
@pytest.mark.parametrize("max_aniso,max_texels", [(1.0, 4096), (8.0, 4096), (32.0, 96)])
def test_matches_float64_model(device, seamless, max_aniso, max_texels):
    rng = np.random.default_rng([int(seamless), int(max_aniso), max_texels])
    cube, levels = random_cube(rng, 16)
    d = edge_heavy_directions(rng, 240)
    ddx, ddy = footprints(rng, d, -4, 1)  # major axes ~0.5 to ~16 texels
    sampler = Sampler(min_filter="ewa", max_anisotropy=max_aniso, lod_bias=0.3, ewa_max_texels=max_texels)
    got, st = sample_cube(cube, sampler, d, ddx, ddy, seamless=seamless, stats=True, precision="float64",
                          device=device)  # fmt: skip
    want, ref = cube_ewa_model(levels, d, ddx, ddy, max_aniso=max_aniso, bias=0.3, seamless=seamless,
                               max_texels=max_texels)  # fmt: skip
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)  # measured 4.4e-16
    np.testing.assert_allclose(st.lod, ref["lod"], rtol=1e-6, atol=1e-6)  # stats.lod is float32
    for name in ("texels", "levels", "coarser", "probes"):
        np.testing.assert_array_equal(getattr(st, name), ref[name], err_msg=name)
    # the test reaches what it claims to: off-face texels, two-level blends, and (bounded) pushes
    assert ref["offface"].mean() > 0.4 and (ref["levels"] == 2).mean() > 0.25
    assert (ref["coarser"] > 0).any() == (max_texels < 4096)


def test_float32_agrees_with_float64():
    rng = np.random.default_rng(5)
    cube, _ = random_cube(rng, 32, channels=4)
    d = edge_heavy_directions(rng, 1500)
    ddx, ddy = footprints(rng, d, -5, 0)
    sampler = Sampler(min_filter="ewa", max_anisotropy=16)
    c32, s32 = sample_cube(cube, sampler, d, ddx, ddy, stats=True)
    c64, s64 = sample_cube(cube, sampler, d, ddx, ddy, stats=True, precision="float64")
    same = s32.texels == s64.texels  # an ellipse-edge or level-boundary texel may round either way
    assert same.mean() > 0.98 and (s64.lod > 0).mean() > 0.3
    np.testing.assert_allclose(c32[same], c64[same], atol=1e-5)  # measured 1.3e-6


@pytest.mark.parametrize("seamless", [True, False])
@pytest.mark.parametrize("precision,tol", [("float32", 2e-6), ("float64", 1e-12)])
def test_constant_cube_gives_the_constant(seamless, precision, tol):
    rng = np.random.default_rng(8)
    value = np.array([0.3, 1.7, 5.0, 0.25], np.float32).astype(np.float64)  # the stored texel values
    cube = CubeMap(np.broadcast_to(value, (6, 8, 8, 4)).astype(np.float32))
    d = edge_heavy_directions(rng, 600)
    ddx, ddy = footprints(rng, d, -8, 3, max_ratio=64)  # up to footprints larger than the cube
    got, st = sample_cube(cube, Sampler(min_filter="ewa", max_anisotropy=64, ewa_max_texels=64), d, ddx, ddy,
                          seamless=seamless, stats=True, precision=precision)  # fmt: skip
    np.testing.assert_allclose(got, np.broadcast_to(value, got.shape), rtol=tol)
    assert (st.coarser > 0).any() and (st.lod >= 3).any()


@pytest.mark.parametrize("seamless", [True, False])
def test_weights_are_non_negative_and_normalised(seamless):
    """By linearity, the lookup of a one-texel delta cube is that texel's total normalised weight."""
    rng = np.random.default_rng(13)
    size, n = 4, 60
    d = edge_heavy_directions(rng, n)
    ddx, ddy = footprints(rng, d, -1, 1, max_ratio=8)  # one to several texels of a 4x4 face
    # max_lod = 0: every lookup filters level 0 alone, so its weights are those of the delta texels
    sampler = Sampler(min_filter="ewa", max_anisotropy=8, max_lod=0.0)
    weights = []
    for k in range(0, 6 * size * size, 4):  # four deltas per cube, one per channel
        data = np.zeros((6 * size * size, 4), np.float32)
        data[np.arange(k, k + 4), np.arange(4)] = 1.0
        cube = CubeMap(data.reshape(6, size, size, 4))
        weights.append(sample_cube(cube, sampler, d, ddx, ddy, seamless=seamless, precision="float64"))
    weights = np.concatenate(weights, axis=1)
    _, st = sample_cube(cube, sampler, d, ddx, ddy, seamless=seamless, stats=True, precision="float64")
    assert (st.levels == 1).all() and (st.texels > 8).mean() > 0.5
    assert weights.min() >= 0.0
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=1e-12)
    assert ((weights > 0).sum(axis=1) > 1).all()


def edge_path(steps, a=0, b=2, c=1, span=0.15):
    """A great-circle arc from face +a (sign +) across its edge with face +b, away from the corners."""
    tau = np.linspace(-span, span, steps)
    p = np.zeros((steps, 3))
    p[:, a] = 1 - tau
    p[:, b] = 1 + tau
    p[:, c] = 0.31
    return p


@pytest.mark.parametrize("axes", [(0, 2, 1), (1, 0, 2), (2, 1, 0)])
def test_footprint_straddling_an_edge_is_continuous_when_seamless(axes):
    rng = np.random.default_rng(17)
    size = 16
    # each face its own level plus texel noise: a clamped EWA jumps by about 1 at every seam
    data = np.arange(6.0)[:, None, None, None] + rng.uniform(0, 0.1, size=(6, size, size, 1))
    cube = CubeMap(data.astype(np.float32))
    steps = 1201
    p = edge_path(steps, *axes)
    # a footprint of several texels, its major axis along the path (across the edge), minor along the edge
    along = np.gradient(p, axis=0)
    along /= np.linalg.norm(along, axis=1, keepdims=True)
    r = np.linalg.norm(p, axis=1, keepdims=True)
    ddx = along * r * 8.0 / size
    ddy = np.cross(p / r, along) * r * 3.0 / size
    jumps = {}
    for seamless in (True, False):
        v = sample_cube(cube, Sampler(min_filter="ewa", max_anisotropy=16), p, ddx, ddy, seamless=seamless,
                        precision="float64")[:, 0]  # fmt: skip
        jumps[seamless] = np.abs(np.diff(v))
    crossing = np.argmax(jumps[False])  # where the face changes
    smooth = np.delete(jumps[True], np.s_[crossing - 2 : crossing + 3])
    assert jumps[False][crossing] > 1.9  # the clamped seam: the two faces' levels differ by >= 2
    # seamless: where the centre changes face the weights move to the other face's grid, a small step
    # (measured 0.7-0.8% of the clamped seam); everywhere else the path is smooth
    assert jumps[True][crossing] < 0.02 * jumps[False][crossing]
    assert smooth.max() < 0.005


def test_texel_bound_is_respected_and_counted():
    rng = np.random.default_rng(23)
    cube, levels = random_cube(rng, 32)
    d = edge_heavy_directions(rng, 150)
    r = np.linalg.norm(d, axis=1, keepdims=True)
    # long thin footprints (major ~5 to ~30 texels, minor under one): a box of many texels at level 0
    ddx = rng.normal(size=d.shape) * r * 2.0 ** rng.uniform(-2, 0, size=(len(d), 1))
    ddy = rng.normal(size=d.shape) * r * 2.0**-8
    free, st_free = sample_cube(cube, Sampler(min_filter="ewa", max_anisotropy=32, ewa_max_texels=1 << 20), d, ddx,
                                ddy, stats=True, precision="float64")  # fmt: skip
    bound = 48
    sampler = Sampler(min_filter="ewa", max_anisotropy=32, ewa_max_texels=bound)
    got, st = sample_cube(cube, sampler, d, ddx, ddy, stats=True, precision="float64")
    assert (st_free.coarser == 0).all() and (st.coarser > 0).mean() > 0.5
    assert (st.texels <= st.levels * bound).all() and (st_free.texels > bound).mean() > 0.5
    assert np.all(st.lod >= np.minimum(st_free.lod + st.coarser - 1e-6, cube.num_levels - 1))
    want, ref = cube_ewa_model(levels, d, ddx, ddy, max_aniso=32, max_texels=bound)
    np.testing.assert_array_equal(st.coarser, ref["coarser"])
    np.testing.assert_allclose(got, want, atol=1e-12)


def test_zero_vector_and_bad_input():
    cube = CubeMap(np.ones((6, 4, 4, 2), np.float32))
    s = Sampler(min_filter="ewa")
    got, st = sample_cube(cube, s, np.array([[0.0, 0, 0], [0, 0, 2]]), np.full((2, 3), 0.1), np.full((2, 3), 0.1),
                          stats=True)  # fmt: skip
    np.testing.assert_array_equal(got[0], 0)
    np.testing.assert_allclose(got[1], 1, rtol=1e-6)
    assert st.texels[0] == 0 and st.probes[0] == 0 and st.texels[1] > 0 and st.probes[1] == 1
    with pytest.raises(ValueError, match="ddir_dx"):
        sample_cube(cube, s, np.ones((1, 3)))
    with pytest.raises(ValueError, match="ddir_dx"):
        sample_cube(cube, s, np.ones((1, 3)), np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="ddir_dy"):
        sample_cube(cube, s, np.ones((1, 3)), np.ones((1, 3)), np.array([[np.nan, 0, 0]]))


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_huge_footprints_stay_finite_and_bounded(precision):
    rng = np.random.default_rng(29)
    cube, _ = random_cube(rng, 8)
    d = edge_heavy_directions(rng, 30)
    ddx = rng.normal(size=d.shape) * 1e6
    ddy = rng.normal(size=d.shape) * 10.0 ** rng.uniform(-6, 6, size=(30, 1))
    got, st = sample_cube(cube, Sampler(min_filter="ewa", max_anisotropy=64, ewa_max_texels=100), d, ddx, ddy,
                          stats=True, precision=precision)  # fmt: skip
    assert np.isfinite(got).all() and (got >= 0).all() and (got <= 1).all()
    assert (st.texels <= st.levels * 100).all() and (st.lod == cube.num_levels - 1).all()
