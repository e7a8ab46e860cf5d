"""Odd and bad inputs across the Python boundary (issue 5).

Huge and degenerate frames complete; every dtype the interface does not take is a ValueError that
names the argument; read-only arrays, strided views, negative strides and Fortran order are read in
place and give exactly what a C-contiguous copy gives.
"""

import math
import pickle

import graspfind_cpp as gf
import numpy as np
import pytest

COLOURS = [(220, 30, 30), (240, 140, 20), (230, 220, 40)]  # red, orange, yellow: the report's objects


def boxes_frame(h, w, seed=0, n_boxes=3, size=(20, 50)):
    """A grey table at 0.9 m with coloured boxes 3-8 cm high on it, and a camera looking straight down."""
    rng = np.random.default_rng(seed)
    depth = np.full((h, w), 0.9, np.float32)
    rgb = np.full((h, w, 3), 110, np.uint8)
    for i in range(n_boxes):
        bh = int(rng.integers(min(size[0], h - 1), min(size[1], h - 1) + 1))
        bw = int(rng.integers(min(size[0], w - 1), min(size[1], w - 1) + 1))
        r0, c0 = int(rng.integers(0, h - bh)), int(rng.integers(0, w - bw))
        depth[r0 : r0 + bh, c0 : c0 + bw] = 0.9 - rng.uniform(0.03, 0.08)
        rgb[r0 : r0 + bh, c0 : c0 + bw] = COLOURS[i % 3]
    return depth, rgb, gf.Camera(fx=600.0, fy=600.0, cx=(w - 1) / 2, cy=(h - 1) / 2)


def as_array(grasps):
    return gf.grasps_to_array(grasps)


def assert_same(a, b):
    a, b = as_array(a), as_array(b)
    assert a.shape == b.shape
    np.testing.assert_array_equal(a, b)


def assert_sane(grasps, depth):
    h, w = depth.shape
    for g in grasps:
        u, v = g.center
        assert 0 <= u <= w - 1 and 0 <= v <= h - 1
        assert 0.0 <= g.angle < math.pi
        assert math.isfinite(g.score) and g.width_px > 0
        for pu, pv in (g.p1, g.p2):
            assert 0 <= pu < w and 0 <= pv < h
            z = float(depth[pv, pu])
            assert math.isfinite(z) and z > 0


# --- sizes -------------------------------------------------------------------------------------


def test_a_3840x2160_frame_completes_with_sane_grasps():
    depth, rgb, camera = boxes_frame(2160, 3840, seed=1, n_boxes=6, size=(30, 60))
    grasps = gf.find_grasp(depth, rgb, camera=camera, n_best=6)
    assert 1 <= len(grasps) <= 6
    assert_sane(grasps, depth)
    assert all(g.pose is not None and g.width_m is not None for g in grasps)


@pytest.mark.parametrize("shape", [(1, 1), (1, 2), (1, 300), (300, 1), (2, 1), (2, 2), (2, 300), (300, 2)])
@pytest.mark.parametrize("with_rgb", [False, True])
def test_line_and_tiny_images_give_no_grasps_without_error(shape, with_rgb):
    depth = np.linspace(0.5, 1.0, shape[0] * shape[1], dtype=np.float32).reshape(shape)
    rgb = np.full(shape + (3,), 200, np.uint8) if with_rgb else None
    camera = gf.Camera(fx=600.0, fy=600.0, cx=0.0, cy=0.0)
    assert gf.find_grasp(depth, rgb) == []
    assert gf.find_grasp(depth, rgb, camera=camera) == []
    assert gf.find_candidates(depth, rgb) == []
    assert gf.depth_gradient(depth).magnitude.shape == shape


@pytest.mark.parametrize("fill", [0.0, np.nan, np.inf, -np.inf, -1.0])
def test_frames_without_any_reading_give_no_grasps(fill):
    depth = np.full((40, 50), fill, np.float64)
    assert gf.find_grasp(depth, np.zeros((40, 50, 3), np.uint8)) == []
    assert gf.find_grasp(depth, camera=gf.Camera(fx=500.0, fy=500.0, cx=25.0, cy=20.0)) == []


# --- dtypes ------------------------------------------------------------------------------------

BAD_DTYPES = [
    "int8",
    "int16",
    "int32",
    "int64",
    "uint8",
    "uint16",
    "uint32",
    "uint64",
    "float16",
    "complex64",
    "complex128",
    "bool",
    ">f4",
    ">f8",
    "longdouble",
]


@pytest.mark.parametrize("dtype", BAD_DTYPES)
def test_depth_of_an_unsupported_dtype_is_a_value_error_naming_depth(dtype):
    depth = np.ones((16, 16), dtype=dtype)
    for call in (gf.find_grasp, gf.find_candidates, gf.depth_gradient):
        with pytest.raises(ValueError, match="depth"):
            call(depth)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_an_unpickled_depth_and_rgb_are_read_as_the_originals(scene, dtype):
    # Unpickled arrays carry new dtype objects, equal to numpy's own but not the same object.
    depth, rgb, camera, _ = scene
    depth = depth.astype(dtype)
    depth2, rgb2 = pickle.loads(pickle.dumps((depth, rgb)))
    assert depth2.dtype is not np.dtype(dtype) and rgb2.dtype is not np.dtype(np.uint8)
    expected = gf.grasps_to_array(gf.find_grasp(depth, rgb, camera=camera))
    assert len(expected) > 0
    np.testing.assert_array_equal(gf.grasps_to_array(gf.find_grasp(depth2, rgb2, camera=camera)), expected)


def test_object_depth_is_a_value_error_naming_depth():
    depth = np.empty((4, 4), dtype=object)
    depth[:] = 1.0
    with pytest.raises(ValueError, match="depth"):
        gf.find_grasp(depth)


@pytest.mark.parametrize("dtype", [d for d in BAD_DTYPES if d != "uint8"] + ["float32", "float64"])
def test_rgb_of_an_unsupported_dtype_is_a_value_error_naming_rgb(dtype):
    depth = np.full((16, 16), 0.9, np.float32)
    rgb = np.ones((16, 16, 3), dtype=dtype)
    for call in (gf.find_grasp, gf.find_candidates):
        with pytest.raises(ValueError, match="rgb"):
            call(depth, rgb)


def test_object_rgb_is_a_value_error_naming_rgb():
    rgb = np.empty((4, 4, 3), dtype=object)
    rgb[:] = 1
    with pytest.raises(ValueError, match="rgb"):
        gf.find_grasp(np.ones((4, 4), np.float32), rgb)


@pytest.mark.parametrize(
    "depth",
    [np.ones(16, np.float32), np.ones((2, 4, 4), np.float32), np.ones((), np.float32)],
    ids=["1-D", "3-D", "0-D"],
)
def test_depth_of_the_wrong_rank_is_a_value_error_naming_depth(depth):
    with pytest.raises(ValueError, match="depth"):
        gf.find_grasp(depth)


@pytest.mark.parametrize("shape", [(0, 5), (5, 0), (0, 0)])
def test_empty_depth_is_a_value_error_naming_depth(shape):
    with pytest.raises(ValueError, match="depth"):
        gf.find_grasp(np.zeros(shape, np.float32))


@pytest.mark.parametrize("shape", [(16, 17, 3), (17, 16, 3), (16, 16), (16, 16, 4), (16, 16, 1)])
def test_rgb_of_another_shape_is_a_value_error_naming_rgb(shape):
    with pytest.raises(ValueError, match="rgb"):
        gf.find_grasp(np.ones((16, 16), np.float32), np.zeros(shape, np.uint8))


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_a_bad_focal_length_is_a_value_error_naming_it(bad):
    with pytest.raises(ValueError, match="fx"):
        gf.Camera(fx=bad, fy=500.0, cx=10.0, cy=10.0)


@pytest.mark.parametrize("n_best", [0, -1, -(2**31)])
def test_n_best_below_one_is_a_value_error_naming_it(n_best):
    with pytest.raises(ValueError, match="n_best"):
        gf.find_grasp(np.ones((16, 16), np.float32), n_best=n_best)


@pytest.mark.parametrize("field", ["edge_threshold", "max_opening_px", "similarity_radius_px", "max_opening_m"])
@pytest.mark.parametrize("bad", [math.nan, -1.0, math.inf])
def test_a_bad_config_field_is_a_value_error_naming_it(field, bad):
    config = gf.Config()
    setattr(config, field, bad)
    with pytest.raises(ValueError, match=field):
        gf.find_grasp(np.ones((16, 16), np.float32), config=config)


# --- memory layouts ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def scene():
    depth, rgb, camera = boxes_frame(240, 320, seed=3, n_boxes=4, size=(20, 45))
    reference = {
        "plain": gf.find_grasp(depth, None, n_best=8),
        "rgb_camera": gf.find_grasp(depth, rgb, camera=camera, n_best=8),
    }
    assert len(reference["plain"]) > 0 and len(reference["rgb_camera"]) > 0, "the scene must have grasps"
    return depth, rgb, camera, reference


def read_only(a):
    a = a.copy()
    a.setflags(write=False)
    return a


def strided_view(a, step):
    """A view of `a` with the given element steps into a bigger (zero-filled elsewhere) array."""
    big = np.zeros((a.shape[0] * step[0], a.shape[1] * step[1]) + a.shape[2:], a.dtype)
    big[:: step[0], :: step[1]] = a
    view = big[:: step[0], :: step[1]]
    assert not view.flags.c_contiguous
    return view


def reversed_view(a, axis):
    """A view with a negative stride along `axis` that holds exactly `a`."""
    flipped = np.flip(a, axis).copy()
    view = np.flip(flipped, axis)
    assert view.strides[axis] < 0
    return view


LAYOUTS = {
    "read_only": read_only,
    "fortran": np.asfortranarray,
    "step_2_1": lambda a: strided_view(a, (2, 1)),
    "step_1_3": lambda a: strided_view(a, (1, 3)),
    "step_3_2": lambda a: strided_view(a, (3, 2)),
    "rows_reversed": lambda a: reversed_view(a, 0),
    "cols_reversed": lambda a: reversed_view(a, 1),
    "both_reversed": lambda a: reversed_view(reversed_view(a, 0), 1),
    "read_only_fortran_reversed": lambda a: read_only(np.asfortranarray(a))[::-1][::-1],
}


@pytest.mark.parametrize("layout", list(LAYOUTS))
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_depth_in_any_layout_gives_exactly_the_c_contiguous_result(scene, layout, dtype):
    depth, rgb, camera, reference = scene
    depth = depth.astype(dtype)
    view = LAYOUTS[layout](depth)
    np.testing.assert_array_equal(view, depth)
    c_copy = np.ascontiguousarray(view)
    assert_same(gf.find_grasp(view, None, n_best=8), gf.find_grasp(c_copy, None, n_best=8))
    assert_same(gf.find_grasp(view, rgb, camera=camera, n_best=8), gf.find_grasp(c_copy, rgb, camera=camera, n_best=8))
    if dtype == np.float32:
        assert_same(gf.find_grasp(view, None, n_best=8), reference["plain"])


@pytest.mark.parametrize("layout", list(LAYOUTS) + ["planar"])
def test_rgb_in_any_layout_gives_exactly_the_c_contiguous_result(scene, layout):
    depth, rgb, camera, reference = scene
    if layout == "planar":  # (3, H, W) channel planes seen as (H, W, 3)
        view = np.ascontiguousarray(rgb.transpose(2, 0, 1)).transpose(1, 2, 0)
    else:
        view = LAYOUTS[layout](rgb)
    np.testing.assert_array_equal(view, rgb)
    assert_same(gf.find_grasp(depth, view, camera=camera, n_best=8), reference["rgb_camera"])


def test_a_depth_view_into_a_bigger_frame_reads_only_the_view(scene):
    depth, rgb, camera, _ = scene
    big = np.full((depth.shape[0] + 20, depth.shape[1] + 30), np.nan, depth.dtype)
    big[10:-10, 15:-15] = depth
    view = big[10:-10, 15:-15]
    assert_same(gf.find_grasp(view, rgb, camera=camera), gf.find_grasp(depth.copy(), rgb, camera=camera))


def test_inputs_are_not_modified(scene):
    depth, rgb, camera, _ = scene
    d, c = depth.copy(), rgb.copy()
    gf.find_grasp(d, c, camera=camera)
    np.testing.assert_array_equal(d, depth)
    np.testing.assert_array_equal(c, rgb)


# --- units: uint16 depth with depth_scale (issue 12) -------------------------------------------


def millimetre_frame(scale=0.001, h=120, w=160):
    """A table at 0.6 m with two boxes 5 cm tall, in integer units of `scale` metres, and a camera."""
    units = np.full((h, w), round(0.6 / scale), np.uint16)
    units[30:70, 20:60] = round(0.55 / scale)
    units[50:90, 90:130] = round(0.55 / scale)
    units[0:4, 0:4] = 0  # no reading
    return units, gf.Camera(fx=300.0, fy=300.0, cx=(w - 1) / 2, cy=(h - 1) / 2)


def test_uint16_depth_with_a_scale_is_the_float32_metres_it_stands_for():
    units, camera = millimetre_frame()
    metres = (units * 0.001).astype(np.float32)  # in double, rounded once to float32, as the core does
    for kwargs in ({}, {"camera": camera}):
        expected = gf.grasps_to_array(gf.find_grasp(metres, **kwargs))
        assert len(expected) > 0
        np.testing.assert_array_equal(gf.grasps_to_array(gf.find_grasp(units, depth_scale=0.001, **kwargs)), expected)
    candidates = gf.find_candidates(units, camera=camera, depth_scale=0.001)
    assert [c.center for c in candidates] == [c.center for c in gf.find_candidates(metres, camera=camera)]


def test_find_grasp_explained_takes_what_find_grasp_takes_and_gives_its_grasps():
    # uint16 depth with its scale, and a camera pose: the grasps are find_grasp's, world poses too.
    units, camera = millimetre_frame()
    pose = np.eye(4)
    pose[:3, 3] = (0.1, -0.2, 0.9)
    kwargs = {"camera": camera, "camera_pose": pose, "depth_scale": 0.001}
    grasps, explanation = gf.find_grasp_explained(units, **kwargs)
    expected = gf.find_grasp(units, **kwargs)
    assert len(expected) > 0 and explanation.grasps == len(expected)
    # Each grasp that fits was tested as it was chosen; each that does not, set aside first.
    fitting = sum(g.clearance_passed for g in grasps)
    assert explanation.clearance_failed >= len(grasps) - fitting
    assert explanation.clearance_tested >= fitting + explanation.clearance_failed
    np.testing.assert_array_equal(gf.grasps_to_array(grasps), gf.grasps_to_array(expected))
    np.testing.assert_array_equal([g.pose_world for g in grasps], [g.pose_world for g in expected])
    for call in (gf.find_grasp, gf.find_grasp_explained):
        with pytest.raises(ValueError, match=r"depth: uint16 depth needs depth_scale"):
            call(units, camera=camera)
        with pytest.raises(ValueError, match="camera_pose: needs a camera"):
            call(units, camera_pose=pose, depth_scale=0.001)


def test_tenths_of_a_millimetre_with_their_scale_find_what_millimetres_find():
    mm, camera = millimetre_frame(0.001)
    tenths, _ = millimetre_frame(0.0001)
    a = gf.find_grasp(mm, camera=camera, depth_scale=0.001)
    b = gf.find_grasp(tenths, camera=camera, depth_scale=0.0001)
    assert len(a) > 0
    assert [g.center for g in a] == [g.center for g in b]


def test_uint16_depth_is_read_in_place_whatever_its_strides():
    units, camera = millimetre_frame()
    expected = gf.grasps_to_array(gf.find_grasp(units, camera=camera, depth_scale=0.001))
    fortran = np.asfortranarray(units)
    padded = np.zeros((units.shape[0], units.shape[1] * 2), np.uint16)[:, ::2]
    padded[:] = units
    for view in (fortran, padded):
        np.testing.assert_array_equal(
            gf.grasps_to_array(gf.find_grasp(view, camera=camera, depth_scale=0.001)), expected
        )


def test_uint16_depth_without_a_scale_is_a_value_error_suggesting_the_common_ones():
    units, _ = millimetre_frame()
    for call in (gf.find_grasp, gf.find_candidates):
        with pytest.raises(ValueError, match=r"depth: uint16 depth needs depth_scale.*0\.001.*0\.0001"):
            call(units)


@pytest.mark.parametrize("scale", [0.0, -0.001, math.nan, math.inf])
def test_a_depth_scale_that_is_not_positive_and_finite_is_a_value_error_naming_it(scale):
    units, _ = millimetre_frame()
    for call in (gf.find_grasp, gf.find_candidates):
        with pytest.raises(ValueError, match="depth_scale: must be positive and finite"):
            call(units, depth_scale=scale)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_float_depth_with_a_scale_is_a_value_error(dtype):
    # Float depth is metres already: scaling it again would be silently wrong.
    depth = np.full((16, 16), 0.6, dtype)
    for call in (gf.find_grasp, gf.find_candidates):
        with pytest.raises(ValueError, match="depth_scale: only for uint16 depth"):
            call(depth, depth_scale=0.001)


def test_float_depth_in_millimetres_is_a_value_error_suggesting_a_scale():
    units, _ = millimetre_frame()
    for call in (gf.find_grasp, gf.find_candidates):
        with pytest.raises(ValueError, match=r"median valid depth is 600, implausible for metres.*depth_scale.*0\.001"):
            call(units.astype(np.float32))


def test_uint16_depth_of_a_wrong_shape_is_a_value_error_naming_depth():
    with pytest.raises(ValueError, match="depth: expected a 2-D"):
        gf.find_grasp(np.zeros((4, 4, 1), np.uint16), depth_scale=0.001)
    with pytest.raises(ValueError, match="depth: the image is empty"):
        gf.find_grasp(np.zeros((0, 4), np.uint16), depth_scale=0.001)


def test_an_all_holes_uint16_frame_gives_no_grasps():
    assert gf.find_grasp(np.zeros((40, 50), np.uint16), depth_scale=0.001) == []
