"""The ray-casting kernel against an independent float64 NumPy model written from the definitions.

The model builds the camera ray from the gluLookAt basis and the field of view, intersects planes,
quads and spheres with the textbook formulas, maps to uv, and differentiates the whole exact
mapping (pixel -> uv, pixel -> reflected direction) by central finite differences in float64.
"""

import numpy as np
import pytest

from sampling.scene import Camera, Mirror, Plane, Quad, Scene, Sphere, UVMapping, cast_rays

H_FD = 2e-4  # pixels: Richardson-extrapolated central differences, truncation ~ H_FD^4, rounding ~ 1e-16 / H_FD
MAT = {"m": Mirror()}


# ---------------------------------------------------------------- the NumPy model
def ref_rays(cam, px, py):
    """Unit ray directions for continuous pixel coordinates (pixel centres at x + 0.5)."""
    pos, at, up = (np.asarray(v, np.float64) for v in (cam.position, cam.look_at, cam.up))
    f = (at - pos) / np.linalg.norm(at - pos)
    s = np.cross(f, up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    w, h = cam.resolution
    tan = np.tan(np.radians(cam.fov_y) / 2)
    sx = (2 * px / w - 1) * tan * w / h  # NDC x scaled by the aspect ratio
    sy = (1 - 2 * py / h) * tan  # image rows go down, NDC y goes up
    d = f + sx[..., None] * s + sy[..., None] * u
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def ref_hit(prim, o, d):
    """(t, uv, normal) of ray o + t d with one primitive; t = inf on a miss."""
    if isinstance(prim, Sphere):
        c, r = np.asarray(prim.center), prim.radius
        oc = o - c
        b = np.sum(oc * d, -1)
        disc = b * b - (np.sum(oc * oc, -1) - r * r)
        sq = np.sqrt(np.maximum(disc, 0))
        t1, t2 = -b - sq, -b + sq
        t = np.where(t1 > 0, t1, np.where(t2 > 0, t2, np.inf))
        t = np.where(disc >= 0, t, np.inf)
        p = o + np.where(np.isfinite(t), t, 0)[..., None] * d
        n = (p - c) / r
        ey = np.asarray(prim.pole) / np.linalg.norm(prim.pole)
        m = np.asarray(prim.meridian, np.float64)
        ex = m - ey * (m @ ey)
        ex /= np.linalg.norm(ex)
        ez = np.cross(ex, ey)
        x, y, z = n @ ex, n @ ey, n @ ez
        a = 0.5 + np.arctan2(-z, x) / (2 * np.pi)
        bb = np.arccos(np.clip(y, -1, 1)) / np.pi
    else:
        if isinstance(prim, Plane):
            p0 = np.asarray(prim.point)
            nrm = np.asarray(prim.normal)
            tx = np.array([1.0, 0, 0]) if abs(nrm[0]) < 0.9 else np.array([0, 0, 1.0])
            if prim.tangent is not None:
                tx = np.asarray(prim.tangent, np.float64)
            e1 = tx - nrm * (tx @ nrm)
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(nrm, e1)
        else:
            p0, e1, e2 = (np.asarray(v, np.float64) for v in (prim.corner, prim.edge_u, prim.edge_v))
            nrm = np.cross(e1, e2) / np.linalg.norm(np.cross(e1, e2))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((p0 - o) @ nrm) / (d @ nrm)
        t = np.where(t > 0, t, np.inf)
        p = o + np.where(np.isfinite(t), t, 0)[..., None] * d
        # (a, b) from the 2x2 normal equations of P - p0 = a e1 + b e2.
        g = np.array([[e1 @ e1, e1 @ e2], [e1 @ e2, e2 @ e2]])
        ab = np.linalg.solve(g, np.stack([(p - p0) @ e1, (p - p0) @ e2], -1)[..., None])[..., 0]
        a, bb = ab[..., 0], ab[..., 1]
        if isinstance(prim, Quad):
            inside = (a >= 0) & (a <= 1) & (bb >= 0) & (bb <= 1)
            t = np.where(inside, t, np.inf)
        n = np.broadcast_to(nrm, p.shape)
    mat = prim.uv.matrix()
    uv = np.stack([a, bb, np.ones_like(a)], -1) @ mat.T
    return t, uv, n


def ref_trace(scene, px, py):
    """Nearest hit for every (px, py): prim id, t, uv, facing normal, direction, reflected direction."""
    cam = scene.camera
    d = ref_rays(cam, px, py)
    o = np.asarray(cam.position, np.float64)
    hits = [ref_hit(p, o, d) for p in scene.primitives]
    ts = np.stack([h[0] for h in hits])
    pid = np.argmin(ts, 0)
    tmin = np.take_along_axis(ts, pid[None], 0)[0]
    pid = np.where(np.isfinite(tmin), pid, -1)
    uv = np.zeros(d.shape[:-1] + (2,))
    n = np.zeros_like(d)
    for k, (_, uvk, nk) in enumerate(hits):
        uv[pid == k] = uvk[pid == k]
        n[pid == k] = nk[pid == k]
    n = np.where(np.sum(n * d, -1, keepdims=True) > 0, -n, n)
    r = d - 2 * np.sum(d * n, -1, keepdims=True) * n
    # The second-best distance, to skip pixels where a near-tie makes the nearest hit ambiguous.
    ts_sorted = np.sort(ts, 0)
    with np.errstate(invalid="ignore"):  # inf - inf where nothing is hit
        margin = ts_sorted[1] - ts_sorted[0] if len(ts) > 1 else np.full(tmin.shape, np.inf)
    margin = np.where(np.isnan(margin), np.inf, margin)
    return {"prim_id": pid, "t": tmin, "uv": uv, "normal": n, "direction": d, "reflected": r, "margin": margin}


def pixel_grid(cam):
    w, h = cam.resolution
    return np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)


def ref_fd(scene, name):
    """Central differences of buffer ``name`` in x and y (Richardson-extrapolated, error ~ H_FD^4),
    and a mask of pixels whose stencil stays on one smooth piece of the mapping."""
    px, py = pixel_grid(scene.camera)
    centre = ref_trace(scene, px, py)
    out, smooth = [], centre["prim_id"] >= 0
    for ox, oy in ((1, 0), (0, 1)):
        est = []
        for h in (H_FD, H_FD / 2):
            plus = ref_trace(scene, px + ox * h, py + oy * h)
            minus = ref_trace(scene, px - ox * h, py - oy * h)
            smooth &= (plus["prim_id"] == centre["prim_id"]) & (minus["prim_id"] == centre["prim_id"])
            diff = plus[name] - minus[name]
            if name == "uv":  # a seam (u wraps on spheres) makes the mapping non-smooth there
                smooth &= np.all(np.abs(diff) < 0.1, -1)
            est.append(diff / (2 * h))
        out.append((4 * est[1] - est[0]) / 3)
    return out[0], out[1], smooth, centre


def rel_err(a, b):
    return np.linalg.norm(a - b, axis=-1) / np.maximum(np.linalg.norm(b, axis=-1), 1e-300)


# ---------------------------------------------------------------- random scenes
def random_unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def random_scene(rng, width=37, height=23):
    """Quads and spheres around the origin, a plane behind them (facing the camera, tilted), a camera 6-9 away."""
    pos = random_unit(rng) * rng.uniform(6, 9)
    n = pos / np.linalg.norm(pos) + rng.uniform(-0.5, 0.5, 3)
    n /= np.linalg.norm(n)
    uv = UVMapping(tuple(rng.uniform(0.2, 3, 2)), rng.uniform(0, 360), tuple(rng.uniform(-1, 1, 2)))
    prims = [Plane(tuple(-3.5 * n), tuple(n), "m", tangent=tuple(random_unit(rng)), uv=uv)]
    for _ in range(3):
        corner, eu, ev = (tuple(rng.uniform(-2.5, 2.5, 3)) for _ in range(3))
        prims.append(Quad(corner, eu, ev, "m", uv=UVMapping(tuple(rng.uniform(0.5, 4, 2)), rng.uniform(0, 360))))
    for _ in range(3):
        prims.append(
            Sphere(
                tuple(rng.uniform(-2.5, 2.5, 3)),
                rng.uniform(0.5, 1.5),
                "m",
                pole=tuple(random_unit(rng)),
                meridian=tuple(random_unit(rng)),
                uv=UVMapping(tuple(rng.uniform(0.5, 2, 2))),
            )
        )
    at, up, fov = tuple(rng.uniform(-1, 1, 3)), tuple(random_unit(rng)), rng.uniform(40, 90)
    return Scene(Camera(tuple(pos), at, up, fov, (width, height)), prims, MAT)


BUFFERS = ["t", "uv", "normal", "direction", "reflected"]


@pytest.mark.parametrize("seed", [2, 3, 5])
@pytest.mark.parametrize("precision,tol", [("float64", 1e-9), ("float32", 2e-4)])
def test_kernel_matches_numpy_model_on_random_scenes(device, seed, precision, tol):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng)
    rays = cast_rays(scene, precision=precision, device=device)
    for f in ("t", "uv", "duv_dx", "duv_dy", "direction", "reflected", "drefl_dx", "drefl_dy", "position"):
        assert not np.isnan(getattr(rays, f)).any(), f"{f}: kernel left elements unwritten"
    px, py = pixel_grid(scene.camera)
    ref = ref_trace(scene, px, py)
    unambiguous = ref["margin"] > 1e-6 * np.where(np.isfinite(ref["t"]), np.maximum(ref["t"], 1), 1)
    # Pixels whose ray grazes a quad edge or a sphere silhouette may flip in float32: skip them.
    stable = (
        unambiguous
        & (ref_trace(scene, px + 1e-4, py)["prim_id"] == ref["prim_id"])
        & (ref_trace(scene, px, py + 1e-4)["prim_id"] == ref["prim_id"])
    )
    assert stable.mean() > 0.9
    np.testing.assert_array_equal(rays.prim_id[stable], ref["prim_id"][stable])
    hit = stable & (ref["prim_id"] >= 0)
    for kind_ids in ([0], [1, 2, 3], [4, 5, 6]):  # plane, quads, spheres: every kind is checked
        assert np.isin(ref["prim_id"][hit], kind_ids).sum() >= 10
    np.testing.assert_allclose(rays.t[hit], ref["t"][hit], rtol=tol)
    for name in ("uv", "normal", "direction", "reflected"):
        scale = max(1.0, float(np.abs(ref[name][hit]).max()))
        np.testing.assert_allclose(getattr(rays, name)[hit], ref[name][hit], atol=tol * scale, err_msg=name)
    np.testing.assert_array_equal(rays.material_id[stable], np.where(ref["prim_id"] >= 0, 0, -1)[stable])
    miss = ref["prim_id"] < 0
    assert np.all(np.isinf(rays.t[miss & stable]))


@pytest.mark.parametrize("seed", [4, 5])
@pytest.mark.parametrize("precision,tol", [("float64", 1e-6), ("float32", 1e-3)])
def test_exact_differentials_match_finite_differences_random(device, seed, precision, tol):
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, 29, 31)
    rays = cast_rays(scene, precision=precision, device=device)
    for name, dx_name, dy_name in (
        ("uv", "duv_dx", "duv_dy"),
        ("reflected", "drefl_dx", "drefl_dy"),
        ("direction", "ddir_dx", "ddir_dy"),
    ):
        fdx, fdy, smooth, centre = ref_fd(scene, name)
        # Off silhouettes and grazing hits (there the mapping's derivatives blow up; tilts are tested below).
        smooth &= (rays.prim_id == centre["prim_id"]) & (-np.sum(centre["normal"] * centre["direction"], -1) > 0.05)
        if name == "direction":
            smooth = np.ones_like(smooth)
        assert smooth.sum() > 50
        for got, want in ((getattr(rays, dx_name), fdx), (getattr(rays, dy_name), fdy)):
            ok = smooth & (np.linalg.norm(want, axis=-1) > 1e-8)
            err = rel_err(got[ok], want[ok])
            assert err.max() < tol, f"{dx_name}: max relative error {err.max():.3g}"


@pytest.mark.parametrize("tilt", [0, 30, 60, 80, 85, 89])
@pytest.mark.parametrize("precision,tol", [("float64", 1e-6), ("float32", 1e-3)])
def test_plane_differentials_at_every_tilt(device, tilt, precision, tol):
    th = np.radians(tilt)
    # The camera looks down -z at the origin; the plane's normal leans by `tilt` from the view axis.
    plane = Plane((0, 0, 0), (0, np.sin(th), np.cos(th)), "m", uv=UVMapping((2.0, 3.0), 20.0, (0.1, 0.2)))
    scene = Scene(Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), 40, (24, 24)), [plane], MAT)
    rays = cast_rays(scene, precision=precision, device=device)
    fdx, fdy, smooth, _ = ref_fd(scene, "uv")
    assert smooth.sum() >= 24 * 12 * 0.9
    for got, want in ((rays.duv_dx, fdx), (rays.duv_dy, fdy)):
        err = rel_err(got[smooth], want[smooth])
        assert err.max() < tol, f"tilt {tilt}: max relative error {err.max():.3g}"
    # The mirror direction of a plane varies only through the view direction.
    rdx, rdy, smooth_r, _ = ref_fd(scene, "reflected")
    np.testing.assert_array_less(rel_err(rays.drefl_dx[smooth_r], rdx[smooth_r]), tol)
    np.testing.assert_array_less(rel_err(rays.drefl_dy[smooth_r], rdy[smooth_r]), tol)


@pytest.mark.parametrize("precision,tol", [("float64", 1e-6), ("float32", 1e-3)])
def test_sphere_differentials(device, precision, tol):
    spheres = [
        Sphere((0, 0, 0), 1.0, "m", pole=(0.2, 1, 0.1), uv=UVMapping((3, 2), 15)),
        Sphere((1.6, 0.3, -1), 0.5, "m"),
    ]
    scene = Scene(Camera((0.3, 0.4, 4), (0.2, 0, 0), (0, 1, 0), 45, (33, 27)), spheres, MAT)
    rays = cast_rays(scene, precision=precision, device=device)
    for name, dx_name, dy_name in (("uv", "duv_dx", "duv_dy"), ("reflected", "drefl_dx", "drefl_dy")):
        fdx, fdy, smooth, centre = ref_fd(scene, name)
        # Leave out the silhouette (the mapping's derivative blows up there) and the poles.
        facing = -np.sum(centre["normal"] * centre["direction"], -1)
        smooth &= facing > 0.05
        assert smooth.sum() > 200
        for got, want in ((getattr(rays, dx_name), fdx), (getattr(rays, dy_name), fdy)):
            err = rel_err(got[smooth], want[smooth])
            assert err.max() < tol, f"{dx_name}: max relative error {err.max():.3g}"


def quad_reference(scene, name, mode):
    """GLSL dFdx/dFdy of the model's buffer over 2x2 quads (coarse: top-left row/column)."""
    w, h = scene.camera.resolution
    px, py = pixel_grid(scene.camera)
    x0 = np.floor(px / 2) * 2 + 0.5
    y0 = np.floor(py / 2) * 2 + 0.5
    ax, ay = (x0, y0) if mode == "coarse" else (px, py)
    val = lambda x, y: ref_trace(scene, x, y)[name]  # noqa: E731
    return val(x0 + 1, ay) - val(x0, ay), val(ax, y0 + 1) - val(ax, y0)


@pytest.mark.parametrize("mode", ["coarse", "fine"])
def test_quad_derivative_modes(device, mode):
    plane = Plane((0, -1, 0), (0, 1, 0), "m", uv=UVMapping((0.7, 0.9), 10))
    sphere = Sphere((0.5, 0.2, -3), 0.8, "m")
    scene = Scene(Camera((0, 0.5, 3), (0, 0, -3), (0, 1, 0), 50, (30, 22)), [plane, sphere], MAT)
    rays = cast_rays(scene, derivatives=mode, precision="float64", device=device)
    ref_ids = ref_trace(scene, *pixel_grid(scene.camera))["prim_id"]
    # Quads whose four pixels all hit the same primitive (no extrapolation, no seam).
    q = ref_ids.reshape(11, 2, 15, 2).transpose(0, 2, 1, 3).reshape(11, 15, 4)
    same = (q == q[..., :1]).all(-1) & (q[..., 0] >= 0)
    mask = np.repeat(np.repeat(same, 2, 0), 2, 1)
    for name, (dxn, dyn) in (
        ("uv", ("duv_dx", "duv_dy")),
        ("reflected", ("drefl_dx", "drefl_dy")),
        ("direction", ("ddir_dx", "ddir_dy")),
    ):
        rdx, rdy = quad_reference(scene, name, mode)
        if name == "uv":
            mask &= np.all(np.abs(rdx) < 0.5, -1) & np.all(np.abs(rdy) < 0.5, -1)
        np.testing.assert_allclose(getattr(rays, dxn)[mask], rdx[mask], atol=1e-9, err_msg=dxn)
        np.testing.assert_allclose(getattr(rays, dyn)[mask], rdy[mask], atol=1e-9, err_msg=dyn)
    # Coarse: one value per quad; fine: dFdx shared along each quad row, dFdy along each column.
    # (Only on quads covered by one primitive: each primitive extrapolates its own helper pixels.)
    dy = rays.duv_dy.reshape(11, 2, 15, 2, 2).transpose(0, 2, 1, 3, 4)[same]  # (quad, row, col, 2)
    dx = rays.duv_dx.reshape(11, 2, 15, 2, 2).transpose(0, 2, 1, 3, 4)[same]
    assert len(dx) > 40
    np.testing.assert_array_equal(dx[:, :, 0], dx[:, :, 1])
    np.testing.assert_array_equal(dy[:, 0], dy[:, 1])
    if mode == "coarse":
        np.testing.assert_array_equal(dx[:, 0], dx[:, 1])
        np.testing.assert_array_equal(dy[:, :, 0], dy[:, :, 1])
    else:
        assert np.any(dx[:, 0] != dx[:, 1]) and np.any(dy[:, :, 0] != dy[:, :, 1])


def test_quad_modes_approximate_exact_derivatives(device):
    plane = Plane((0, 0, 0), (0, 1, 0), "m")
    scene = Scene(Camera((0, 1, 0), (0, 0.7, -4), (0, 1, 0), 60, (64, 48)), [plane], MAT)
    exact = cast_rays(scene, device=device, precision="float64")
    fine = cast_rays(scene, derivatives="fine", device=device, precision="float64")
    hit = exact.prim_id >= 0
    err = rel_err(fine.duv_dy[hit], exact.duv_dy[hit])
    # First-order differences: close near the camera, worse toward the horizon.
    assert np.median(err) < 0.1
    assert err.max() > 1e-3


def test_float32_and_float64_kernels_agree(device):
    scene = random_scene(np.random.default_rng(9))
    a = cast_rays(scene, precision="float32", device=device)
    b = cast_rays(scene, precision="float64", device=device)
    assert a.uv.dtype == np.float32 and b.uv.dtype == np.float64
    same = a.prim_id == b.prim_id
    assert same.mean() > 0.97
    hit = same & (a.prim_id >= 0)
    np.testing.assert_allclose(a.t[hit], b.t[hit], rtol=1e-4)


def test_empty_scene_and_argument_errors(device):
    scene = Scene(Camera((0, 0, 1), (0, 0, 0), resolution=(5, 3)), [], {})
    rays = cast_rays(scene, device=device)
    assert (rays.prim_id == -1).all() and np.isinf(rays.t).all()
    assert not np.isnan(rays.ddir_dx).any()
    with pytest.raises(ValueError, match="derivatives"):
        cast_rays(scene, derivatives="central")
    with pytest.raises(ValueError, match="precision"):
        cast_rays(scene, precision="float16")


def test_camera_matrices():
    cam = Camera((1, 2, 3), (0, 1, -2), (0, 1, 0), 60, (40, 30))
    v, vi = cam.view_matrix(), cam.inverse_view_matrix()
    np.testing.assert_allclose(v @ vi, np.eye(4), atol=1e-12)
    eye = v @ np.array([1, 2, 3, 1.0])
    np.testing.assert_allclose(eye, [0, 0, 0, 1], atol=1e-12)
    target = v @ np.array([0, 1, -2, 1.0])
    assert target[2] < 0 and abs(target[0]) < 1e-12 and abs(target[1]) < 1e-12  # looks down -z
    # The ray of the image centre is the view direction; the top edge is fov_y / 2 above it.
    d = ref_rays(cam, np.array([20.0, 20.0]), np.array([15.0, 0.0]))
    f = cam.basis()[2]
    np.testing.assert_allclose(d[0], f, atol=1e-12)
    assert np.degrees(np.arccos(d[1] @ f)) == pytest.approx(30.0)
    p = cam.projection_matrix(0.1, 100)
    clip = p @ np.array([0, 0, -0.1, 1])
    assert clip[2] / clip[3] == pytest.approx(-1.0)


@pytest.mark.parametrize("precision,tol", [("float64", 1e-9), ("float32", 2e-4)])
def test_rays_through_sub_pixel_points(device, precision, tol):
    from sampling.scene import cast_rays_at

    scene = random_scene(np.random.default_rng(11), 20, 16)
    rng = np.random.default_rng(12)
    pts = rng.uniform(0, 1, (7, 9, 2)) * [20, 16]
    rays = cast_rays_at(scene, pts, precision=precision, device=device)
    assert rays.uv.shape == (7, 9, 2) and not np.isnan(rays.uv).any()
    ref = ref_trace(scene, pts[..., 0], pts[..., 1])
    ok = (ref["prim_id"] == rays.prim_id) & (ref["prim_id"] >= 0)
    assert ok.mean() > 0.9
    np.testing.assert_allclose(rays.uv[ok], ref["uv"][ok], atol=tol * max(1, np.abs(ref["uv"][ok]).max()))
    # At pixel centres the points mode equals the grid.
    grid = cast_rays(scene, precision=precision, device=device)
    px, py = pixel_grid(scene.camera)
    centres = cast_rays_at(scene, np.stack([px, py], -1), precision=precision, device=device)
    np.testing.assert_array_equal(centres.uv, grid.uv)
    np.testing.assert_array_equal(centres.duv_dx, grid.duv_dx)
    with pytest.raises(ValueError, match="points"):
        cast_rays_at(scene, np.full((3, 2), np.nan))


def test_camera_inside_a_sphere_sees_its_inner_side(device):
    scene = Scene(Camera((0.1, 0.2, 0.3), (0, 0, -1), (0, 1, 0), 60, (9, 7)), [Sphere((0.1, 0.2, 0.3), 2.0, "m")], MAT)
    rays = cast_rays(scene, precision="float64", device=device)
    assert (rays.prim_id == 0).all()
    np.testing.assert_allclose(rays.t, 2.0, rtol=1e-12)
    np.testing.assert_allclose(rays.normal, -rays.direction, atol=1e-12)  # flipped to face the ray
    np.testing.assert_allclose(rays.reflected, -rays.direction, atol=1e-12)  # straight back at the centre
