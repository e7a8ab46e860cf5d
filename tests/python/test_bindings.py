"""The stages through the bindings on synthetic scenes, and the errors that name the argument."""

import math

import numpy as np
import pytest

gf = pytest.importorskip("graspfind_cpp")


def box_scene(rows=120, cols=160, boxes=((80, 60, 40),), table=0.6, height=0.05):
    depth = np.full((rows, cols), table, np.float32)
    rgb = np.full((rows, cols, 3), 128, np.uint8)
    for u, v, size in boxes:
        h = size // 2
        depth[v - h : v + h, u - h : u + h] = table - height
        rgb[v - h : v + h, u - h : u + h] = (255, 128, 0)
    return depth, rgb


CAMERA = gf.Camera(fx=500.0, fy=500.0, cx=79.5, cy=59.5)


def test_depth_gradient_has_the_reports_signs():
    u = np.arange(6, dtype=np.float64)[None, :]
    v = np.arange(5, dtype=np.float64)[:, None]
    depth = 1.0 + 0.01 * u + 0.02 * v + 0 * u * v
    g = gf.depth_gradient(depth)
    assert g.gx[2, 3] == pytest.approx(0.01, abs=1e-7)
    assert g.gy[2, 3] == pytest.approx(-0.02, abs=1e-7)  # up positive: depth grows downwards
    assert g.direction[2, 3] == pytest.approx(math.atan2(-0.02, 0.01), abs=1e-6)
    assert g.magnitude[0].max() == 0.0  # the border has no stencil


def test_find_candidates_finds_both_axes_of_a_box():
    depth, rgb = box_scene()
    cands = gf.find_candidates(depth, rgb)
    angles = np.array([c.angle for c in cands])
    assert (np.minimum(angles, np.pi - angles) < 0.1).sum() > 20  # closing vertically
    assert (np.abs(angles - np.pi / 2) < 0.1).sum() > 20  # closing horizontally
    for c in cands:
        assert 60 <= c.center[0] < 100 and 40 <= c.center[1] < 80


def test_hash_scores_equal_brute_force_scores():
    depth, rgb = box_scene(rows=200, cols=300, boxes=((60, 60, 40), (150, 120, 50), (240, 60, 30)))
    cands = gf.find_candidates(depth, rgb)
    fast = gf.score_candidates(cands)
    slow = gf.score_candidates_brute_force(cands)
    assert [(s.support, s.score) for s in fast] == [(s.support, s.score) for s in slow]


def test_select_best_gives_every_box_two_grasps():
    depth, rgb = box_scene(rows=200, cols=300, boxes=((60, 60, 40), (150, 120, 50), (240, 60, 30)))
    cands = gf.find_candidates(depth, rgb)
    best = gf.select_best(cands, gf.score_candidates(cands), n_best=6)
    assert sorted(g.object_id for g in best) == [1, 1, 2, 2, 3, 3]
    assert [g.score for g in best] == sorted((g.score for g in best), reverse=True)


def test_find_grasp_equals_the_stages_chained():
    depth, rgb = box_scene()
    cands = gf.find_candidates(depth, rgb, camera=CAMERA)
    staged = gf.select_best(cands, gf.score_candidates(cands, camera=CAMERA), camera=CAMERA, n_best=4)
    whole = gf.find_grasp(depth, rgb, camera=CAMERA, n_best=4)
    assert [(g.center, g.angle, g.score) for g in staged] == [(g.center, g.angle, g.score) for g in whole]


def test_find_grasp_with_a_camera_gives_metric_width_and_pose():
    depth, rgb = box_scene()
    (g, *_) = gf.find_grasp(depth, rgb, camera=CAMERA)
    assert g.width_m == pytest.approx(g.width_px * 0.55 / 500.0, rel=1e-6)
    pose = np.asarray(g.pose)
    assert pose.shape == (4, 4)
    np.testing.assert_allclose(pose[:3, :3].T @ pose[:3, :3], np.eye(3), atol=1e-9)
    assert pose[2, 3] == pytest.approx(0.55, abs=1e-6)
    assert gf.find_grasp(depth, rgb)[0].pose is None


def test_grasps_to_array_has_the_documented_columns():
    depth, rgb = box_scene()
    grasps = gf.find_grasp(depth, rgb, camera=CAMERA)
    a = gf.grasps_to_array(grasps)
    assert a.shape == (len(grasps), len(gf.GRASP_ARRAY_COLUMNS))
    col = {name: i for i, name in enumerate(gf.GRASP_ARRAY_COLUMNS)}
    assert a[0, col["angle"]] == grasps[0].angle
    assert a[0, col["width_m"]] == grasps[0].width_m


def test_float64_fortran_and_strided_depth_give_the_same_grasps():
    depth, rgb = box_scene()
    ref = [(g.center, g.angle, g.score) for g in gf.find_grasp(depth, rgb)]
    big = np.zeros((240, 320), np.float32)
    big[::2, ::2] = depth
    for variant in (depth.astype(np.float64), np.asfortranarray(depth), big[::2, ::2]):
        assert [(g.center, g.angle, g.score) for g in gf.find_grasp(variant, rgb)] == ref


def test_all_nan_and_all_zero_depth_give_no_grasps():
    assert gf.find_grasp(np.full((40, 50), np.nan, np.float32)) == []
    assert gf.find_grasp(np.zeros((40, 50), np.float32)) == []


def test_find_grasp_rejects_uint16_depth():
    with pytest.raises(ValueError, match="depth"):
        gf.find_grasp(np.zeros((4, 4), np.uint16), None)


@pytest.mark.parametrize(
    "depth, message",
    [
        (np.zeros((4, 4, 1), np.float32), "depth: expected a 2-D"),
        (np.zeros((0, 5), np.float32), "depth: the image is empty"),
        (np.zeros((4, 4), np.int32), "depth: dtype int32"),
    ],
)
def test_find_grasp_rejects_bad_depth_naming_it(depth, message):
    with pytest.raises(ValueError, match=message):
        gf.find_grasp(depth)


def test_find_grasp_rejects_rgb_of_another_size_naming_both_shapes():
    with pytest.raises(ValueError, match=r"rgb: shape \(5, 4\) does not match depth \(4, 4\)"):
        gf.find_grasp(np.ones((4, 4), np.float32), np.zeros((5, 4, 3), np.uint8))


@pytest.mark.parametrize("rgb", [np.zeros((4, 4), np.uint8), np.zeros((4, 4, 3), np.float32), [[1, 2]]])
def test_find_grasp_rejects_bad_rgb_naming_it(rgb):
    with pytest.raises(ValueError, match="rgb"):
        gf.find_grasp(np.ones((4, 4), np.float32), rgb)


@pytest.mark.parametrize("fx, fy", [(0.0, 1.0), (-5.0, 1.0), (1.0, float("nan")), (float("inf"), 1.0)])
def test_camera_rejects_a_bad_focal_length(fx, fy):
    with pytest.raises(ValueError, match="camera: f[xy]"):
        gf.Camera(fx=fx, fy=fy, cx=0.0, cy=0.0)


@pytest.mark.parametrize("n_best", [0, -1])
def test_find_grasp_rejects_a_non_positive_n_best(n_best):
    with pytest.raises(ValueError, match="n_best"):
        gf.find_grasp(np.ones((4, 4), np.float32), n_best=n_best)


@pytest.mark.parametrize(
    "field, value",
    [("edge_threshold", 0.0), ("antipodal_tolerance", 3.0), ("friction_coef", -1.0), ("min_value", 2.0)],
)
def test_find_grasp_rejects_thresholds_out_of_range_naming_the_field(field, value):
    config = gf.Config()
    setattr(config, field, value)
    with pytest.raises(ValueError, match=field):
        gf.find_grasp(np.ones((4, 4), np.float32), config=config)


def test_colour_test_without_rgb_is_an_error_naming_rgb():
    config = gf.Config()
    config.object_test = gf.ObjectTest.color
    with pytest.raises(ValueError, match="rgb"):
        gf.find_grasp(np.ones((4, 4), np.float32), config=config)


def test_config_defaults_are_the_reports_values_but_the_edge_threshold():
    c = gf.Config()
    assert c.edge_threshold == 0.0075  # the report's 0.015 missed objects under 3 cm (types.hpp)
    assert c.antipodal_tolerance == 0.2
    assert c.max_opening_m == 0.10
    assert c.grasps_per_object == 2
    assert c.object_hues == [(345.0, 15.0), (15.0, 40.0), (40.0, 70.0)]
    assert "edge_threshold=0.0075" in repr(c)


def test_config_round_trips_through_json_and_rejects_unknown_keys():
    c = gf.Config()
    c.edge_threshold = 0.02
    c.object_test = gf.ObjectTest.foreground
    back = gf.Config.from_json(c.to_json())
    assert back.edge_threshold == 0.02 and back.object_test == gf.ObjectTest.foreground
    assert gf.Config.from_json("{}").friction_coef == gf.Config().friction_coef
    with pytest.raises(ValueError, match="no_such_knob"):
        gf.Config.from_json('{"no_such_knob": 1}')
    with pytest.raises(ValueError, match="config"):
        gf.Config.from_json("{not json")
