import numpy as np
import pytest
from cube_ref import edge_and_corner_directions, face_st, face_texel_direction, st_derivative_fd

from sampling.environment.cube_faces import cube_face_coords


def random_dirs(rng, n):
    d = rng.normal(size=(n, 3)) * rng.uniform(0.01, 100.0, size=(n, 1))
    return d


@pytest.mark.parametrize("precision", ["float32", "float64"])
def test_face_and_st_match_table_8_19_on_random_directions(precision):
    rng = np.random.default_rng(5)
    d = random_dirs(rng, 4000)
    face, st, _ = cube_face_coords(d, precision=precision)
    rf, rs, rt = face_st(d)
    np.testing.assert_array_equal(face, rf)
    tol = 1e-6 if precision == "float32" else 1e-14
    np.testing.assert_allclose(st[:, 0], rs, atol=tol)
    np.testing.assert_allclose(st[:, 1], rt, atol=tol)


def test_every_edge_and_corner_direction():
    d = edge_and_corner_directions()
    for scale in (1.0, 0.37, 1e5):
        face, st, _ = cube_face_coords(d * scale)
        rf, rs, rt = face_st(d * scale)
        np.testing.assert_array_equal(face, rf)
        np.testing.assert_allclose(st, np.stack([rs, rt], -1), atol=1e-15)
    # Ties go to z over y over x: every corner lands on a z face, x-y edges on y faces.
    corners = d[:8]
    assert set(face_st(corners)[0]) <= {4, 5}
    np.testing.assert_array_equal(cube_face_coords(np.array([[1.0, -1.0, 0.5]]))[0], [3])
    np.testing.assert_array_equal(cube_face_coords(np.array([[-1.0, 0.2, 1.0]]))[0], [4])
    np.testing.assert_array_equal(cube_face_coords(np.array([[-1.0, 0.2, 0.0]]))[0], [1])


def test_face_centres_and_zero_vector():
    d = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1], [0, 0, 0]], float)
    face, st, dst = cube_face_coords(d)
    np.testing.assert_array_equal(face, [0, 1, 2, 3, 4, 5, -1])
    np.testing.assert_allclose(st[:6], 0.5)
    np.testing.assert_array_equal(st[6], [0, 0])


def test_inverse_table_round_trip():
    rng = np.random.default_rng(1)
    for f in range(6):
        s, t = rng.uniform(0.001, 0.999, size=(2, 500))
        face, st, _ = cube_face_coords(face_texel_direction(f, s, t))
        assert (face == f).all()
        np.testing.assert_allclose(st, np.stack([s, t], -1), atol=1e-14)


def test_st_derivatives_use_abs_ma_on_every_face():
    rng = np.random.default_rng(2)
    d = random_dirs(rng, 3000)
    dd = rng.normal(size=d.shape) * np.linalg.norm(d, axis=1, keepdims=True) * 1e-3
    face, _, dst = cube_face_coords(d, dd)
    ref = st_derivative_fd(d, dd)
    # Stay away from face edges, where the finite difference may cross onto another face.
    _, rs, rt = face_st(d)
    inner = (np.minimum(np.minimum(rs, 1 - rs), np.minimum(rt, 1 - rt)) > 0.02)
    np.testing.assert_allclose(dst[inner], ref[inner], rtol=1e-6, atol=1e-9)
    assert set(face[inner]) == set(range(6))


@pytest.mark.parametrize("bad", [np.array([[np.nan, 0, 1]]), np.array([[0, np.inf, 1.0]])])
def test_non_finite_directions_raise(bad):
    with pytest.raises(ValueError, match="direction"):
        cube_face_coords(bad)


def test_wrong_shape_raises():
    with pytest.raises(ValueError, match="direction"):
        cube_face_coords(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="ddir"):
        cube_face_coords(np.ones((4, 3)), np.ones((3, 3)))
