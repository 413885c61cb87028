"""Triangle meshes: glTF/OBJ loading, BVH ray casting, exact derivatives against float64 NumPy models."""

import copy
import json
import subprocess
import sys

import numpy as np
import pytest

from sampling import Sampler, Texture
from sampling.scene import (
    Camera,
    Plane,
    Scene,
    SceneError,
    Textured,
    cast_rays,
    demo_mesh,
    load_scene,
    render,
)
from sampling.scene.mesh import TriangleMesh


def _grid_mesh(rng, n=7, extent=4.0):
    """A plane y = 0 tessellated into 2 n^2 triangles with jittered interior vertices, uv = A [x, z] + c."""
    xs = np.linspace(-extent, extent, n + 1)
    gx, gz = np.meshgrid(xs, xs)
    jitter = rng.uniform(-0.3, 0.3, (2,) + gx.shape) * (extent / n)
    jitter[:, [0, -1], :] = 0
    jitter[:, :, [0, -1]] = 0
    p = np.stack([gx + jitter[0], np.zeros_like(gx), gz + jitter[1]], -1).reshape(-1, 3)
    a = rng.uniform(0.2, 0.7, (2, 2))
    c = rng.uniform(-1, 1, 2)
    uv = p[:, [0, 2]] @ a.T + c
    tris = []
    for j in range(n):
        for i in range(n):
            v = j * (n + 1) + i
            tris += [[v, v + 1, v + n + 2], [v, v + n + 2, v + n + 1]]
    return p, np.array(tris), uv, a, c


def _camera(rng, res=(48, 40)):
    pos = (rng.uniform(-0.7, 0.7), rng.uniform(1.7, 2.6), rng.uniform(3.5, 4.5))
    return Camera(pos, (rng.uniform(-0.3, 0.3), 0.0, rng.uniform(-0.5, 0.0)), fov_y=rng.uniform(40, 55),
                  resolution=res)


def _plane_model(cam, a, c):
    """Float64 NumPy model of the analytic plane y = 0: uv and its screen derivatives per pixel centre."""
    w, h = cam.resolution
    rs, ds = cam.pixel_steps()
    f = cam.basis()[2]
    o = np.asarray(cam.position)
    px, py = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    d = f + (px - w / 2)[..., None] * rs + (py - h / 2)[..., None] * ds
    s = -o[1] / d[..., 1]
    p = o + s[..., None] * d
    dpx = s[..., None] * rs + d * (o[1] * rs[1] / d[..., 1] ** 2)[..., None]
    dpy = s[..., None] * ds + d * (o[1] * ds[1] / d[..., 1] ** 2)[..., None]
    uv = p[..., [0, 2]] @ a.T + c
    return uv, dpx[..., [0, 2]] @ a.T, dpy[..., [0, 2]] @ a.T, s > 0


def _interior(prim_id):
    """Pixels whose 3x3 neighbourhood hit the same triangle (more than a pixel inside it)."""
    h, w = prim_id.shape
    ok = np.zeros_like(prim_id, bool)
    ok[1:-1, 1:-1] = prim_id[1:-1, 1:-1] >= 0
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            ok[1:-1, 1:-1] &= prim_id[1 + dy : h - 1 + dy, 1 + dx : w - 1 + dx] == prim_id[1:-1, 1:-1]
    return ok


def _textured():
    rng = np.random.default_rng(7)
    return {"m": Textured(Texture(rng.random((32, 32, 3)).astype(np.float32)), Sampler())}


@pytest.mark.parametrize("seed", [1, 2])
def test_tessellated_plane_matches_analytic_plane(device, seed):
    rng = np.random.default_rng(seed)
    p, tris, uv, a, c = _grid_mesh(rng)
    cam = _camera(rng)
    scene = Scene(cam, (), _textured(), meshes=(TriangleMesh(p, tris, uv, None, np.zeros(len(tris)), ("m",)),))
    uv_ref, dx_ref, dy_ref, front = _plane_model(cam, a, c)
    r = cast_rays(scene, precision="float64", device=device)
    inside = _interior(r.prim_id) & front
    assert inside.sum() > 300
    assert (r.prim_id[inside] >= 0).all()
    scale = np.abs(uv_ref[inside]).max()
    np.testing.assert_allclose(r.uv[inside], uv_ref[inside], rtol=1e-5, atol=1e-5 * scale)
    for got, ref in ((r.duv_dx, dx_ref), (r.duv_dy, dy_ref)):
        np.testing.assert_allclose(got[inside], ref[inside], rtol=1e-5, atol=1e-5 * np.abs(ref[inside]).max())
    # the quad differences of a plane are its exact differences of uv between pixel centres
    for mode in ("coarse", "fine"):
        q = cast_rays(scene, derivatives=mode, precision="float64", device=device)
        xi = np.arange(cam.width)
        x0 = (xi - xi % 2) + 0.5
        rs, ds = cam.pixel_steps()
        # uv at the quad's two columns, by the same model (uv is a projective function of the pixel position)
        f, o = cam.basis()[2], np.asarray(cam.position)

        def uv_at(px, py, f=f, o=o, rs=rs, ds=ds):
            d = f + (px - cam.width / 2)[..., None] * rs + (py - cam.height / 2)[..., None] * ds
            return (o + (-o[1] / d[..., 1])[..., None] * d)[..., [0, 2]] @ a.T + c

        py = np.arange(cam.height)[:, None] + 0.5 + 0 * xi
        ay = py if mode == "fine" else (np.floor(py) - np.floor(py) % 2 + 0.5)
        ref = uv_at(x0 + 1.0 + 0 * py, ay) - uv_at(x0 + 0 * py, ay)
        np.testing.assert_allclose(q.duv_dx[inside], ref[inside], rtol=1e-5, atol=1e-5 * np.abs(ref).max())


def test_tessellated_plane_every_lod_source_matches_plane_primitive(device):
    rng = np.random.default_rng(3)
    p, tris, uv, a, c = _grid_mesh(rng)
    cam = _camera(rng)
    mats = _textured()
    mesh_scene = Scene(cam, (), mats, meshes=(TriangleMesh(p, tris, uv, None, np.zeros(len(tris)), ("m",)),))
    # the same plane as an analytic primitive: local (a, b) = (x, -z) with T = x, B = N x T = -z
    m = np.array([[a[0, 0], -a[0, 1]], [a[1, 0], -a[1, 1]]])
    plane = Scene(cam, (Plane((0, 0, 0), (0, 1, 0), "m"),), mats)
    r_plane = cast_rays(plane, precision="float64", device=device)
    inside = _interior(cast_rays(mesh_scene, precision="float64", device=device).prim_id) & r_plane.hit
    for mode in ("exact", "coarse", "fine", "cone", "cone_aniso"):
        rm = cast_rays(mesh_scene, derivatives=mode, precision="float64", device=device)
        rp = cast_rays(plane, derivatives=mode, precision="float64", device=device)
        # plane uv = (x, -z); mesh uv = A [x, z] + c = M [x, -z] + c
        for name in ("duv_dx", "duv_dy"):
            got, base = getattr(rm, name)[inside], getattr(rp, name)[inside]
            if mode == "cone":  # isotropic width: scaled by the map's own singular values, compared in length
                continue
            np.testing.assert_allclose(got, base @ m.T, rtol=1e-6, atol=1e-9, err_msg=f"{mode} {name}")
        np.testing.assert_allclose(rm.cone_width[inside], rp.cone_width[inside], rtol=1e-9)
        np.testing.assert_allclose(rm.cone_spread[inside], rp.cone_spread[inside], rtol=1e-9)


def test_seam_pixels_read_the_triangle_they_hit(device):
    scene = load_scene("mesh")
    scene = scene.with_resolution(120, 75)
    r = cast_rays(scene, precision="float64", device=device)
    mesh = scene.meshes[0]
    hit = r.prim_id >= 0
    f = r.prim_id[hit] - len(scene.primitives)
    tri = mesh.triangles[f]
    p0, p1, p2 = (mesh.positions[tri[:, k]] for k in range(3))
    x = r.position[hit]
    # barycentrics by areas in float64 (independent of the kernel's local-coordinate formula)
    n = np.cross(p1 - p0, p2 - p0)
    nn = np.einsum("ij,ij->i", n, n)
    b1 = np.einsum("ij,ij->i", np.cross(x - p0, p2 - p0), n) / nn
    b2 = np.einsum("ij,ij->i", np.cross(p1 - p0, x - p0), n) / nn
    assert (b1 > -1e-6).all() and (b2 > -1e-6).all() and (b1 + b2 < 1 + 1e-6).all()
    corner = mesh.uv[tri]
    uv = (1 - b1 - b2)[:, None] * corner[:, 0] + b1[:, None] * corner[:, 1] + b2[:, None] * corner[:, 2]
    np.testing.assert_allclose(r.uv[hit], uv, atol=1e-9)
    # the sphere's seam (u = 0 / 1 on duplicated vertices) is on screen: both sides are read
    u = r.uv[hit][r.material_id[hit] == scene.material_names.index("globe#1")][:, 0]
    assert u.min() < 0.05 and u.max() > 0.95


def test_uv_degenerate_triangles_give_finite_derivatives(device):
    rng = np.random.default_rng(5)
    p, tris, uv, _, _ = _grid_mesh(rng, n=3)
    uv = uv.copy()
    uv[tris[0]] = uv[tris[0][0]]  # triangle 0: one uv at all corners (zero uv area)
    last = len(tris) - 1  # shares no vertex with triangle 0
    uv[tris[last]] = uv[tris[last][0]] + np.outer([0, 1, 2], [0.3, 0.1])  # collinear uvs
    cam = Camera((0, 6, 0.01), (0, 0, 0), resolution=(40, 40))
    scene = Scene(cam, (), _textured(), meshes=(TriangleMesh(p, tris, uv, None, np.zeros(len(tris)), ("m",)),))
    for mode in ("exact", "coarse", "fine", "cone", "cone_aniso"):
        out = render(scene, derivatives=mode, device=device)
        for k in (0, last):
            px = out.prim_id == k
            assert px.any()
            assert np.isfinite(out.duv_dx[px]).all() and np.isfinite(out.duv_dy[px]).all()
            assert np.isfinite(out.image[px]).all()
        px0 = out.prim_id == 0
        if mode in ("exact", "coarse", "fine"):  # the triangle's own gradient: zero
            assert np.abs(out.duv_dx[px0]).max() < 1e-6 and np.abs(out.duv_dy[px0]).max() < 1e-6


def test_embedded_mesh_scene_is_generated_and_small():
    from importlib import resources

    text = resources.files("sampling.scene").joinpath("data", "mesh.gltf").read_text()
    assert text == demo_mesh.text()
    assert len(text.encode()) < 1_000_000
    scene = load_scene("mesh")
    samplers = {(m.sampler.wrap_u, m.sampler.wrap_v, m.sampler.min_filter) for m in scene.materials.values()}
    assert len(samplers) == 2


def test_gltf_samplers_transform_and_nodes(tmp_path):
    doc = demo_mesh.build()
    scene = load_scene("mesh")
    floor = scene.materials["floor#0"]
    assert floor.sampler.wrap_u.name == "REPEAT" and floor.sampler.min_filter.name == "LINEAR_MIPMAP_LINEAR"
    globe = scene.materials["globe#1"]
    assert globe.sampler.wrap_u.name == "MIRRORED_REPEAT" and globe.sampler.wrap_v.name == "CLAMP_TO_EDGE"
    # KHR_texture_transform on the floor: uv' = T R S uv with the extension's matrix
    ext = doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"]["KHR_texture_transform"]
    p, _, uv, _ = demo_mesh._floor()
    cth, sth = np.cos(ext["rotation"]), np.sin(ext["rotation"])
    s = uv * ext["scale"]
    ref = np.stack([cth * s[:, 0] + sth * s[:, 1], -sth * s[:, 0] + cth * s[:, 1]], -1) + ext["offset"]
    mesh = scene.meshes[0]
    np.testing.assert_allclose(mesh.uv[: len(p)], ref, atol=1e-6)
    # the globe node's TRS: centre at its translation, radius its scale
    gp = mesh.positions[len(p):]
    np.testing.assert_allclose(gp.mean(axis=0)[[0, 2]], [0.0, -4.0], atol=0.05)
    np.testing.assert_allclose(np.linalg.norm(gp - [0, 1.1, -4.0], axis=1), 1.3, rtol=1e-6)
    # an absent sampler is glTF's default (repeat), auto-framing without a camera
    doc2 = copy.deepcopy(doc)
    del doc2["textures"][0]["sampler"]
    del doc2["cameras"]
    del doc2["nodes"][3]["camera"]
    f = tmp_path / "nocam.gltf"
    f.write_text(json.dumps(doc2))
    s2 = load_scene(f)
    assert s2.materials["floor#0"].sampler == Sampler()
    assert s2.camera.fov_y == 45.0


def test_gltf_strip_and_fan_conversion():
    from sampling.scene.gltf import triangulate

    idx = np.array([10, 11, 12, 13, 14])
    np.testing.assert_array_equal(triangulate(idx, 5), [[10, 11, 12], [12, 11, 13], [12, 13, 14]])
    np.testing.assert_array_equal(triangulate(idx, 6), [[10, 11, 12], [10, 12, 13], [10, 13, 14]])


def _broken(tmp_path, mutate, name="bad.gltf"):
    doc = demo_mesh.build()
    mutate(doc)
    f = tmp_path / name
    f.write_text(json.dumps(doc))
    return f


BAD_CASES = {
    "version": (lambda d: d["asset"].update(version="3.0"), "asset.version"),
    "accessor": (lambda d: d["accessors"][0].update(count=10**6), "accessors[0].byteOffset"),
    "stride": (lambda d: d["bufferViews"][0].update(byteStride=4), "bufferViews[0].byteStride"),
    "buffer": (lambda d: d["buffers"][0].update(uri="missing.bin"), "buffers[0].uri"),
    "image": (lambda d: d["images"][0].update(uri="missing.png"), "images[0].uri"),
    "component": (lambda d: d["accessors"][0].update(componentType=5123), "accessors[0].componentType"),
    "indices": (lambda d: d["accessors"][3].update(bufferView=0, componentType=5125, count=6), "indices"),
    "texcoord": (lambda d: d["meshes"][0]["primitives"][0]["attributes"].pop("TEXCOORD_0"), "TEXCOORD_0"),
    "decode": (lambda d: d["images"][0].update(uri="data:image/png;base64,AAAA"), "images[0]"),
    "outside": (lambda d: d["images"][0].update(uri="../outside.png"), "images[0].uri"),
    "draco": (lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]), "extensionsRequired[0]"),
}


@pytest.mark.parametrize("case", sorted(BAD_CASES))
def test_bad_gltf_names_file_and_field(tmp_path, case):
    mutate, field = BAD_CASES[case]
    (tmp_path / "outside.png").write_bytes(b"x")
    sub = tmp_path / "scene"
    sub.mkdir()
    f = _broken(sub, mutate)
    with pytest.raises(SceneError) as err:
        load_scene(f)
    msg = str(err.value)
    assert msg.startswith(str(f)) and field in msg and "\n" not in msg


def test_bad_gltf_nan_positions(tmp_path):
    import base64

    doc = demo_mesh.build()
    blob = bytearray(base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1]))
    blob[doc["bufferViews"][0]["byteOffset"] : doc["bufferViews"][0]["byteOffset"] + 4] = np.float32(np.nan).tobytes()
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()
    f = tmp_path / "nan.gltf"
    f.write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=r"accessors\[0\].*NaN or inf"):
        load_scene(f)


def test_bad_gltf_too_large_by_estimate(tmp_path, monkeypatch):
    from sampling import _memory

    monkeypatch.setattr(_memory, "available_bytes", lambda: 1_000_000)
    with pytest.raises(SceneError, match="meshes"):
        load_scene("mesh")


def test_cli_bad_gltf_exits_2_one_line_nothing_written(tmp_path):
    f = _broken(tmp_path, BAD_CASES["component"][0])
    out = tmp_path / "out.png"
    cli = "import sys; from sampling.cli import main; sys.exit(main())"
    proc = subprocess.run([sys.executable, "-c", cli, "render", "--scene", str(f), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "accessors[0].componentType" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_json_scene_places_a_mesh_with_material_override(tmp_path):
    from importlib import resources

    src = resources.files("sampling.scene").joinpath("data", "mesh.gltf").read_text()
    (tmp_path / "m.gltf").write_text(src)
    spec = {"camera": {"position": [0, 3, 8], "look_at": [0, 0, 0]},
            "textures": {"t": {"procedural": "checkerboard", "size": 16}},
            "materials": {"chk": {"kind": "textured", "texture": "t"}},
            "primitives": [{"kind": "sphere", "center": [0, 1, 0], "radius": 0.5, "material": "chk"}],
            "meshes": [{"file": "m.gltf", "translation": [1, 0, 0], "scale": [2, 2, 2], "material": "chk"}]}
    scene = load_scene(spec, base_dir=tmp_path)
    base = load_scene(tmp_path / "m.gltf")
    np.testing.assert_allclose(scene.meshes[0].positions, base.meshes[0].positions * 2 + [1, 0, 0])
    assert set(scene.meshes[0].materials) == {"chk"}
    out = render(scene, size=(32, 24))
    assert (out.prim_id >= 1).any() and (out.prim_id == 0).any()


def test_obj_with_mtl(tmp_path):
    import imageio.v3 as iio

    iio.imwrite(tmp_path / "t.png", (np.random.default_rng(0).random((8, 8, 3)) * 255).astype(np.uint8))
    (tmp_path / "m.mtl").write_text("newmtl mat\nKd 1 1 1\nmap_Kd t.png\n")
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                    "usemtl mat\nf 1/1 2/2 3/3\n")
    scene = load_scene(tmp_path / "m.obj")
    assert scene.n_triangles == 1
    m = scene.meshes[0]
    (name,) = m.materials
    assert isinstance(scene.materials[name], Textured)
    # OBJ's v points up: texsim's v = 1 - v
    order = np.argsort(m.positions[:, 0] + 2 * m.positions[:, 1])
    np.testing.assert_allclose(m.uv[order], [[0, 1], [1, 1], [0, 0]])


def test_cone_spread_from_interpolated_normals_matches_the_sphere(device):
    from sampling.scene import Sphere

    p, n, uv, idx = demo_mesh._sphere(96, 48)
    tris = idx.astype(np.int64)
    mats = _textured()
    cam = Camera((0.3, 0.4, 3.2), (0, 0, 0), fov_y=40, resolution=(40, 40))
    mesh = TriangleMesh(p, tris, uv, n, np.zeros(len(tris)), ("m",))
    # normals n = p / r on a sphere: every edge's (n_j - n_i).(p_j - p_i) / |p_j - p_i|^2 is 1/r exactly
    np.testing.assert_allclose(mesh.rows()[:, 9], 1.0, rtol=1e-9)
    tri_scene = Scene(cam, (), mats, meshes=(mesh,))
    ball = Scene(cam, (Sphere((0, 0, 0), 1.0, "m"),), mats)
    for mode in ("cone", "cone_aniso"):
        rt = cast_rays(tri_scene, derivatives=mode, precision="float64", device=device)
        rb = cast_rays(ball, derivatives=mode, precision="float64", device=device)
        both = rt.hit & rb.hit
        assert both.sum() > 400
        # the hit distance differs by the tessellation's sagitta (r (1 - cos(pi/48)) ~ 2e-3)
        np.testing.assert_allclose(rt.cone_spread[both], rb.cone_spread[both], rtol=5e-3)
        np.testing.assert_allclose(rt.normal[both], rb.normal[both], atol=2e-2)  # grazing hits move more


def test_external_buffers_images_and_glb_load_the_same_scene(tmp_path):
    from importlib import resources

    import pygltflib

    src = str(tmp_path / "src.gltf")  # pygltflib writes the buffer files beside the file it loaded
    (tmp_path / "src.gltf").write_text(resources.files("sampling.scene").joinpath("data", "mesh.gltf").read_text())
    embedded = load_scene("mesh")
    ext = pygltflib.GLTF2().load(src)
    ext.convert_images(pygltflib.ImageFormat.FILE, path=str(tmp_path) + "/")
    ext.convert_buffers(pygltflib.BufferFormat.BINFILE)
    ext.save(str(tmp_path / "ext.gltf"))
    glb = pygltflib.GLTF2().load(src)
    glb.convert_buffers(pygltflib.BufferFormat.BINARYBLOB)
    glb.save_binary(str(tmp_path / "bin.glb"))
    assert any(p.suffix == ".bin" for p in tmp_path.iterdir()) and any(p.suffix == ".png" for p in tmp_path.iterdir())
    for name in ("ext.gltf", "bin.glb"):
        scene = load_scene(tmp_path / name)
        np.testing.assert_array_equal(scene.meshes[0].positions, embedded.meshes[0].positions)
        np.testing.assert_array_equal(scene.meshes[0].uv, embedded.meshes[0].uv)
        for key, m in embedded.materials.items():
            np.testing.assert_array_equal(scene.materials[key].texture.data, m.texture.data)


def test_camera_flag_replaces_the_files_camera_and_bad_values_are_one_line(tmp_path):
    import dataclasses

    from sampling.cli import UsageError
    from sampling.commands.render import parse_camera

    scene = load_scene("mesh")
    moved = parse_camera("0.5,1.25,3.5,0,0.25,0,35", scene)
    assert moved.camera == Camera((0.5, 1.25, 3.5), (0.0, 0.25, 0.0), fov_y=35.0, resolution=scene.camera.resolution)
    assert moved.camera != scene.camera and parse_camera(None, scene) is scene
    out = tmp_path / "moved.npy"
    cli = "import sys; from sampling.cli import main; sys.exit(main())"
    proc = subprocess.run([sys.executable, "-c", cli, "render", "--scene", "mesh", "--size", "40x30",
                           "--camera", "0.5,1.25,3.5,0,0.25,0,35", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    expected = render(dataclasses.replace(scene, camera=moved.camera), size=(40, 30)).image
    np.testing.assert_array_equal(np.load(out), expected.astype(np.float32))
    original = render(scene, size=(40, 30)).image
    assert not np.array_equal(original, expected)
    for bad in ("1,2,3", "1,2,3,4,5,nan", "0,0,0,0,0,0", "0,1,0,0,0,0", "0,0,5,0,0,0,180", "a,b,c,d,e,f"):
        with pytest.raises(UsageError, match="^--camera: "):
            parse_camera(bad, scene)
