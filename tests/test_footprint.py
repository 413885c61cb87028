import numpy as np
import pytest

from sampling.footprint import footprint

TOL = {"float32": dict(rtol=2e-5, atol=1e-5), "float64": dict(rtol=1e-12, atol=1e-12)}


def _numpy_reference(W, H, gx, gy):
    """Float64 footprint from an SVD of J (a different method from the kernel's closed form)."""
    J = np.empty(gx.shape[:-1] + (2, 2))
    J[..., 0, 0] = gx[..., 0] * W
    J[..., 1, 0] = gx[..., 1] * H
    J[..., 0, 1] = gy[..., 0] * W
    J[..., 1, 1] = gy[..., 1] * H
    U, S, _ = np.linalg.svd(J)
    return J, S[..., 0], S[..., 1], U[..., :, 0]


@pytest.mark.parametrize("precision", ["float32", "float64"])
@pytest.mark.parametrize("size", [(1, 1), (37, 23), (256, 256)])
def test_matches_svd_reference(precision, size, device):
    rng = np.random.default_rng(size[0] * 1000 + size[1])
    W, H = size
    n = 2000
    scale = 10.0 ** rng.uniform(-4, 1, size=(n, 1))
    gx = rng.normal(size=(n, 2)) * scale
    gy = rng.normal(size=(n, 2)) * scale
    fp = footprint((W, H), gx, gy, precision=precision, device=device)
    J, major, minor, u0 = _numpy_reference(W, H, gx, gy)
    tol = TOL[precision]
    np.testing.assert_allclose(fp.dx, J[..., :, 0], **tol)
    np.testing.assert_allclose(fp.dy, J[..., :, 1], **tol)
    np.testing.assert_allclose(fp.px, np.hypot(J[..., 0, 0], J[..., 1, 0]), **tol)
    np.testing.assert_allclose(fp.py, np.hypot(J[..., 0, 1], J[..., 1, 1]), **tol)
    np.testing.assert_allclose(fp.major, major, rtol=tol["rtol"] * 4, atol=0)
    # minor = |det| / major is relative to the major axis' scale (cancellation in det).
    assert np.all(np.abs(fp.minor - minor) <= tol["rtol"] * 4 * major)
    area_rtol = 1e-4 if precision == "float32" else 1e-10
    assert np.all(np.abs(fp.area - np.abs(np.linalg.det(J))) <= area_rtol * major * major)
    # Direction: the major left singular vector, up to sign; only defined away from isotropy.
    distinct = (major - minor) > 1e-2 * major
    cosang = np.abs(np.sum(fp.direction * u0, axis=-1))
    np.testing.assert_allclose(cosang[distinct], 1.0, atol=1e-3 if precision == "float32" else 1e-8)
    np.testing.assert_allclose(np.linalg.norm(fp.direction, axis=-1), 1.0, atol=1e-6)
    np.testing.assert_allclose(fp.anisotropy, major / minor, rtol=2e-3 if precision == "float32" else 1e-8)
    assert fp.valid.all()
    assert fp.major.dtype == np.dtype(precision)


def test_batch_shape_is_kept():
    gx = np.zeros((3, 4, 2))
    gy = np.zeros((3, 4, 2))
    fp = footprint((8, 8), gx, gy)
    assert fp.major.shape == (3, 4) and fp.direction.shape == (3, 4, 2) and fp.valid.shape == (3, 4)


def test_ellipse_axis_is_on_the_ellipse():
    """major * direction is the image of a unit screen vector: |J^-1 (major * dir)| == 1."""
    rng = np.random.default_rng(5)
    gx, gy = rng.normal(size=(500, 2)), rng.normal(size=(500, 2))
    fp = footprint((64, 32), gx, gy, precision="float64")
    J, *_ = _numpy_reference(64, 32, gx, gy)
    pre = np.linalg.solve(J, (fp.major[:, None] * fp.direction)[..., None])[..., 0]
    np.testing.assert_allclose(np.linalg.norm(pre, axis=-1), 1.0, rtol=1e-9)


@pytest.mark.parametrize(
    "gx, gy, major, minor, ratio, direction",
    [
        ((0, 0), (0, 0), 0.0, 0.0, 1.0, (1, 0)),  # zero Jacobian
        ((0.5, 0), (0, 0), 4.0, 0.0, np.inf, (1, 0)),  # one zero column
        ((0, 0), (0, 0.25), 2.0, 0.0, np.inf, (0, 1)),  # the other zero column
        ((0.25, 0.25), (0.5, 0.5), np.sqrt(5 * 8), 0.0, np.inf, (1 / np.sqrt(2), 1 / np.sqrt(2))),  # parallel
        ((0.125, 0), (0, 0.125), 1.0, 1.0, 1.0, (1, 0)),  # isotropic
    ],
)
def test_degenerate_jacobians(gx, gy, major, minor, ratio, direction):
    fp = footprint((8, 8), np.array([gx], float), np.array([gy], float), precision="float64")
    np.testing.assert_allclose(fp.major[0], major, rtol=1e-12)
    np.testing.assert_allclose(fp.minor[0], minor, atol=1e-12)
    assert fp.anisotropy[0] == pytest.approx(ratio) if np.isfinite(ratio) else np.isinf(fp.anisotropy[0])
    np.testing.assert_allclose(np.abs(fp.direction[0]), np.abs(direction), atol=1e-12)
    assert fp.area[0] == pytest.approx(minor * major, abs=1e-12)
    assert fp.valid[0]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_gives_invalid_zero_footprint(bad):
    gx = np.array([[bad, 0.1], [0.1, 0.0]])
    gy = np.array([[0.0, 0.1], [0.0, bad]])
    fp = footprint((16, 16), gx, gy)
    assert not fp.valid.any()
    for field in (fp.dx, fp.dy, fp.px, fp.py, fp.major, fp.minor, fp.area):
        assert np.all(field == 0)
    assert np.all(fp.anisotropy == 1)


def test_huge_and_tiny_derivatives_do_not_overflow():
    gx = np.array([[1e30, 0.0], [1e-30, 0.0]])
    gy = np.array([[0.0, 2e30], [0.0, 2e-30]])
    fp = footprint((1, 1), gx, gy)
    np.testing.assert_allclose(fp.major, [2e30, 2e-30], rtol=1e-6)
    np.testing.assert_allclose(fp.minor, [1e30, 1e-30], rtol=1e-6)


def test_bad_arguments_name_the_argument():
    with pytest.raises(ValueError, match="duv_dx"):
        footprint((4, 4), np.zeros((3, 3)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="duv_dy"):
        footprint((4, 4), np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(TypeError, match="duv_dx"):
        footprint((4, 4), np.array([["a", "b"]]), np.zeros((1, 2)))
    with pytest.raises(TypeError, match="texture"):
        footprint(object(), np.zeros((1, 2)), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="precision"):
        footprint((4, 4), np.zeros((1, 2)), np.zeros((1, 2)), precision="half")
