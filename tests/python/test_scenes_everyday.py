"""Everyday objects in graspfind.sim: the scenes, their ground truth, the fixed cameras, and
find_grasp on them (a grasp is "on an object" when its centre pixel is in the object's mask from
pybullet's segmentation buffer)."""

import functools

import graspfind_cpp as gf
import numpy as np
import pybullet as p
import pytest

from graspfind.sim import EVERYDAY_KINDS, FIXED_VIEWS, everyday_scene, grasp_pose_to_world, object_masks, project
from graspfind.sim import objects as sim_objects
from graspfind.sim.client import DirectClient

SEEDS = (0, 1, 2)
VIEWS = ("qhigh", "fixed35", "fixed70")


@functools.cache
def frames(kind, seed):
    """The scene's frames at VIEWS, built once for every test here."""
    with everyday_scene(kind, seed) as scene:
        return {q: scene.render(q) for q in VIEWS}


def grasps_on_objects(frame):
    """(grasps, how many have their centre on an object's mask)."""
    grasps = gf.find_grasp(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera(), n_best=6)
    masks = object_masks(frame)
    on = sum(any(m[int(round(g.center[1])), int(round(g.center[0]))] for m in masks.values()) for g in grasps)
    return grasps, on


@pytest.mark.parametrize("kind", EVERYDAY_KINDS)
def test_every_object_is_seen_where_its_true_pose_says(kind):
    frame = frames(kind, 0)["qhigh"]
    assert frame.objects
    for obj in frame.objects:
        mask = frame.segmentation == obj.body_id
        assert mask.sum() > 50, obj.name
        # The bounding box's centre projects inside the object's silhouette's bounding rectangle.
        u, v = project(frame.intrinsics, frame.camera_pose_world, obj.position_m)
        rows, cols = np.nonzero(mask)
        assert cols.min() - 2 <= u <= cols.max() + 2 and rows.min() - 2 <= v <= rows.max() + 2, obj.name
        assert obj.pose_world.shape == (4, 4) and len(obj.size_m) == 3 and obj.parts


@pytest.mark.parametrize("kind", ["pile", "meshes", "bin"])
def test_a_scene_is_the_same_for_the_same_seed(kind):
    with everyday_scene(kind, 3) as a, everyday_scene(kind, 3) as b:
        assert [o.shape for o in a.objects] == [o.shape for o in b.objects]
        np.testing.assert_array_equal([o.pose_world for o in a.objects], [o.pose_world for o in b.objects])
        np.testing.assert_array_equal(a.render("qhigh").depth, b.render("qhigh").depth)


def test_piles_hold_6_to_12_settled_objects_and_the_bin_is_a_fixture():
    for seed in SEEDS:
        pile = frames("pile", seed)["qhigh"]
        assert 6 <= len(pile.objects) <= 12
    bin_frame = frames("bin", 0)["qhigh"]
    assert [f.name for f in bin_frame.fixtures] == ["bin"] and bin_frame.fixtures[0].fixed
    inner = np.array(sim_objects.BIN_INNER_M[:2]) / 2
    assert all(np.all(np.abs(o.position_m[:2]) <= inner) for o in bin_frame.objects)


def test_objects_touching_flush_touch():
    objects = frames("flush", 0)["qhigh"].objects
    for a, b in zip(objects, objects[1:]):
        gap = np.linalg.norm(np.subtract(a.position_m[:2], b.position_m[:2])) - (a.size_m[0] + b.size_m[0]) / 2
        assert abs(gap) < 0.003, (a.name, b.name, gap)


def test_random_meshes_are_rescaled_to_fit_the_gripper():
    for seed in SEEDS:
        for obj in frames("meshes", seed)["qhigh"].objects:
            assert 0.05 - 1e-9 <= max(obj.size_m) <= 0.08 + 1e-9, obj.name


@pytest.mark.parametrize("name", sorted(FIXED_VIEWS))
def test_fixed_cameras_stand_beside_the_table_at_their_angle(name):
    with everyday_scene("flush", 0) as scene:
        frame = scene.render(name)
        q_before = scene.q_rad.copy()
    axis = frame.camera_pose_world[:3, 2]
    tilt = np.degrees(np.arccos(-axis[2]))
    assert tilt == pytest.approx(FIXED_VIEWS[name][1]) and 35 <= tilt <= 70
    np.testing.assert_array_equal(frame.joint_positions_rad, q_before)  # the arm did not move
    assert all((frame.segmentation == o.body_id).sum() > 50 for o in frame.objects)


def test_a_scene_whose_objects_cannot_all_be_placed_says_so():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="could not place 30 objects"):
        sim_objects.settled_poses(rng, [sim_objects.bowl(rng) for _ in range(30)], "apart")
    pile = [sim_objects.MIXED[i % len(sim_objects.MIXED)](rng) for i in range(12)]
    with pytest.raises(ValueError, match=r"could not place all 12 objects \(pile\): .* came to rest outside"):
        sim_objects.settled_poses(rng, pile, "pile", area_half_extents_m=(0.02, 0.02))


def test_an_unknown_kind_or_a_body_of_too_many_parts_is_an_error():
    with pytest.raises(ValueError, match="kind: unknown scene kind 'sofa'"):
        everyday_scene("sofa")
    too_many = tuple(sim_objects.Part("sphere", (0.01,), (0.02 * i, 0, 0)) for i in range(17))
    with pytest.raises(ValueError, match="parts: a body has 1 to 16 parts"):
        sim_objects.part_shapes(0, too_many, (1, 0, 0, 1))


@pytest.mark.parametrize("kind", ["pile", "bin", "mugs_toys", "bowls"])
def test_object_shapes_rebuild_the_settled_objects_where_they_rest(kind):
    # What a trial world does (graspfind.trials builds its bodies with object_shapes): the
    # objects, rebuilt at their settled poses under gravity, stay put.
    frame = frames(kind, 0)["qhigh"]
    with DirectClient() as world:
        c = world.client
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        half = [s / 2 for s in sim_objects.TABLE_SIZE_M]
        table = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        p.createMultiBody(0, table, basePosition=[0, 0, -half[2]], physicsClientId=c)
        bodies = {sim_objects.build_body(c, obj, (1, 0.5, 0, 1)): obj for obj in [*frame.fixtures, *frame.objects]}
        for _ in range(120):
            p.stepSimulation(physicsClientId=c)
        moved = [
            np.linalg.norm(np.subtract(p.getBasePositionAndOrientation(b, physicsClientId=c)[0], o.position_m))
            for b, o in bodies.items()
        ]
    assert max(moved) < 0.005, moved


# The kinds that do not yet get grasps all on their objects, by view (issue 13; strict xfails).
# None today. The mugs, duck and teddy seen 35 degrees off vertical get theirs since the search
# grasps curved bodies across their contour (across_curved_body in search.cpp); the bin there
# since the edge threshold sees steps of 15 mm (types.hpp), not only steps of 30 mm.
MISSES = {"qhigh": set(), "fixed35": set()}


@pytest.mark.parametrize(
    ("view", "kind"),
    [
        pytest.param(view, kind, marks=pytest.mark.xfail(strict=True, reason="issue 13"))
        if kind in misses
        else (view, kind)
        for view, misses in MISSES.items()
        for kind in EVERYDAY_KINDS
    ],
)
def test_find_grasp_returns_grasps_on_the_objects_of_every_kind(view, kind):
    for seed in SEEDS:
        grasps, on = grasps_on_objects(frames(kind, seed)[view])
        assert grasps and on == len(grasps), (seed, on, len(grasps))


def test_every_object_in_the_bin_gets_candidates_where_it_leans_on_a_wall():
    # Objects in the bin rest against its walls, whose inner faces the camera sees at a slant: an
    # object's top runs into a wall's face with no depth step. On the bin's floor plan the object
    # stands inside the wall (container_wall_m), so it is an object of its own, not the wall's
    # fixture. Every object that shows 1500 pixels or more gets candidates on its mask; before
    # the floor plan, 5 of these 10 got none (seed 0's two cylinders, seed 1's second bowl,
    # seed 2's upright and first lying cylinder), their candidates all "on a fixture".
    for seed in SEEDS:
        frame = frames("bin", seed)["qhigh"]
        candidates = gf.find_candidates(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera())
        masks = object_masks(frame)
        for obj in frame.objects:
            mask = masks[obj.body_id]
            if mask.sum() < 1500:
                continue
            on = sum(bool(mask[int(round(c.center[1])), int(round(c.center[0]))]) for c in candidates)
            assert on > 0, (seed, obj.name)


def test_find_grasp_returns_grasps_on_objects_seen_from_70_degrees():
    assert all(grasps_on_objects(frames(kind, 0)["fixed70"])[0] for kind in ("flush", "upright", "bottles_cans"))


def test_lying_bodies_are_grasped_across_their_body_at_its_widest_line():
    # Seen from above, a lying cylinder's, capsule's or bottle's outline is its occluding contour,
    # level with its axis: each body of 3 cm or more across gets a grasp whose width is its
    # diameter and whose contacts lie within 12 mm above that line (the fingers close 15 mm below
    # them). Thinner ones rise less above the table at their contour (under 15 mm) than the edge
    # threshold sees; with the report's threshold (30 mm) those of 3-4 cm had none either.
    for seed in SEEDS:
        frame = frames("lying", seed)["qhigh"]
        grasps = gf.find_grasp(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera(), n_best=20)
        masks = object_masks(frame)
        for obj in frame.objects:
            diameter = obj.size_m[1]
            if diameter < 0.03:
                continue
            heights = [
                grasp_pose_to_world(frame.camera_pose_world, np.asarray(g.pose))[2, 3] - frame.table_top_z_m
                for g in grasps
                if masks[obj.body_id][int(round(g.center[1])), int(round(g.center[0]))]
                and abs(g.width_m - diameter) < 0.2 * diameter
            ]
            assert heights, (seed, obj.name)
            assert all(0.0 <= h - diameter / 2 <= 0.012 for h in heights), (seed, obj.name, heights)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_piles_touching_objects_of_different_heights_are_objects_of_their_own(seed):
    # The pile's objects touch: one component of the foreground. Split at the depth steps between
    # them (ObjectRegions::split_at_steps), each gets its own object_id. Before the split, seed 0's
    # 18 grasps fell on 3 object ids, one of them spanning 5 true objects (seed 1: 4 ids, one on 5).
    # The candidates are read, not the grasps: an object whose every grasp is blocked gets none
    # (select_fitting), which says nothing of the split. Now 5 ids each, none on more than 4 true
    # objects. Same-height neighbours still join.
    frame = frames("pile", seed)["qhigh"]
    candidates = gf.find_candidates(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera())
    masks = object_masks(frame)
    true_objects = {}
    for g in candidates:
        u, v = int(round(g.center[0])), int(round(g.center[1]))
        true_objects.setdefault(g.object_id, set()).update(k for k, m in masks.items() if m[v, u])
    assert len(true_objects) >= 5
    assert max(len(s) for s in true_objects.values()) <= 4
