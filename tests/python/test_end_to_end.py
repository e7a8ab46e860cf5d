"""find_grasp on pybullet-rendered UR5 frames, against the true grasps of the simulation."""

import numpy as np
import pytest

gf = pytest.importorskip("graspfind_cpp")
from graspfind.evaluate import correct_per_object, matches, world_pose  # noqa: E402
from graspfind.sim import Scene, true_grasps  # noqa: E402
from graspfind.trials import SceneTrials, scene_spec  # noqa: E402

QHIGH_SEEDS = range(20)
OTHER_VIEWS = ["qlow", "qhigher", "qtilt15", "qtilt30"]
OTHER_SEEDS = range(10)


def detect(q, seed):
    with Scene(seed=seed) as scene:
        frame = scene.render(q)
    grasps = gf.find_grasp(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera(), n_best=6)
    truth = true_grasps(frame.objects, frame.intrinsics, frame.camera_pose_world)
    return frame, grasps, truth


@pytest.mark.parametrize("seed", QHIGH_SEEDS)
def test_qhigh_every_block_has_two_correct_grasps_in_the_top_six(seed):
    _, grasps, truth = detect("qhigh", seed)
    assert len(grasps) == 6
    results = correct_per_object(grasps, truth)
    assert all(r.correct >= 2 for r in results), results


def blocks_lifted(q, seed):
    """The blocks that one of find_grasp's top six lifts in the simulated gripper (the trials)."""
    with SceneTrials(scene_spec(seed, kinds=("ur5",)), q) as scene:
        record = scene.run(n_best=6)
    names = {o["body_id"]: o["name"] for o in record["objects"]}
    return {names[t["lifted_body_id"]] for t in record["trials"][:6] if t["success"]}


@pytest.mark.parametrize("q", OTHER_VIEWS)
def test_other_views_every_block_has_a_correct_grasp_with_the_same_config(q):
    # Correct: along a true axis through the block's centre (evaluate.matches) or, where the view
    # is oblique enough that a pad's contact patch may reach a face's end (qtilt30 seed 8: its
    # grasps sit 12 px off a 27 px face), one that the simulated gripper lifts the block with.
    failures = []
    for seed in OTHER_SEEDS:
        _, grasps, truth = detect(q, seed)
        missed = {r.name for r in correct_per_object(grasps, truth) if r.correct == 0}
        if missed and not missed <= blocks_lifted(q, seed):
            failures.append((seed, sorted(missed)))
    assert not failures, failures


@pytest.mark.parametrize("q", ["qhigh", "qtilt15", "qtilt30"])
def test_world_pose_of_a_correct_grasp_is_on_the_blocks_vertical_and_approaches_downwards(q):
    for seed in range(5):
        frame, grasps, truth = detect(q, seed)
        for obj, true_obj in zip(frame.objects, truth):
            top = obj.top_center_world()
            for g in grasps:
                if not any(matches(g, t) for t in true_obj.grasps):
                    continue
                pose = world_pose(g, frame.camera_pose_world)
                offset = pose[:3, 3] - top
                # On the block: both 2 cm pads on its 5 cm face, so at most 1.5 cm off its centre
                # (qtilt30 seed 4 gives a correct grasp 9.9 mm off).
                assert np.hypot(offset[0], offset[1]) < (0.05 - 0.02) / 2, (seed, obj.name, offset)
                assert pose[2, 2] < -0.9, "the approach axis (z) points down into the table"
                closing = pose[:3, 0]
                assert abs(closing[2]) < 0.1, "the jaws close horizontally"


def test_report_failure_does_not_happen_no_block_is_left_with_strange_grasps():
    # The report: "very good grasps for one or two of them, while the grasps for the third
    # block seem to be a bit strange". Every grasp returned at qhigh must be correct for a block.
    for seed in range(5):
        _, grasps, truth = detect("qhigh", seed)
        for g in grasps:
            assert any(matches(g, t) for obj in truth for t in obj.grasps), (seed, g)
