"""Config, Camera and Grasp pickle (multiprocessing, Ray and Dask carry them), with a schema
version; Config(**fields) is a keyword constructor."""

import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

gf = pytest.importorskip("graspfind_cpp")

CAMERA = gf.Camera(fx=500.0, fy=500.0, cx=79.5, cy=59.5, width=160, height=120)


def box_scene():
    depth = np.full((120, 160), 0.6, np.float32)
    depth[40:80, 60:100] = 0.55
    return depth


def candidate_fields(c):
    return (
        c.center, c.angle, c.width_px, c.p1, c.p2, c.depth, c.object_id,
        c.pre_grasp_opening_m, c.pre_grasp_opening_px, c.closing_depth_m, c.clearance_passed,
    )  # fmt: skip


def grasp_fields(g):
    return candidate_fields(g) + (
        g.score, g.support, g.quality, g.width_m,
        None if g.pose is None else np.asarray(g.pose).tolist(),
        None if g.pose_world is None else np.asarray(g.pose_world).tolist(),
    )  # fmt: skip


def neighbour_scene():
    """The box, and one 3 mm lower 1 cm beside it along u: fingers opened beside the box stop on it."""
    depth = box_scene()
    depth[40:80, 108:130] = 0.553
    return depth


def test_config_round_trips_every_field():
    config = gf.Config(edge_threshold=0.02, object_test=gf.ObjectTest.foreground, object_hues=[(10.0, 20.0)])
    back = pickle.loads(pickle.dumps(config))
    assert back.to_json() == config.to_json()
    assert back.object_test == gf.ObjectTest.foreground and back.object_hues == [(10.0, 20.0)]


def test_camera_round_trips():
    back = pickle.loads(pickle.dumps(CAMERA))
    assert (back.fx, back.fy, back.cx, back.cy, back.width, back.height) == (500.0, 500.0, 79.5, 59.5, 160, 120)


def test_grasps_round_trip_with_and_without_poses():
    with_poses = gf.find_grasp(box_scene(), camera=CAMERA, camera_pose=np.diag([1.0, -1.0, -1.0, 1.0]))
    without = gf.find_grasp(box_scene())
    assert with_poses and without
    for g in with_poses + without:
        back = pickle.loads(pickle.dumps(g))
        assert type(back) is gf.Grasp
        assert grasp_fields(back) == grasp_fields(g)


def test_grasps_round_trip_their_clearance_both_passed_and_failed():
    reported = gf.Config(require_clearance=False)  # the grasps that fail are kept and report it
    grasps = gf.find_grasp(neighbour_scene(), camera=CAMERA, config=reported, n_best=30) + gf.find_grasp(
        neighbour_scene(), config=reported, n_best=30
    )
    passed = [g for g in grasps if g.clearance_passed]
    failed = [g for g in grasps if not g.clearance_passed]
    assert passed and failed and any(0.0 < g.closing_depth_m < 0.015 for g in failed)
    assert {g.pre_grasp_opening_m is None for g in grasps} == {True, False}
    for g in grasps:
        back = pickle.loads(pickle.dumps(g))
        assert grasp_fields(back) == grasp_fields(g)


def test_candidates_round_trip_with_their_clearance():
    candidates = gf.find_candidates(neighbour_scene(), camera=CAMERA)
    assert candidates
    for c in candidates:
        back = pickle.loads(pickle.dumps(c))
        assert type(back) is gf.Candidate
        assert candidate_fields(back) == candidate_fields(c)


def test_a_grasp_pickled_before_the_clearance_fields_keeps_their_defaults():
    (g,) = gf.find_grasp(box_scene(), camera=CAMERA, n_best=1)
    assert g.clearance_passed and g.pre_grasp_opening_m is not None
    version_1 = (1,) + tuple(g.__getstate__())[1:14]  # what graspfind wrote before the clearance stage
    old = type(g).__new__(type(g))
    old.__setstate__(version_1)
    assert grasp_fields(old)[:7] == grasp_fields(g)[:7] and grasp_fields(old)[11:] == grasp_fields(g)[11:]
    assert (old.pre_grasp_opening_m, old.pre_grasp_opening_px, old.closing_depth_m, old.clearance_passed) == (
        None,
        0.0,
        0.0,
        False,
    )


def find_in_child(depth, camera, config):
    return gf.find_grasp(depth, camera=camera, config=config)


def test_a_process_pool_carries_them_both_ways():
    config = gf.Config(grasps_per_object=1)
    with ProcessPoolExecutor(max_workers=1) as pool:
        remote = pool.submit(find_in_child, box_scene(), CAMERA, config).result(timeout=60)
    local = gf.find_grasp(box_scene(), camera=CAMERA, config=config)
    assert [grasp_fields(g) for g in remote] == [grasp_fields(g) for g in local]


def _unpickle(obj, state):
    """What pickle does with a stored state: a new object, then __setstate__."""
    fresh = type(obj).__new__(type(obj))
    fresh.__setstate__(state)


@pytest.mark.parametrize("obj, name", [(gf.Config(), "Config"), (CAMERA, "Camera")])
def test_a_newer_schema_version_is_named(obj, name):
    newer = (2,) + tuple(obj.__getstate__())[1:]
    with pytest.raises(
        ValueError, match=rf"{name}: pickled with schema version 2, newer than this graspfind reads \(1\)"
    ):
        _unpickle(obj, newer)


def test_grasp_of_a_newer_schema_version_is_named():
    (g,) = gf.find_grasp(box_scene(), n_best=1)
    state = g.__getstate__()
    with pytest.raises(
        ValueError, match=r"Grasp: pickled with schema version 3, newer than this graspfind reads \(2\)"
    ):
        _unpickle(g, (3,) + tuple(state)[1:])


def test_a_grasp_state_of_the_wrong_length_is_named():
    (g,) = gf.find_grasp(box_scene(), n_best=1)
    state = tuple(g.__getstate__())
    with pytest.raises(ValueError, match="Grasp: pickle state of schema version 2 has 14 items, expected 18"):
        _unpickle(g, state[:14])
    with pytest.raises(ValueError, match="Grasp: pickle state of schema version 1 has 18 items, expected 14"):
        _unpickle(g, (1,) + state[1:])


def test_a_candidate_of_a_newer_schema_version_is_named():
    c = gf.find_candidates(box_scene())[0]
    with pytest.raises(ValueError, match=r"Candidate: pickled with schema version 2, newer than this graspfind reads"):
        _unpickle(c, (2,) + tuple(c.__getstate__())[1:])


def test_a_state_of_the_wrong_length_is_named():
    with pytest.raises(ValueError, match="Camera: pickle state of schema version 1 has 3 items, expected 7"):
        _unpickle(CAMERA, (1, 500.0, 500.0))


# ---- Config(**fields) ---------------------------------------------------------------------------


def test_config_keywords_set_the_fields_and_leave_the_rest_default():
    config = gf.Config(edge_threshold=0.02, grasps_per_object=3)
    default = gf.Config()
    assert (config.edge_threshold, config.grasps_per_object) == (0.02, 3)
    assert config.friction_coef == default.friction_coef and config.to_json() != default.to_json()


def test_config_unknown_keyword_is_named():
    with pytest.raises(ValueError, match="Config: unknown field 'edge_treshold'"):
        gf.Config(edge_treshold=0.02)


def test_config_keyword_of_the_wrong_type_is_named():
    with pytest.raises(ValueError, match="config: grasps_per_object: cannot take 'two'"):
        gf.Config(grasps_per_object="two")


def test_config_keywords_are_validated():
    with pytest.raises(ValueError, match="config: edge_threshold must be positive"):
        gf.Config(edge_threshold=-1.0)
