"""The gripper model in gf.Config and the clearance each Grasp reports, across the boundary."""

import graspfind_cpp as gf
import numpy as np
import pytest


def block_and_neighbour(gap_m, fx=500.0, table_m=0.6):
    """A 4 cm block 5 cm tall, and a 3 cm box of the same height gap_m beside it along u."""
    depth = np.full((200, 260), table_m, np.float32)
    top = table_m - 0.05
    px = fx / top
    u0, u1 = int(130 - 0.02 * px), int(130 + 0.02 * px)
    depth[70:130, u0:u1] = top
    n0 = u1 + int(round(gap_m * px))
    depth[70:130, n0 : n0 + int(0.03 * px)] = top
    return depth, gf.Camera(fx=fx, fy=fx, cx=129.5, cy=99.5)


def test_config_describes_the_gripper_in_metres():
    c = gf.Config()
    assert (c.max_opening_m, c.finger_pad_width_m, c.finger_thickness_m) == (0.10, 0.02, 0.012)
    # Reported on every grasp, dropping is asked for (README: on and off, measured on the everyday
    # scenes and the real frames).
    assert (c.finger_depth_m, c.clearance_margin_m, c.require_clearance) == (0.015, 0.005, False)
    assert c.min_closing_depth_m == 0.005
    # The palm across the fingers' tops, and where the gripper starts: the trials' gripper's.
    assert (c.palm_width_m, c.approach_distance_m, c.lateral_margin_m) == (0.124, 0.10, 0.002)
    c.require_clearance = True
    back = gf.Config.from_json(c.to_json())
    assert back.finger_depth_m == c.finger_depth_m and back.require_clearance


@pytest.mark.parametrize(
    "field, value",
    [
        ("finger_pad_width_m", 0.11),
        ("clearance_margin_m", -0.001),
        ("finger_depth_m", 0.0),
        ("min_closing_depth_m", 0.0),
        ("min_closing_depth_m", 0.02),
        ("palm_width_m", -0.01),
        ("approach_distance_m", float("nan")),
        ("lateral_margin_m", -0.001),
    ],
    ids=[
        "pad wider than the opening",
        "negative clearance",
        "zero depth",
        "zero minimum closing depth",
        "minimum closing depth below the fingertips",
        "negative palm",
        "no approach distance",
        "negative lateral margin",
    ],
)
def test_an_impossible_gripper_raises_naming_the_field(field, value):
    c = gf.Config()
    setattr(c, field, value)
    with pytest.raises(ValueError, match=field):
        c.validate()
    with pytest.raises(ValueError, match=field):
        gf.find_grasp(np.full((8, 8), 0.6, np.float32), config=c)


def test_require_clearance_must_be_a_boolean_in_json():
    with pytest.raises(ValueError, match="require_clearance"):
        gf.Config.from_json('{"require_clearance": 1}')


def test_each_grasp_reports_its_pre_grasp_opening_and_closing_depth():
    depth, camera = block_and_neighbour(0.03)
    config = gf.Config()
    grasps = gf.find_grasp(depth, camera=camera, config=config)
    assert grasps
    for g in grasps:
        assert g.clearance_passed
        assert g.closing_depth_m == config.finger_depth_m
        assert g.pre_grasp_opening_m == pytest.approx(min(g.width_m + 2 * config.clearance_margin_m, 0.10))
        assert g.pre_grasp_opening_px == pytest.approx(g.pre_grasp_opening_m * camera.fx / g.depth, rel=0.05)
    without_camera = gf.find_grasp(depth, config=config)
    assert without_camera and all(g.pre_grasp_opening_m is None for g in without_camera)


def test_fingers_opened_fully_beside_a_neighbour_lose_the_grasps_across_the_gap():
    depth, camera = block_and_neighbour(0.02)
    wide = gf.Config()
    wide.clearance_margin_m = 0.05  # always the full 10 cm, as the trials used to open
    wide.require_clearance = True
    off = gf.Config()
    off.clearance_margin_m = 0.05
    off.require_clearance = False
    kept = gf.find_grasp(depth, camera=camera, config=wide, n_best=20)
    reported = gf.find_grasp(depth, camera=camera, config=off, n_best=20)
    blocked = [g for g in reported if not g.clearance_passed]
    assert blocked, "the full opening must collide with a neighbour 2 cm away"
    assert all(g.clearance_passed for g in kept)
    assert all(g.closing_depth_m < wide.finger_depth_m for g in blocked)


def test_fingers_stopped_by_a_low_neighbour_close_there_and_pass_when_deep_enough():
    """The neighbour's top 8 mm below the contacts: the outer finger stops on it and closes there."""
    depth, camera = block_and_neighbour(0.01)
    neighbour = depth[:, 150:]  # right of the block, which ends at u = 148
    neighbour[neighbour < 0.59] = 0.55 + 0.008
    config = gf.Config(min_closing_depth_m=0.005)
    grasps = gf.find_grasp(depth, camera=camera, config=config, n_best=20)
    across = [g for g in grasps if abs(np.cos(g.angle)) < 0.1 and g.object_id == 1]  # closing along u
    assert across
    assert all(g.clearance_passed and g.closing_depth_m == pytest.approx(0.008, abs=1e-4) for g in across)
    # Asked for 1 cm, the same grasps fail: reported when not required, dropped when required.
    reported = gf.find_grasp(
        depth, camera=camera, config=gf.Config(min_closing_depth_m=0.01, require_clearance=False), n_best=20
    )
    reported_across = [g for g in reported if abs(np.cos(g.angle)) < 0.1 and g.object_id == 1]
    assert reported_across and not any(g.clearance_passed for g in reported_across)
    required = gf.Config(min_closing_depth_m=0.01, require_clearance=True)
    dropped = gf.find_grasp(depth, camera=camera, config=required, n_best=20)
    assert not any(abs(np.cos(g.angle)) < 0.1 and g.object_id == 1 for g in dropped)


def box_grid(gap_m, half_u, half_v, fx=208.0, table_m=0.6, top_m=0.56):
    """3 cm boxes, gap_m apart, in a (2 half_u + 1) x (2 half_v + 1) grid round a 320x240 view's
    centre: bench/blocked_speed.py's layout at half its resolution."""
    depth = np.full((240, 320), table_m, np.float32)
    side, pitch = int(0.03 * fx / top_m), (0.03 + gap_m) * fx / top_m
    for i in range(-half_u, half_u + 1):
        for j in range(-half_v, half_v + 1):
            u0, v0 = int(160 + i * pitch), int(120 + j * pitch)
            depth[v0 : v0 + side, u0 : u0 + side] = top_m
    return depth, gf.Camera(fx=fx, fy=fx, cx=159.5, cy=119.5)


def test_where_no_grasp_fits_the_blocked_ones_still_fill_the_list_flagged():
    # Boxes 6 mm apart, closer than a 12 mm finger. The choice tests the fingers until its bound,
    # then fills the places with grasps that do not fit.
    depth, camera = box_grid(0.006, 3, 2)
    for n_best in (3, 12):
        grasps = gf.find_grasp(depth, None, camera=camera, n_best=n_best)
        assert len(grasps) == n_best
        assert not any(g.clearance_passed for g in grasps)
        assert all(g.closing_depth_m < 0.005 for g in grasps)
        scores = [g.score for g in grasps]
        assert scores == sorted(scores, reverse=True)
    # The same boxes 3 cm apart: a finger fits between them, and every grasp fits.
    wide, camera = box_grid(0.03, 2, 1)
    grasps = gf.find_grasp(wide, None, camera=camera, n_best=12)
    assert len(grasps) == 12 and all(g.clearance_passed for g in grasps)
