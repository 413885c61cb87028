"""Bad arguments get an error that starts with the argument's name (no Warp, NumPy or Python internals)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sampling
from sampling import Sampler, Texture
from sampling.environment.cubemap import CubeMap
from sampling.sample_cube import sample_cube

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
CUBE = CubeMap(np.zeros((6, 4, 4, 1), np.float32))


def test_sample_cube_names_stats_and_device():
    with pytest.raises(TypeError, match="^stats: "):
        sample_cube(CUBE, None, [[1.0, 0.0, 0.0]], stats="yes")
    with pytest.raises(ValueError, match="^device: "):
        sample_cube(CUBE, None, [[1.0, 0.0, 0.0]], device="gpu7")


@pytest.mark.parametrize("levels", [5, "abc", 2.5])
def test_cube_mip_levels_must_be_a_list(levels):
    """'int' object is not iterable."""
    with pytest.raises(TypeError, match="^mip_levels: expected a list"):
        CubeMap(np.zeros((6, 4, 4, 1), np.float32), mip_levels=levels)


@pytest.mark.parametrize("name", ["lod_bias", "min_lod", "max_lod", "max_anisotropy"])
def test_huge_integers_for_sampler_numbers_name_the_argument(name):
    """A bare OverflowError: int too large to convert to float."""
    with pytest.raises(ValueError, match=f"^{name}: "):
        Sampler(**{name: 10**400})


@pytest.mark.parametrize("size", [(2.5, 3), (3, 2.5), ("4", 4), (True, 4), (float("nan"), 4), (10**400, 4)])
def test_footprint_size_pairs_must_be_integers(size):
    """(2.5, 3) was truncated to a width of 2."""
    d = np.zeros((1, 2), np.float32)
    with pytest.raises((TypeError, ValueError), match="^texture: "):
        sampling.footprint(size, d, d)


def _uv(x, y):
    return np.stack([x / 8, y / 8], -1)


@pytest.mark.parametrize(
    "kwargs,name",
    [({"shape": 5}, "shape"), ({"shape": (4, "a")}, "shape"), ({"shape": (4.5, 4)}, "shape"),
     ({"samples": "16"}, "samples"), ({"samples": 16.5}, "samples"), ({"replicates": None}, "replicates"),
     ({"samples_per_texel": float("nan")}, "samples_per_texel"), ({"samples_per_texel": 0}, "samples_per_texel"),
     ({"target_error": -1.0}, "target_error"), ({"target_error": "small"}, "target_error"),
     ({"max_rounds": 0}, "max_rounds"), ({"wrap": "repeat"}, "wrap"), ({"wrap": ("repeat",)}, "wrap"),
     ({"border_color": (1, 2, 3, 4, 5, 6)}, "border_color"), ({"border_color": "red"}, "border_color"),
     ({"seed": 1.5}, "seed"), ({"signal_size": (0, 4)}, "signal_size")],
)  # fmt: skip
def test_reference_errors_name_the_argument(kwargs, name):
    from sampling.reference import reference

    args = {"shape": (4, 4), **kwargs}
    shape = args.pop("shape")
    with pytest.raises((TypeError, ValueError), match=f"^{name}: "):
        reference(np.zeros((4, 4)), _uv, shape, **args)


def test_reference_uv_fn_must_be_callable():
    from sampling.reference import reference

    with pytest.raises(TypeError, match="^uv_fn: "):
        reference(np.zeros((4, 4)), None, (4, 4))


def test_a_texture_path_that_is_a_folder_says_so(tmp_path):
    (tmp_path / "a_folder.png").mkdir()
    with pytest.raises(FileNotFoundError, match="a_folder.png is a folder, not an image file"):
        Texture.from_file(tmp_path / "a_folder.png")
    from sampling.environment.hdr_files import read_hdr

    (tmp_path / "sky.hdr").mkdir()
    with pytest.raises(FileNotFoundError, match="sky.hdr is a folder, not an image file"):
        read_hdr(tmp_path / "sky.hdr")


def test_latlong_errors_name_the_callers_arguments():
    env = sampling.LatLongMap(np.zeros((4, 8, 3), np.float32))
    d = [[0.0, 0.0, 1.0]]
    with pytest.raises(ValueError, match="^lod: give either lod or the derivatives ddir_dx/ddir_dy"):
        sampling.sample_latlong(env, None, d, d, d, lod=1.0)
    with pytest.raises(ValueError, match=r"^ddir_dx: shape \(2, 3\) does not match direction's"):
        sampling.sample_latlong(env, None, d, [[0.0, 0.0, 1.0]] * 2, [[0.0, 0.0, 1.0]] * 2)


ODD_VALUES = st.one_of(st.integers(-(10**400), 10**400), st.floats(allow_nan=True), st.text(max_size=3),
                       st.none(), st.booleans(), st.lists(st.integers(0, 3), max_size=3))  # fmt: skip


@SETTINGS
@given(name=st.sampled_from(["lod_bias", "min_lod", "max_lod", "max_anisotropy", "ewa_max_texels",
                             "border_color", "min_filter", "wrap_u", "anisotropy"]), value=ODD_VALUES)  # fmt: skip
def test_any_sampler_value_is_accepted_or_rejected_by_name(name, value):
    """Property: whatever a field is given, the Sampler is built or the error starts with the field's name."""
    try:
        Sampler(**{name: value})
    except (TypeError, ValueError) as exc:
        assert str(exc).startswith(f"{name}") or str(exc).startswith("min_lod ("), str(exc)
