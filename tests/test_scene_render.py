"""Rendering: λ from the geometry, UV seams, per-material shading, and the shader hooks."""

import numpy as np
import pytest

import sampling
from sampling import Sampler, Texture
from sampling.scene import (
    MATERIAL_SHADERS,
    MIRROR_FALLBACK_GREY,
    Camera,
    ColorBackground,
    Diffuse,
    Mirror,
    Quad,
    Scene,
    ShadeResult,
    Sphere,
    Textured,
    UVMapping,
    load_scene,
    register_material_shader,
    render,
    sampler_overrides,
)


def texture(size=64, seed=0):
    return Texture(np.random.default_rng(seed).random((size, size, 3)).astype(np.float32))


def test_plane_scene_lod_grows_toward_the_horizon(device):
    res = render("plane", size=(48, 64), device=device)
    lod, hit = res.lod, res.rays.prim_id >= 0
    assert np.isnan(lod[~hit]).all() and np.isfinite(lod[hit]).all()
    cols = 0
    for x in range(48):
        rows = np.flatnonzero(hit[:, x])
        if rows.size < 10:
            continue
        # Rows are contiguous from the horizon down; going up the column, λ never decreases.
        assert np.all(np.diff(rows) == 1)
        lam = lod[rows, x]
        assert np.all(np.diff(lam) <= 1e-5 * np.maximum(1, np.abs(lam[1:]))), (x, lam)
        cols += 1
    assert cols >= 40
    # λ is GL's log2 of the longer texel-space derivative of the pixel's own uv.
    tex = res.scene.materials["checker"].texture
    on = res.rays.material_id == res.scene.material_names.index("checker")
    size = np.array([tex.width, tex.height])
    rho = np.maximum(np.linalg.norm(res.duv_dx[on] * size, axis=-1), np.linalg.norm(res.duv_dy[on] * size, axis=-1))
    np.testing.assert_allclose(lod[on], np.log2(rho), atol=1e-4)
    assert lod[on].max() - lod[on].min() > 4  # from near the camera to the horizon


def test_quad_uv_seams_are_at_the_right_place(device):
    # A 4 x 2 quad seen from above; uv = Rot(30) diag(3, 2) (a, b) + (0.25, 0.5).
    uvmap = UVMapping((3, 2), 30, (0.25, 0.5))
    quad = Quad((-2, 0, 1), (4, 0, 0), (0, 0, -2), "m", uv=uvmap)
    scene = Scene(Camera((0, 5, 0.01), (0, 0, 0), (0, 0, -1), 50, (80, 60)), [quad], {"m": Diffuse()})
    rays = render(scene, device=device, precision="float64").rays
    hit = rays.prim_id == 0
    p = rays.position[hit]
    a = (p[:, 0] + 2) / 4  # the quad's local coordinates, from the hit position
    b = (1 - p[:, 2]) / 2
    assert a.min() >= -1e-12 and a.max() <= 1 + 1e-12 and b.min() >= -1e-12 and b.max() <= 1 + 1e-12
    want = np.stack([a, b, np.ones_like(a)], -1) @ uvmap.matrix().T
    np.testing.assert_allclose(rays.uv[hit], want, atol=1e-12)
    # Where floor(u) changes between neighbouring pixels, the integer line crosses between their hits.
    u = rays.uv[..., 0]
    both = hit[:, 1:] & hit[:, :-1]
    seam = both & (np.floor(u[:, 1:]) != np.floor(u[:, :-1]))
    assert seam.sum() > 20
    lo, hi = np.minimum(u[:, 1:], u[:, :-1])[seam], np.maximum(u[:, 1:], u[:, :-1])[seam]
    assert np.all(np.floor(hi) - np.floor(lo) == 1)
    # The quad's edges: a pixel hits exactly when its ray meets the plane y = 0 inside the quad.
    d = rays.direction
    t = -5 / d[..., 1]
    x, z = t * d[..., 0], 0.01 + t * d[..., 2]
    inside = (np.abs(x) < 2) & (z < 1) & (z > -1)
    assert 0 < inside.sum() < inside.size
    np.testing.assert_array_equal(hit, inside)


def test_only_materials_on_screen_are_shaded_and_misses_do_no_texture_work(monkeypatch):
    calls = []
    real = sampling.sample

    def spy(tex, sampler, uv, *args, **kwargs):
        calls.append((tex, np.asarray(uv).shape))
        return real(tex, sampler, uv, *args, **kwargs)

    from sampling.scene import materials

    monkeypatch.setattr(materials, "sample", spy)  # where the textured shader looks it up
    seen, hidden = texture(256, seed=1), texture(seed=2)
    scene = Scene(
        Camera((0, 2, 1), (0, 0, 0), (0, 1, 0), 40, (40, 30)),
        # The sphere is behind the camera.
        [Quad((-1, 0, 1), (2, 0, 0), (0, 0, -2), "floor"), Sphere((0, 1, 10), 0.5, "behind")],
        {"floor": Textured(seen, Sampler()), "behind": Textured(hidden, Sampler()), "unused": Mirror()},
        background=ColorBackground((0.5, 0.25, 0.125)),
    )
    res = render(scene)
    floor = res.rays.material_id == 0
    assert 0 < floor.sum() < floor.size
    assert len(calls) == 1 and calls[0][0] is seen and calls[0][1] == (floor.sum(), 2)
    assert set(res.shaded) == {"floor", "background"}
    assert res.shaded["floor"] == floor.sum() and res.shaded["background"] == (~floor).sum()
    np.testing.assert_array_equal(res.image[~floor], np.broadcast_to([0.5, 0.25, 0.125], ((~floor).sum(), 3)))
    assert (res.texels[~floor] == 0).all() and (res.texels[floor] > 0).all()
    # Mip levels are built only as deep as the deepest λ on screen (trilinear: floor(λ) + 1).
    lam_max = np.nanmax(res.lod)
    assert seen.mipmaps().built <= int(np.floor(lam_max)) + 2 < seen.mipmaps().num_levels
    assert hidden.mipmaps().built <= 1


def test_textured_pixels_equal_a_direct_sample_call():
    res = render("spheres", size=(32, 24))
    mat = res.scene.materials["floor"]
    on = res.rays.material_id == res.scene.material_names.index("floor")
    direct = sampling.sample(mat.texture, mat.sampler, res.uv[on], res.duv_dx[on], res.duv_dy[on])
    np.testing.assert_array_equal(res.image[on], np.repeat(direct, 3, -1))


def test_fallback_shaders_and_registry_hook():
    scene = Scene(
        Camera((0, 0, 4), (0, 0, 0), (0, 1, 0), 40, (24, 24)),
        [Sphere((-0.8, 0, 0), 0.7, "chrome"), Sphere((0.8, 0, 0), 0.7, "clay")],
        {"chrome": Mirror((1.0, 0.5, 0.25)), "clay": Diffuse((0.2, 0.4, 0.6))},
    )
    res = render(scene)
    chrome, clay = res.rays.material_id == 0, res.rays.material_id == 1
    assert chrome.any() and clay.any()
    np.testing.assert_allclose(
        res.image[chrome], np.broadcast_to(np.float32([1, 0.5, 0.25]) * MIRROR_FALLBACK_GREY, (chrome.sum(), 3))
    )
    np.testing.assert_allclose(res.image[clay], np.broadcast_to(np.float32([0.2, 0.4, 0.6]), (clay.sum(), 3)))

    seen = {}

    def reflect_shader(request):
        seen["n"] = request.pixels.size
        r = request.buffer("reflected")
        seen["drdx"] = request.buffer("drefl_dx")
        return ShadeResult(np.abs(r).astype(np.float32), lod=np.full(r.shape[0], 2.5, np.float32))

    old = MATERIAL_SHADERS["mirror"]
    register_material_shader("mirror", reflect_shader)
    try:
        res2 = render(scene)
    finally:
        register_material_shader("mirror", old)
    assert seen["n"] == chrome.sum() and seen["drdx"].shape == (chrome.sum(), 3)
    np.testing.assert_allclose(res2.image[chrome], np.abs(res2.rays.reflected[chrome]), rtol=1e-6)
    assert (res2.lod[chrome] == 2.5).all() and np.isnan(res2.lod[clay]).all()


@pytest.mark.parametrize(
    "name,fields",
    [
        ("nearest", {"min_filter": "nearest", "mag_filter": "nearest"}),
        ("bilinear", {"min_filter": "linear", "mag_filter": "linear"}),
        ("trilinear", {"min_filter": "linear_mipmap_linear", "mag_filter": "linear"}),
        ("nearest_mipmap_linear", {"min_filter": "nearest_mipmap_linear", "mag_filter": "nearest"}),
        ("aniso8", {"min_filter": "linear_mipmap_linear", "mag_filter": "linear", "max_anisotropy": 8.0}),
    ],
)
def test_filter_names(name, fields):
    assert sampler_overrides(name) == fields


def test_filter_override_changes_the_image():
    a = render("plane", size=(32, 24), filter="nearest")
    b = render("plane", size=(32, 24), filter="trilinear")
    hit = a.rays.prim_id >= 0
    assert np.abs(a.image[hit] - b.image[hit]).max() > 0.1
    assert set(np.unique(a.image[hit])) <= {0.0, 1.0} or a.image[hit].std() > 0  # nearest reads texels as they are
    assert (a.texels[hit] == 1).all() and (b.texels[hit] >= 4).all()


def test_derivative_modes_change_lod_but_not_uv():
    exact = render("plane", size=(32, 24))
    coarse = render("plane", size=(32, 24), derivatives="coarse")
    hit = exact.rays.prim_id >= 0
    np.testing.assert_array_equal(exact.uv, coarse.uv)
    d = np.abs(exact.lod[hit] - coarse.lod[hit])
    assert d.max() > 0.01 and np.median(d) < 0.5


def test_render_arguments():
    with pytest.raises(ValueError, match="size"):
        render("plane", size=(0, 4))
    with pytest.raises(ValueError, match="filter"):
        render("plane", filter="bicubic")
    with pytest.raises(ValueError, match="filter"):
        render("plane", filter="aniso4-diagonal")
    res = render(load_scene("default"), size=(20, 10), precision="float64")
    assert res.image.shape == (10, 20, 3) and res.image.dtype == np.float32
    assert res.rays.uv.dtype == np.float64 and res.scene.camera.resolution == (20, 10)
    assert res.timings["total"] >= res.timings["raycast"] > 0


def test_progress_bar_and_cli_help(capsys):
    from sampling.cli import main

    render("plane", size=(8, 6), progress=True)
    with pytest.raises(SystemExit) as info:
        main(["render", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "--scene" in out and "--derivatives" in out


def test_shade_request_buffers_for_any_ray_shape():
    from sampling.scene import ShadeRequest, cast_rays_at

    scene = load_scene("spheres").with_resolution(16, 12)
    pts = np.random.default_rng(3).uniform(0, 1, (5, 4, 3, 2)) * [16, 12]
    rays = cast_rays_at(scene, pts)
    pixels = np.flatnonzero(rays.prim_id.reshape(-1) >= 0)
    req = ShadeRequest(None, "x", scene, pixels, rays, {})
    np.testing.assert_array_equal(req.buffer("uv"), rays.uv.reshape(-1, 2)[pixels])
    np.testing.assert_array_equal(req.buffer("t"), rays.t.reshape(-1)[pixels])
    np.testing.assert_array_equal(req.buffer("drefl_dx"), rays.drefl_dx.reshape(-1, 3)[pixels])


def test_per_quad_lod_profiles_share_lambda_across_each_2x2_quad():
    import warnings

    from sampling.scene import render

    hw8 = {"min_filter": "linear_mipmap_linear", "mag_filter": "linear", "profile": "hw8"}
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no "λ stays per sample" fallback
        quad = render("plane", filter=hw8, size=(64, 48))
    exact = render("plane", filter="trilinear", size=(64, 48))
    prim = quad.prim_id
    top_left = prim[0::2, 0::2]
    same = top_left >= 0
    for dy, dx in ((0, 1), (1, 0), (1, 1)):
        same &= top_left == prim[dy::2, dx::2]
    for dy, dx in ((0, 1), (1, 0), (1, 1)):
        a, b = quad.lod[0::2, 0::2], quad.lod[dy::2, dx::2]
        assert np.array_equal(a[same], b[same])
    assert not np.array_equal(exact.lod[0::2, 0::2][same], exact.lod[1::2, 1::2][same])
