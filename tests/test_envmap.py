import numpy as np
import pytest

from sampling.environment.hdr_files import read_hdr, write_hdr
from sampling.environment.latlong import (
    LatLongMap,
    SphereMap,
    direction_to_latlong,
    direction_to_sphere,
    latlong_from_cube,
    latlong_to_direction,
    sample_latlong,
    sample_sphere,
    solid_angle_ratio,
    sphere_map_from_cube,
    sphere_to_direction,
    texel_solid_angles,
)
from sampling.environment.sky import DEFAULT_SKY, Sky, sky_cube


def cube_solid_angles_by_quadrature(size, n=64):
    """Ω per texel as ∫∫ (1 + x² + y²)^(−3/2) dx dy over the texel, by the midpoint rule (independent)."""
    e = 2.0 * np.arange(size + 1) / size - 1.0
    out = np.zeros((size, size))
    g = (np.arange(n) + 0.5) / n
    for j in range(size):
        y = e[j] + (e[j + 1] - e[j]) * g
        for i in range(size):
            x = e[i] + (e[i + 1] - e[i]) * g
            xx, yy = np.meshgrid(x, y)
            out[j, i] = np.mean((1 + xx**2 + yy**2) ** -1.5) * (e[1] - e[0]) ** 2
    return out


@pytest.mark.parametrize("size", [1, 2, 3, 16, 128, 1000])
def test_cube_solid_angles_sum_to_4pi(size):
    omega = texel_solid_angles(size)
    assert omega.shape == (6, size, size)
    assert abs(omega.sum() - 4 * np.pi) < 1e-9


def test_cube_solid_angles_match_quadrature_and_ratio_approaches_3_to_the_1_5():
    np.testing.assert_allclose(texel_solid_angles(6)[2], cube_solid_angles_by_quadrature(6), rtol=1e-3)
    ratios = [solid_angle_ratio(texel_solid_angles(s)) for s in (16, 256, 4096)]
    assert ratios[0] < ratios[1] < ratios[2] < 3**1.5
    assert abs(ratios[2] - 3**1.5) < 5e-3


@pytest.mark.parametrize("size", [(64, 32), (37, 11), 8])
def test_latlong_solid_angles(size):
    omega = texel_solid_angles(size, "latlong")
    assert abs(omega.sum() - 4 * np.pi) < 1e-9
    h = omega.shape[0]
    # ratio equator/pole row: sin((j+½)π/H) profile -> (cos0 − cos(π/H)) at the poles
    assert solid_angle_ratio(omega) > 1.0 if h > 2 else True


@pytest.mark.parametrize("size", [1, 7, 64, 255])
def test_sphere_map_solid_angles_equal_area(size):
    omega = texel_solid_angles(size, "sphere")
    assert abs(omega.sum() - 4 * np.pi) < 1e-9
    if size >= 7:
        assert abs(solid_angle_ratio(omega, min_fraction=1 - 1e-9) - 1.0) < 1e-9
        # texels inside the disc: Ω = 4 × (2/S)² exactly
        np.testing.assert_allclose(omega.max(), 16.0 / size**2, rtol=1e-10)


def test_projections_invert():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(2000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    uv, _ = direction_to_latlong(d * 3.0)
    np.testing.assert_allclose(latlong_to_direction(uv[:, 0], uv[:, 1]), d, atol=1e-12)
    st, _ = direction_to_sphere(d * 0.2)
    np.testing.assert_allclose(sphere_to_direction(st[:, 0], st[:, 1]), d, atol=1e-9)
    # the GL sphere-map formula itself
    m = 2 * np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2 + (d[:, 2] + 1) ** 2)
    np.testing.assert_allclose(st, np.stack([d[:, 0] / m + 0.5, d[:, 1] / m + 0.5], -1), atol=1e-12)
    # lat-long conventions: +Y at the top row, -Z at the centre
    np.testing.assert_allclose(direction_to_latlong(np.array([[0, 0, -1.0]]))[0], [[0.5, 0.5]])
    np.testing.assert_allclose(direction_to_latlong(np.array([[0, 1.0, 0]]))[0][0, 1], 0.0)


@pytest.mark.parametrize("project", [direction_to_latlong, direction_to_sphere])
def test_projection_derivatives_match_finite_differences(project):
    rng = np.random.default_rng(1)
    d = rng.normal(size=(500, 3))
    g = rng.normal(size=(500, 3))
    eps = 1e-6
    _, (duv,) = project(d, (g,))
    diff = project(d + eps * g)[0] - project(d - eps * g)[0]
    if project is direction_to_latlong:
        diff[:, 0] = (diff[:, 0] + 0.5) % 1.0 - 0.5  # u is periodic: the seam is no jump
    fd = diff / (2 * eps)
    np.testing.assert_allclose(duv, fd, rtol=1e-5, atol=1e-7)


def test_three_representations_agree_on_a_smooth_environment():
    cube = sky_cube(32, Sky(sun_radiance=(0, 0, 0), glow=(0, 0, 0)), supersample=2)
    ll = latlong_from_cube(cube, 256)
    sm = sphere_map_from_cube(cube, 256)
    rng = np.random.default_rng(2)
    d = rng.normal(size=(500, 3))
    d = d[d[:, 2] > -0.9]  # the sphere map's rim is its worst region
    from sampling.sample_cube import sample_cube

    ref = sample_cube(cube, None, d, lod=0.0)
    for got in (sample_latlong(ll, None, d, lod=0.0), sample_sphere(sm, None, d, lod=0.0)):
        np.testing.assert_allclose(got, ref, rtol=0.05, atol=0.02)


def test_env_lookups_zero_vector_and_bad_input():
    ll = LatLongMap(np.ones((8, 16, 3), np.float32))
    got = sample_latlong(ll, None, np.array([[0.0, 0, 0], [0, 0, 1]]))
    np.testing.assert_array_equal(got[0], 0)
    np.testing.assert_allclose(got[1], 1)
    with pytest.raises(ValueError, match="direction"):
        sample_latlong(ll, None, np.array([[np.nan, 0, 1]]))
    with pytest.raises(ValueError, match="ddir_dx"):
        sphere = SphereMap(np.ones((8, 8, 3), np.float32))
        sample_sphere(sphere, None, np.ones((2, 3)), np.ones((1, 3)), np.ones((1, 3)))
    with pytest.raises(TypeError, match="env"):
        sample_sphere(ll, None, np.ones((1, 3)))


def test_sky_is_hdr_and_smooth_at_the_horizon():
    d = np.array([[0, 1.0, 0], [1, 0.001, 0], [1, -0.001, 0], [0, -1.0, 0], DEFAULT_SKY.sun_direction])
    L = DEFAULT_SKY.radiance(d)
    assert L[4].min() > 100 * L[0].max()  # the sun
    assert np.abs(L[1] - L[2]).max() < 0.1  # no step at the horizon
    cube = sky_cube(16)
    assert cube.size == 16 and cube.channels == 3 and np.isfinite(cube.faces).all()


@pytest.mark.parametrize("suffix,channels,tol", [(".hdr", 3, 1 / 128), (".exr", 3, 0.0), (".exr", 4, 0.0)])
def test_hdr_files_round_trip(tmp_path, suffix, channels, tol):
    rng = np.random.default_rng(3)
    a = (rng.uniform(0, 1, size=(9, 13, channels)) * 10.0 ** rng.uniform(-2, 4, size=(9, 13, 1))).astype(np.float32)
    path = tmp_path / f"env{suffix}"
    write_hdr(path, a)
    b = read_hdr(path)
    assert b.shape == a.shape and b.dtype == np.float32
    # RGBE shares one 8-bit-mantissa exponent per pixel: the error is relative to its largest channel.
    assert (np.abs(b - a) <= tol * a.max(axis=-1, keepdims=True)).all()
    ll = LatLongMap(path)  # the map classes read HDR paths too
    assert ll.texture.data.shape == a.shape


def test_hdr_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.hdr"):
        read_hdr(tmp_path / "missing.hdr")
    bad = tmp_path / "bad.exr"
    bad.write_bytes(b"not an exr")
    with pytest.raises(ValueError, match="bad.exr"):
        read_hdr(bad)
    with pytest.raises(ValueError, match="suffix"):
        read_hdr(tmp_path / "x.png")
    with pytest.raises(ValueError, match="data"):
        write_hdr(tmp_path / "x.hdr", np.full((2, 2, 3), np.nan))
