import numpy as np
import pytest

from sampling.environment.cube_faces import cube_texel_directions
from sampling.environment.cubemap import CubeMap, cube_from_function
from sampling.environment.irradiance import irradiance_brute, irradiance_map, sh9, sh_irradiance
from sampling.environment.latlong import texel_solid_angles

RNG = np.random.default_rng(50)


def fibonacci_normals(n):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def brute_reference(faces, normals):
    """float64 NumPy E(n) = Σ max(0, d·n) L(d) Ω(d), written from the definition."""
    s = faces.shape[1]
    d = cube_texel_directions(s).reshape(-1, 3)
    w = texel_solid_angles(s).reshape(-1)
    L = faces.reshape(-1, faces.shape[-1]).astype(np.float64)
    cos = np.maximum(0.0, normals @ d.T)
    return (cos * w) @ L


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_brute_force_matches_numpy_reference(device, precision):
    faces = RNG.uniform(0, 3, size=(6, 8, 8, 3)).astype(np.float32)
    n = RNG.normal(size=(40, 3))
    got = irradiance_brute(faces, n, precision=precision, device=device)
    ref = brute_reference(faces, n / np.linalg.norm(n, axis=1, keepdims=True))
    np.testing.assert_allclose(got, ref, rtol=1e-5 if precision == "float32" else 1e-12)


@pytest.mark.parametrize("method", ["brute", "sh"])
def test_constant_environment_gives_pi_L(method):
    L = np.array([0.5, 2.0, 7.0])
    cube = CubeMap(np.broadcast_to(L, (6, 16, 16, 3)).astype(np.float32))
    irr = irradiance_map(cube, size=4, method=method, precision="float64")
    # SH is exact for a constant (L00 only); brute force carries the cube's midpoint-rule error.
    tol = 1e-6 if method == "sh" else 5e-4  # SH: the map stores float32; brute: measured 1.7e-4
    np.testing.assert_allclose(irr.faces, np.broadcast_to(np.pi * L, irr.faces.shape), rtol=tol)


def test_upper_hemisphere_sky_gives_pi_L_one_plus_cos_over_two():
    L = 1.7
    size = 32
    faces = np.where(cube_texel_directions(size)[..., 1:2] > 0, L, 0.0)
    n = fibonacci_normals(200)
    e = irradiance_brute(faces, n, precision="float64")[:, 0]
    expected = np.pi * L * (1 + n[:, 1]) / 2
    np.testing.assert_allclose(e, expected, atol=1e-3 * np.pi * L)  # measured 1.3e-4


def test_sh_projection_matches_numpy_reference():
    faces = RNG.uniform(0, 1, size=(6, 8, 8, 2)).astype(np.float32)
    d = cube_texel_directions(8).reshape(-1, 3)
    w = texel_solid_angles(8).reshape(-1)
    x, y, z = d.T
    pi = np.pi
    a, b, c = np.sqrt(3 / (4 * pi)), np.sqrt(15 / (4 * pi)), np.sqrt(5 / (16 * pi))
    Y = np.stack([np.full_like(x, np.sqrt(1 / (4 * pi))), a * y, a * z, a * x, b * x * y, b * y * z,
                  c * (3 * z * z - 1), b * x * z, b / 2 * (x * x - y * y)])
    ref = (Y * w) @ faces.reshape(-1, 2).astype(np.float64)
    np.testing.assert_allclose(sh9(faces), ref, rtol=1e-12, atol=1e-14)


def test_sh_on_one_directional_light_has_the_known_error():
    size = 32
    faces = np.zeros((6, size, size, 1), np.float32)
    f, j, i = 4, 9, 21
    omega = texel_solid_angles(size)[f, j, i]
    faces[f, j, i, 0] = 1.0 / omega  # unit irradiance from direction d0
    d0 = cube_texel_directions(size)[f, j, i]
    n = fibonacci_normals(20000)
    exact = np.maximum(0.0, n @ d0)
    e_sh = sh_irradiance(sh9(faces), n)[:, 0]
    err = np.abs(e_sh - exact)  # relative to the peak, 1
    assert 0.085 < err.max() < 0.10
    assert 0.02 < err.mean() < 0.04
    e_brute = irradiance_brute(faces, n, precision="float64")[:, 0]
    np.testing.assert_allclose(e_brute, exact, atol=1e-6)


def test_irradiance_map_of_sky_sh_close_to_brute():
    from sampling.environment.sky import DEFAULT_SKY

    env = cube_from_function(DEFAULT_SKY.radiance, 16, supersample=2)
    brute = irradiance_map(env, 8, "brute")
    sh = irradiance_map(env, 8, "sh")
    rel = np.abs(sh.faces - brute.faces) / brute.faces
    assert rel.max() < 0.5 and rel.mean() < 0.1  # measured 0.34 / 0.059 (docs/cubemaps.md)
    assert brute.size == 8 and brute.channels == 3


def test_bad_arguments():
    faces = np.ones((6, 4, 4, 3), np.float32)
    with pytest.raises(ValueError, match="method"):
        irradiance_map(faces, 4, method="fast")
    with pytest.raises(ValueError, match="size"):
        irradiance_map(faces, 0)
    with pytest.raises(ValueError, match="normals"):
        irradiance_brute(faces, np.array([[np.nan, 0, 1]]))
    with pytest.raises(ValueError, match="normals"):
        irradiance_brute(faces, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="cube"):
        sh9(np.ones((5, 4, 4, 3), np.float32))
    with pytest.raises(ValueError, match="coeffs"):
        sh_irradiance(np.ones((8, 3)), np.ones((1, 3)))


def test_closed_form_constants_round_to_the_papers():
    from sampling.kernels import irradiance as k

    got = [k.Y00, k.Y1, k.Y2, k.Y20, k.Y22, k.C1, k.C2, k.C3, k.C4, k.C5]
    paper = [0.282095, 0.488603, 1.092548, 0.315392, 0.546274, 0.429043, 0.511664, 0.743125, 0.886227, 0.247708]
    np.testing.assert_allclose(got, paper, atol=1.5e-6)
