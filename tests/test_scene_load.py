"""Scene files: the embedded scenes, JSON/TOML loading, and errors that name the key or file."""

import copy
import json
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from sampling.cli import main
from sampling.scene import EMBEDDED_SCENES, Camera, SceneError, Textured, load_scene

MINIMAL = {
    "camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "fov_y": 50, "resolution": [16, 12]},
    "textures": {"checker": {"procedural": "checkerboard", "params": {"checks": 4}, "size": [32, 32]}},
    "materials": {
        "floor": {"kind": "textured", "texture": "checker", "sampler": {"wrap_u": "clamp_to_edge"}},
        "chrome": {"kind": "mirror"},
    },
    "primitives": [
        {"kind": "plane", "point": [0, 0, 0], "normal": [0, 1, 0], "material": "floor", "uv": {"scale": [0.5, 0.5]}},
        {"kind": "sphere", "center": [0, 1, 0], "radius": 0.5, "material": "chrome"},
    ],
    "background": {"kind": "color", "color": [0.1, 0.2, 0.3]},
}


def edited(path, value=None, delete=False):
    """MINIMAL with the key at ``path`` (a list of keys/indices) set to ``value`` or deleted."""
    d = copy.deepcopy(MINIMAL)
    node = d
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize("name", EMBEDDED_SCENES)
def test_embedded_scenes_load(name):
    scene = load_scene(name)
    assert scene.name == name
    kinds = {m.kind for m in scene.materials.values()}
    assert "textured" in kinds
    if name == "mesh":  # a glTF file: triangles, no analytic primitive (tests/test_mesh.py)
        assert scene.n_triangles > 1000 and not scene.primitives
        return
    assert len(scene.primitives) >= 2
    if name != "plane":
        assert {"mirror", "diffuse"} <= kinds and scene.environment is not None


def test_textures_are_shared_between_materials():
    d = edited(["materials", "floor2"], {"kind": "textured", "texture": "checker"})
    scene = load_scene(d)
    assert scene.materials["floor"].texture is scene.materials["floor2"].texture
    assert isinstance(scene.materials["floor"], Textured)
    assert scene.materials["floor"].sampler.wrap_u.name == "CLAMP_TO_EDGE"


def test_json_file_with_relative_texture_path(tmp_path):
    img = (np.random.default_rng(0).random((8, 8, 3)) * 255).astype(np.uint8)
    (tmp_path / "tex").mkdir()
    iio.imwrite(tmp_path / "tex" / "img.png", img)
    d = edited(["textures", "photo"], {"path": "tex/img.png", "color_space": "srgb"})
    d["materials"]["floor"]["texture"] = "photo"
    f = tmp_path / "scene.json"
    f.write_text(json.dumps(d))
    scene = load_scene(f)
    tex = scene.materials["floor"].texture
    assert (tex.width, tex.height, tex.channels) == (8, 8, 3)
    assert scene.name == "scene"


@pytest.mark.skipif(sys.version_info < (3, 11), reason="tomllib is Python >= 3.11")
def test_toml_scene_equals_json(tmp_path):
    toml = """
name = "t"
[camera]
position = [0, 1, 3]
look_at = [0, 0, 0]
fov_y = 50
resolution = [16, 12]
[textures.checker]
procedural = "checkerboard"
params = { checks = 4 }
size = [32, 32]
[materials.floor]
kind = "textured"
texture = "checker"
[materials.floor.sampler]
wrap_u = "clamp_to_edge"
[materials.chrome]
kind = "mirror"
[[primitives]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
uv = { scale = [0.5, 0.5] }
[[primitives]]
kind = "sphere"
center = [0, 1, 0]
radius = 0.5
material = "chrome"
[background]
kind = "color"
color = [0.1, 0.2, 0.3]
"""
    f = tmp_path / "s.toml"
    f.write_text(toml)
    a, b = load_scene(f), load_scene(MINIMAL)
    assert a.camera == b.camera and a.primitives == b.primitives and a.background == b.background
    assert a.name == "t"


BAD = [
    (edited(["colour"], 1), "colour", "unknown key"),
    (edited(["camera", "fov"], 40), "camera.fov", "unknown key"),
    (edited(["camera", "fov_y"], 0), "camera.fov_y", "(0, 180)"),
    (edited(["camera", "fov_y"], 180), "camera.fov_y", "(0, 180)"),
    (edited(["camera", "up"], [0, -1, -3]), "camera.up", "parallel"),
    (edited(["camera", "look_at"], [0, 1, 3]), "camera.look_at", "differ"),
    (edited(["camera", "resolution"], [0, 10]), "camera.resolution[0]", ">= 1"),
    (edited(["camera", "position"], [0, 1]), "camera.position", "3 numbers"),
    (edited(["camera", "position"], delete=True), "camera.position", "missing"),
    (edited(["camera"], delete=True), "camera", "missing"),
    (edited(["primitives", 1, "radius"], 0), "primitives[1].radius", "> 0"),
    (edited(["primitives", 1, "radius"], delete=True), "primitives[1].radius", "missing"),
    (edited(["primitives", 1, "radus"], 1), "primitives[1].radus", "unknown key"),
    (edited(["primitives", 0, "kind"], "cube"), "primitives[0].kind", "expected one of"),
    (edited(["primitives", 0, "material"], "gold"), "primitives[0].material", "unknown material"),
    (edited(["primitives", 0, "normal"], [0, 0, 0]), "primitives[0].normal", "non-zero"),
    (edited(["primitives", 0, "uv", "skew"], 1), "primitives[0].uv.skew", "unknown key"),
    (edited(["primitives", 0, "uv", "scale"], [0, 1]), "primitives[0].uv.scale", "non-zero"),
    (edited(["primitives", 0, "center"], [0, 0, 0]), "primitives[0].center", "unknown key"),
    (edited(["primitives"], {}), "primitives", "list"),
    (edited(["materials", "floor", "kind"], "glass"), "materials.floor.kind", "expected one of"),
    (edited(["materials", "floor", "texture"], "wood"), "materials.floor.texture", "unknown texture"),
    (edited(["materials", "floor", "tint"], [1, 1, 1]), "materials.floor.tint", "unknown key"),
    (edited(["materials", "floor", "sampler", "wrap_w"], "repeat"), "materials.floor.sampler.wrap_w", "unknown key"),
    (
        edited(["materials", "floor", "sampler", "min_filter"], "bicubic"),
        "materials.floor.sampler.min_filter",
        "unknown value",
    ),
    (edited(["materials", "chrome", "tint"], [1, -1, 1]), "materials.chrome.tint", ">= 0"),
    (edited(["textures", "checker", "procedural"], "plaid"), "textures.checker.procedural", "unknown procedural"),
    (edited(["textures", "checker", "params"], {"squares": 3}), "textures.checker.params", "squares"),
    (edited(["textures", "checker", "size"], [0, 4]), "textures.checker.size", "positive"),
    (edited(["textures", "checker", "path"], "x.png"), "textures.checker", "exactly one"),
    (edited(["background", "kind"], "gradient"), "background.kind", "expected one of"),
    (edited(["background", "kind"], "environment"), "background.color", "unknown key"),
    (edited(["background"], {"kind": "environment"}), "background.kind", "environment"),
    (edited(["environment"], {"source": "missing.hdr"}), "environment.source", "not found"),
    (edited(["environment"], {"source": "sky", "blur": 1}), "environment.blur", "unknown key"),
]


@pytest.mark.parametrize("data,key,words", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_scene_names_the_key(data, key, words):
    with pytest.raises(SceneError) as info:
        load_scene(data)
    msg = str(info.value)
    assert f"{key}: " in msg or f"{key} " in msg or msg.endswith(key), msg
    assert words in msg, msg


def test_missing_texture_file_names_key_and_file(tmp_path):
    d = edited(["textures", "photo"], {"path": "nope/missing.png"})
    d["materials"]["floor"]["texture"] = "photo"
    f = tmp_path / "s.json"
    f.write_text(json.dumps(d))
    with pytest.raises(SceneError) as info:
        load_scene(f)
    msg = str(info.value)
    assert str(f) in msg and "textures.photo.path" in msg and str(tmp_path / "nope" / "missing.png") in msg
    assert info.value.key == "textures.photo.path" and info.value.file == str(f)


def test_unreadable_texture_and_bad_files(tmp_path):
    (tmp_path / "junk.png").write_bytes(b"not a png")
    d = edited(["textures", "photo"], {"path": "junk.png"})
    d["materials"]["floor"]["texture"] = "photo"
    with pytest.raises(SceneError, match="textures.photo.path: can't load texture"):
        load_scene(d, base_dir=tmp_path)
    (tmp_path / "broken.json").write_text("{ not json")
    with pytest.raises(SceneError, match="broken.json: invalid JSON"):
        load_scene(tmp_path / "broken.json")
    with pytest.raises(SceneError, match="scene file not found"):
        load_scene(tmp_path / "nope.json")
    with pytest.raises(SceneError, match="embedded scenes"):
        load_scene("planes")
    (tmp_path / "s.yaml").write_text("a: 1")
    with pytest.raises(SceneError, match="unknown scene format"):
        load_scene(tmp_path / "s.yaml")


def test_camera_errors_name_the_argument():
    with pytest.raises(ValueError, match="^fov_y: "):
        Camera((0, 0, 0), (0, 0, -1), fov_y=0)
    with pytest.raises(ValueError, match="^up: "):
        Camera((0, 0, 0), (0, 2, 0), up=(0, 1, 0))
    with pytest.raises(TypeError, match=r"^position\[1\]: "):
        Camera((0, "a", 0), (0, 0, -1))


# ---------------------------------------------------------------- texsim render
def run_cli(capsys, *args):
    rc = main(["render", *args])
    return rc, capsys.readouterr()


def test_render_cli_writes_png(tmp_path, capsys):
    out = tmp_path / "img.png"
    rc, cap = run_cli(capsys, "--scene", "plane", "--size", "24x16", "--out", str(out), "--filter", "trilinear")
    assert rc == 0, cap.err
    img = iio.imread(out)
    assert img.shape == (16, 24, 3) and img.dtype == np.uint8
    assert "wrote" in cap.out
    assert [p.name for p in tmp_path.iterdir()] == ["img.png"]  # no temporary files left


@pytest.mark.parametrize("ext", [".npy", ".exr"])
def test_render_cli_float_outputs(tmp_path, capsys, ext):
    out = tmp_path / f"img{ext}"
    rc, cap = run_cli(capsys, "--scene", "spheres", "--size", "12x10", "--out", str(out))
    assert rc == 0, cap.err
    if ext == ".npy":
        img = np.load(out)
        assert img.shape == (10, 12, 3) and img.dtype == np.float32
    else:
        import OpenEXR

        with OpenEXR.File(str(out)) as f:
            rgb = f.channels()["RGB"].pixels
        assert rgb.shape == (10, 12, 3) and rgb.dtype == np.float32


def bad_scene_file(tmp_path, data):
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    return str(f)


@pytest.mark.parametrize(
    "make_args,words",
    [
        (lambda t: ["--scene", bad_scene_file(t, edited(["camera", "fov_y"], 0))], "camera.fov_y"),
        (lambda t: ["--scene", bad_scene_file(t, edited(["camera", "up"], [0, -1, -3]))], "camera.up"),
        (lambda t: ["--scene", bad_scene_file(t, edited(["primitives", 0, "colour"], 1))], "primitives[0].colour"),
        (lambda t: ["--scene", bad_scene_file(t, edited(["textures", "checker"], {"path": "gone.png"}))], "gone.png"),
        (lambda t: ["--scene", str(t / "missing.json")], "missing.json"),
        (lambda t: ["--scene", "planes"], "planes"),
        (lambda t: ["--size", "64"], "--size"),
        (lambda t: ["--size", "0x5"], "--size"),
        (lambda t: ["--filter", "bicubic"], "--filter"),
        (lambda t: ["--filter", "aniso0"], "--filter"),
        (lambda t: ["--derivatives", "central"], "derivatives"),
    ],
)
def test_render_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, make_args, words):
    out = tmp_path / "out" / "img.png"
    out.parent.mkdir()
    rc, cap = run_cli(capsys, *make_args(tmp_path), "--out", str(out))
    assert rc == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("texsim: error: ") and words in lines[0], cap.err
    assert list(out.parent.iterdir()) == []


@pytest.mark.parametrize("out", ["img.jpg", "missing_dir/img.png"])
def test_render_cli_bad_out(tmp_path, capsys, out):
    rc, cap = run_cli(capsys, "--scene", "plane", "--out", str(tmp_path / out))
    assert rc == 2 and "--out" in cap.err
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_no_file(tmp_path, monkeypatch):
    import imageio.v3

    from sampling.scene import write_image

    def half_write(path, data, **kw):
        with open(path, "wb") as f:
            f.write(b"\x89PNG partial")
        raise OSError("disk full")

    monkeypatch.setattr(imageio.v3, "imwrite", half_write)
    with pytest.raises(OSError, match="disk full"):
        write_image(tmp_path / "x.png", np.zeros((2, 2, 3), np.float32))
    assert list(tmp_path.iterdir()) == []
