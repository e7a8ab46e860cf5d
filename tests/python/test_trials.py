"""Physical trials in pybullet: grasps that should hold do, grasps that must fail do, and the
same scene and grasp always give the same outcome."""

import json
import math

import numpy as np
import pytest

from graspfind.sim import Scene, TrialWorld, block_grasp_pose
from graspfind.sim.gripper import LIFT_M, MAX_OPENING_M
from graspfind.trials import SCENE_KINDS, SceneTrials, render_scene, scene_spec, scene_specs, trial_opening_m


@pytest.fixture(scope="module")
def cubes():
    """The UR5 scene's three 5 cm cubes (seed 0); only their poses and sizes are used."""
    with Scene(seed=0) as scene:
        return list(scene.objects)


@pytest.fixture(scope="module")
def long_box():
    """One 0.12 x 0.03 x 0.04 m box: wider than the opening along x, narrow along y."""
    with Scene(seed=1, n_blocks=1, sizes=[(0.12, 0.03, 0.04)]) as scene:
        return list(scene.objects)


@pytest.fixture(scope="module")
def cylinder_frame():
    """One 5 cm-diameter, 5 cm-high upright cylinder (seed 0) at qhigh."""
    with Scene(seed=0, n_blocks=1, sizes=[0.05], shapes="cylinder") as scene:
        return scene.render("qhigh")


@pytest.fixture(scope="module")
def cylinder_world(cylinder_frame):
    with TrialWorld(cylinder_frame.objects) as world:
        yield world


@pytest.fixture(scope="module")
def cube_world(cubes):
    with TrialWorld(cubes) as world:
        yield world


@pytest.fixture(scope="module")
def long_box_world(long_box):
    with TrialWorld(long_box) as world:
        yield world


def test_same_scene_and_grasp_give_the_same_outcome_and_height(cube_world, cubes):
    pose = block_grasp_pose(cubes[1], offset_m=(0.004, -0.003), yaw_offset_rad=0.1)
    first, second = cube_world.run(pose), cube_world.run(pose)
    assert first == second
    with TrialWorld(cubes) as other:
        assert other.run(pose) == first


@pytest.mark.parametrize("axis", [0, 1])
def test_grasp_across_a_true_axis_at_the_centre_holds(cube_world, cubes, axis):
    for obj in cubes:
        result = cube_world.run(block_grasp_pose(obj, axis=axis))
        assert result.success, (obj.name, result)
        assert result.lifted_body_id == obj.body_id
        assert result.lifted_m > 0.9 * LIFT_M
        assert result.opening_m == pytest.approx(obj.size_m[axis], abs=0.003)


def test_grasp_with_its_centre_6_cm_off_the_block_fails(cube_world, cubes):
    obj = cubes[0]
    away = obj.top_center_world()[:2]
    direction = away / np.linalg.norm(away) if np.linalg.norm(away) > 0 else np.array([1.0, 0.0])
    # Away from the block area's centre, so the offset lands on the table, not on another block.
    result = cube_world.run(block_grasp_pose(obj, offset_m=tuple(0.06 * direction)))
    assert not result.success
    assert result.lifted_body_id is None


def test_fingers_opened_narrower_than_the_block_fail(cube_world, cubes):
    result = cube_world.run(block_grasp_pose(cubes[0]), opening_m=0.04)
    assert not result.success
    assert result.insertion_m < 0.005  # the pads landed on the top face


def test_block_wider_than_the_maximum_opening_fails(long_box_world, long_box):
    result = long_box_world.run(block_grasp_pose(long_box[0], axis=0))
    assert not result.success
    assert result.insertion_m < 0.005


def test_long_box_holds_across_its_narrow_axis(long_box_world, long_box):
    assert long_box_world.run(block_grasp_pose(long_box[0], axis=1)).success


def test_closing_along_the_diagonal_of_a_long_box_fails(long_box_world, long_box):
    sx, sy, _ = long_box[0].size_m
    result = long_box_world.run(block_grasp_pose(long_box[0], yaw_offset_rad=math.atan2(sy, sx)))
    assert not result.success


def test_rejects_a_pose_that_is_not_4x4(cube_world):
    with pytest.raises(ValueError, match="grasp_pose_world"):
        cube_world.run(np.eye(3))


def test_detected_top_grasp_on_the_ur5_frame_holds():
    import graspfind_cpp as gf

    from graspfind.evaluate import world_pose

    with Scene(seed=0) as scene:
        frame = scene.render("qhigh")
    grasps = gf.find_grasp(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera(), n_best=1)
    with TrialWorld(frame.objects) as world:
        result = world.run(world_pose(grasps[0], frame.camera_pose_world))
    assert result.success
    on = frame.segmentation[int(round(grasps[0].center[1])), int(round(grasps[0].center[0]))]
    assert result.lifted_body_id == on


def test_evaluate_json_figures_match_its_trial_records(tmp_path):
    from graspfind.__main__ import main
    from graspfind.stats import wilson_interval

    out = tmp_path / "eval.json"
    plot = tmp_path / "eval.png"
    assert (
        main(["evaluate", "--scenes", "3", "--seed", "5", "--n-best", "4", "--json", str(out), "--plot", str(plot)])
        == 0
    )
    doc = json.loads(out.read_text())
    assert plot.stat().st_size > 0
    scenes, n_best = doc["scenes"], doc["n_best"]
    assert len(scenes) == 3
    top1 = [bool(s["trials"]) and s["trials"][0]["success"] for s in scenes]
    top_n = sum(t["success"] for s in scenes for t in s["trials"][:n_best])
    covered = []
    for s in scenes:
        for obj in s["objects"]:
            own = [t for t in s["trials"] if t["target_body_id"] == obj["body_id"]][:2]
            covered.append(any(t["success"] and t["lifted_body_id"] == obj["body_id"] for t in own))
    figures = doc["figures"]
    assert figures["top1"]["successes"] == sum(top1) and figures["top1"]["n"] == 3
    assert figures["top_n"]["successes"] == top_n and figures["top_n"]["n"] == n_best * 3
    assert figures["coverage"]["successes"] == sum(covered) and figures["coverage"]["n"] == len(covered)
    for f in figures.values():
        assert f["rate"] == pytest.approx(f["successes"] / f["n"])
        assert [f["low"], f["high"]] == pytest.approx(list(wilson_interval(f["successes"], f["n"])))


def test_evaluate_renders_at_the_resolution_asked_for_and_records_it(tmp_path):
    from graspfind.__main__ import main

    out = tmp_path / "eval.json"
    assert (
        main(["evaluate", "--scenes", "1", "--n-best", "2", "--width", "1280", "--height", "960", "--json", str(out)])
        == 0
    )
    doc = json.loads(out.read_text())
    assert (doc["width"], doc["height"]) == (1280, 960)
    trials = doc["scenes"][0]["trials"]
    assert trials
    # The same 60 degree field of view over 960 rows: fx = 480 / tan(30 deg), twice the 640 x 480
    # frame's, and each grasp's pixels span its metres at that focal length.
    fx = 480 / math.tan(math.radians(30))
    for t in trials:
        assert t["width_px"] == pytest.approx(t["width_m"] * fx / t["depth"], rel=0.02)
        assert 0 <= t["center"][0] < 1280 and 0 <= t["center"][1] < 960


@pytest.mark.parametrize(("side", "bad"), [("width", "0"), ("height", "-1"), ("width", "15"), ("height", "4097")])
def test_evaluate_rejects_a_frame_size_out_of_range_naming_it(side, bad, capsys):
    from graspfind.__main__ import main

    assert main(["evaluate", "--scenes", "1", f"--{side}", bad]) == 2
    err = capsys.readouterr().err
    assert f"{side}: expected 16 to 4096 pixels, got {bad}" in err, err


@pytest.mark.parametrize("yaw_offset_rad", [0.0, 0.4, 1.1, 2.5])
def test_grasp_across_any_diameter_of_a_cylinder_holds(cylinder_world, cylinder_frame, yaw_offset_rad):
    obj = cylinder_frame.objects[0]
    result = cylinder_world.run(block_grasp_pose(obj, yaw_offset_rad=yaw_offset_rad))
    assert result.success, result
    assert result.lifted_body_id == obj.body_id
    assert result.opening_m == pytest.approx(2 * obj.radius_m, abs=0.003)


def test_grasp_with_its_centre_6_cm_off_the_cylinder_fails(cylinder_world, cylinder_frame):
    result = cylinder_world.run(block_grasp_pose(cylinder_frame.objects[0], offset_m=(0.0, 0.06)))
    assert not result.success
    assert result.lifted_body_id is None


def test_detected_grasp_on_a_5cm_cylinder_is_centred_the_diameter_and_holds(cylinder_world, cylinder_frame):
    import graspfind_cpp as gf

    from graspfind.evaluate import world_pose

    f, obj = cylinder_frame, cylinder_frame.objects[0]
    grasps = gf.find_grasp(f.depth, f.rgb, camera=f.intrinsics.to_camera())
    poses = [world_pose(g, f.camera_pose_world) for g in grasps]
    good = [
        pose
        for g, pose in zip(grasps, poses)
        if np.linalg.norm(pose[:3, 3] - obj.top_center_world()) < 0.01
        and abs(g.width_m - 2 * obj.radius_m) <= 0.15 * 2 * obj.radius_m
    ]
    assert good, [(g.center, g.width_m) for g in grasps]
    result = cylinder_world.run(good[0])
    assert result.success, result
    assert result.lifted_body_id == obj.body_id


def test_evaluate_set_has_a_kind_of_three_cylinders_of_radius_2_to_3_cm():
    assert "cylinders" in SCENE_KINDS
    specs = [s for s in scene_specs(2 * len(SCENE_KINDS), seed=3) if s.kind == "cylinders"]
    assert len(specs) == 2
    for spec in specs:
        frame = render_scene(spec)
        assert [o.shape for o in frame.objects] == ["cylinder"] * 3
        assert all(0.02 <= o.radius_m < 0.03 and 0.03 <= o.size_m[2] < 0.06 for o in frame.objects)


def test_each_outcome_names_its_reason(cube_world, cubes):
    from graspfind.sim import TRIAL_REASONS

    obj = cubes[0]
    away = obj.top_center_world()[:2]
    direction = away / np.linalg.norm(away) if np.linalg.norm(away) > 0 else np.array([1.0, 0.0])
    held = cube_world.run(block_grasp_pose(obj))
    missed = cube_world.run(block_grasp_pose(obj, offset_m=tuple(0.5 * direction)))  # over the bare table
    blocked = cube_world.run(block_grasp_pose(obj), opening_m=0.04)
    assert (held.reason, missed.reason, blocked.reason) == ("held", "nothing lifted", "approach blocked")
    assert {held.reason, missed.reason, blocked.reason} <= set(TRIAL_REASONS)


# ---- the jaws open to the grasp's pre-grasp opening ---------------------------------------------


@pytest.mark.parametrize("opening_m", [0.03, 0.065, MAX_OPENING_M])
def test_the_fingers_are_apart_by_the_asked_opening_before_the_descent(cube_world, cubes, opening_m):
    result = cube_world.run(block_grasp_pose(cubes[0]), opening_m=opening_m)
    assert result.pre_grasp_opening_m == pytest.approx(opening_m, abs=0.0005)


@pytest.mark.parametrize("opening_m", [0.0, -0.01, MAX_OPENING_M + 0.001, float("nan")])
def test_an_opening_the_gripper_cannot_make_is_named(cube_world, opening_m):
    with pytest.raises(ValueError, match="opening_m"):
        cube_world.run(np.eye(4), opening_m=opening_m)


def test_scene_trials_open_the_jaws_to_each_grasps_pre_grasp_opening():
    import graspfind_cpp as gf

    with SceneTrials(scene_spec(0, seed=0)) as scene:  # the UR5's three cubes
        record = scene.run(n_best=6)
        f = scene.frame
        grasps = gf.find_grasp(f.depth, f.rgb, camera=f.intrinsics.to_camera(), n_best=len(record["trials"]))
    assert len(grasps) == len(record["trials"]) >= 6
    for g, t in zip(grasps, record["trials"]):
        assert g.pre_grasp_opening_m < MAX_OPENING_M - 0.02  # 5 cm cubes: clearly not the full opening
        assert t["pre_grasp_opening_m"] == pytest.approx(g.pre_grasp_opening_m, abs=0.0005)
        assert (t["clearance_passed"], t["closing_depth_m"]) == (g.clearance_passed, g.closing_depth_m)
    assert sum(t["success"] for t in record["trials"][:6]) >= 5


def test_a_grasp_without_a_pre_grasp_opening_opens_fully():
    import graspfind_cpp as gf

    with Scene(seed=0) as scene:
        frame = scene.render("qhigh")
    with_camera = gf.find_grasp(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera(), n_best=1)
    without = gf.find_grasp(frame.depth, frame.rgb, n_best=1)
    assert without[0].pre_grasp_opening_m is None and trial_opening_m(without[0]) == MAX_OPENING_M
    assert trial_opening_m(with_camera[0]) == pytest.approx(with_camera[0].pre_grasp_opening_m)


def test_quaternion_xyzw_is_pybullets_order_for_the_trial_poses():
    """TrialWorld orients bodies with gf.quaternion_xyzw: pybullet must read it back as the same
    rotation, also at the half turns of top-down grasps (w = 0)."""
    import graspfind_cpp as gf
    import pybullet as p

    rng = np.random.default_rng(0)
    rotations = [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0]), np.eye(3)]
    for _ in range(50):
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        q = q @ np.diag(np.sign(np.diag(r)))
        rotations.append(q if np.linalg.det(q) > 0 else -q)
    for R in rotations:
        back = np.reshape(p.getMatrixFromQuaternion(gf.quaternion_xyzw(R).tolist()), (3, 3))
        np.testing.assert_allclose(back, R, atol=1e-12)
