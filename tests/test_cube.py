import imageio.v3 as iio
import numpy as np
import pytest

from sampling.environment.cube_faces import cube_texel_directions
from sampling.environment.cubemap import CubeMap, texel_footprints
from sampling.environment.hdr_files import write_hdr
from sampling.environment.latlong import latlong_to_direction
from sampling.sample_cube import sample_cube


def test_from_array_and_properties():
    faces = np.random.default_rng(0).uniform(size=(6, 8, 8, 3)).astype(np.float32)
    cube = CubeMap(faces, name="t")
    assert (cube.size, cube.channels, cube.num_levels) == (8, 3, 4)
    np.testing.assert_array_equal(cube.faces, faces)
    assert cube.level(3).shape == (6, 1, 1, 3)
    # Per-face box mips: level 1 of each face is the 2x2 mean of that face alone.
    np.testing.assert_allclose(cube.level(1)[2], faces[2].reshape(4, 2, 4, 2, 3).mean(axis=(1, 3)), rtol=1e-6)
    assert CubeMap(np.ones((6, 4, 4), np.float32)).channels == 1


def test_explicit_mip_levels():
    rng = np.random.default_rng(1)
    l0 = rng.uniform(size=(6, 4, 4, 2)).astype(np.float32)
    l1 = rng.uniform(size=(6, 2, 2, 2)).astype(np.float32)
    cube = CubeMap(l0, mip_levels=[l1])
    np.testing.assert_array_equal(cube.level(1), l1)
    np.testing.assert_allclose(cube.level(2)[:, 0, 0], l1.mean(axis=(1, 2)), rtol=1e-6)
    with pytest.raises(ValueError, match="mip_levels"):
        CubeMap(l0, mip_levels=[rng.uniform(size=(6, 3, 3, 2)).astype(np.float32)])
    with pytest.raises(ValueError, match="mip_levels"):
        CubeMap(l0, mip_levels=[l1[:5]])


def test_from_six_files(tmp_path):
    rng = np.random.default_rng(2)
    faces = rng.integers(0, 256, size=(6, 8, 8, 3), dtype=np.uint8)
    paths = []
    for f in range(6):
        p = tmp_path / f"face{f}.png"
        iio.imwrite(p, faces[f])
        paths.append(str(p))
    cube = CubeMap(paths)  # 8-bit files are sRGB, decoded as the 2D path does
    from sampling.texture import srgb_to_linear

    np.testing.assert_allclose(cube.faces, srgb_to_linear(faces / 255.0), atol=1e-6)
    hdr = [tmp_path / f"f{f}.exr" for f in range(6)]
    for f, p in enumerate(hdr):
        write_hdr(p, np.full((4, 4, 3), f + 0.5, np.float32))
    np.testing.assert_array_equal(CubeMap(hdr).faces[:, 0, 0, 0], np.arange(6) + 0.5)
    with pytest.raises(FileNotFoundError, match="faces\\[0\\]"):
        CubeMap([tmp_path / "nope.png"] * 6)


@pytest.mark.parametrize(
    "faces,match",
    [
        (np.ones((5, 4, 4, 3), np.float32), "6 faces"),
        ([np.ones((4, 4, 3), np.float32)] * 7, "6 faces"),
        ([np.ones((4, 4, 3), np.float32)] * 5 + [np.ones((4, 2, 3), np.float32)], r"faces\[5\] \(-Z\).*square"),
        ([np.ones((4, 4, 3), np.float32)] * 3 + [np.ones((2, 2, 3), np.float32)] * 3, r"faces\[3\].*match"),
        ([np.ones((4, 4, 3), np.float32)] * 5 + [np.ones((4, 4, 2), np.float32)], r"faces\[5\].*match"),
        (np.ones((6, 4, 4, 5), np.float32), "faces"),
        (np.full((6, 2, 2, 1), np.nan, np.float32), "non-finite"),
        (np.ones((6, 4), np.float32), "faces"),
    ],
)
def test_bad_faces(faces, match):
    with pytest.raises(ValueError, match=match):
        CubeMap(faces)


def test_bad_face_types():
    with pytest.raises(TypeError, match="faces"):
        CubeMap("sky.png")
    with pytest.raises(TypeError, match=r"faces\[2\]"):
        CubeMap([np.ones((2, 2))] * 2 + [3] + [np.ones((2, 2))] * 3)


def test_equirect_round_trip_on_a_smooth_function():
    def f(d):
        return np.stack([1.0 + d[..., 0], 2.0 + d[..., 1] * d[..., 2], 1.5 + 0.5 * d[..., 1]], -1)

    w, h = 256, 128
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    uu, vv = np.meshgrid(u, v)
    image = f(latlong_to_direction(uu, vv)).astype(np.float32)
    cube = CubeMap.from_equirect(image, 32)
    np.testing.assert_allclose(cube.faces, f(cube_texel_directions(32)), atol=0.02)
    back = cube.to_equirect(w)
    assert back.shape == (h, w, 3)
    np.testing.assert_allclose(back, image, atol=0.03)


def test_texel_footprints_are_one_texel_steps():
    d, dx, dy = texel_footprints(8)
    s = d[2, 3, 4] + dx[2, 3, 4]
    np.testing.assert_allclose(s, d[2, 3, 5])
    np.testing.assert_allclose(d[4, 3, 4] + dy[4, 3, 4], d[4, 4, 4])
    # lookups at texel centres with one-texel footprints read level 0 at λ = 0 (ρ = 1 at the centre)
    cube = CubeMap(np.random.default_rng(3).uniform(size=(6, 8, 8, 1)).astype(np.float32))
    _, st = sample_cube(cube, None, d[4, 4:5, 4], dx[4, 4:5, 4], dy[4, 4:5, 4], stats=True)
    assert abs(st.lod[0]) < 0.01
