"""Everyday objects in graspfind.sim: the scenes, their ground truth, the fixed cameras, and
find_grasp on them (a grasp is "on an object" when its centre pixel is in the object's mask from
pybullet's segmentation buffer)."""

import functools

import graspfind_cpp as gf
import numpy as np
import pybullet as p
import pytest

from grasp_masks import centres_on, on_mask
from graspfind.sim import EVERYDAY_KINDS, FIXED_VIEWS, everyday_scene, grasp_pose_to_world, object_masks, project
from graspfind.sim import objects as sim_objects
from graspfind.sim.client import DirectClient
from graspfind.trials import render_scene, scene_spec
from test_noisy_grasps import centres_on_objects  # how many centres lie on an object's mask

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
    return grasps, centres_on_objects(frame, grasps)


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


def test_the_mug_collides_as_the_open_cup_the_camera_sees():
    # Rays from above and from the sides at the mug's collision hulls and at its visual mesh (a
    # static concave mesh, collided as drawn): they agree but for the hulls' 1 mm margin, and the
    # cup is open, where mug_col.obj's one hull of the body closed it 9 cm over its floor.
    from graspfind.sim.meshes import OPEN_MUG_COLLISION, mesh_path

    with DirectClient() as world:
        c = world.client

        def body(name, flags, x):
            shape = p.createCollisionShape(p.GEOM_MESH, fileName=mesh_path(name), flags=flags, physicsClientId=c)
            return p.createMultiBody(0, shape, basePosition=[x, 0, 0], physicsClientId=c)

        body("objects/mug.obj", p.GEOM_FORCE_CONCAVE_TRIMESH, 0.0)
        body(OPEN_MUG_COLLISION, 0, 1.0)
        grid = np.linspace(-0.09, 0.09, 61)
        for start, travel in (((0, 0.02, 0.3), (0, 0, -0.6)), ((-0.3, 0.02, 0.05), (0.6, 0, 0))):
            # the two ray grids, over the image plane square to `travel`
            across = [i for i in range(3) if travel[i] == 0]
            starts = []
            for s in grid:
                for t in grid:
                    o = np.array(start, float)
                    o[across[0]] += s
                    o[across[1]] += t
                    starts.append(o)
            hit = {}
            for x in (0.0, 1.0):
                rays = [o + (x, 0, 0) for o in starts]
                found = p.rayTestBatch(rays, [o + travel for o in rays], physicsClientId=c)
                hit[x] = np.array([f[2] * 0.6 if f[0] >= 0 else np.nan for f in found])
            both = ~np.isnan(hit[0.0]) & ~np.isnan(hit[1.0])
            nearer_mm = (hit[0.0] - hit[1.0])[both] * 1000
            assert np.isnan(hit[1.0][~np.isnan(hit[0.0])]).sum() == 0  # no ray through the hulls hits the mug
            assert 0.5 < np.median(nearer_mm) < 1.5 and np.percentile(nearer_mm, 90) < 3.5, nearer_mm
        down_the_axis = p.rayTest([1.0, 0, 0.3], [1.0, 0, -0.3], physicsClientId=c)[0]
        assert down_the_axis[3][2] < 0.0086 + 0.0015  # the cup's floor, 8.6 mm up, and the margin


@pytest.mark.parametrize("lying", [False, True])
def test_capsules_are_drawn_where_they_collide(lying):
    # TinyRenderer draws pybullet's own capsule coarsely: seen from the side, its collision shape
    # covered a quarter more pixels than its render (989 of 4,167), and from above an upright
    # one's cap was drawn 8 mm below where it collides. Drawn as a cylinder and two finely divided
    # spheres (objects.drawn_as), the two agree but for a pixel's band along the outline.
    spec = sim_objects.capsule(np.random.default_rng(0), lying=lying)
    width, fov_deg = 200, 20
    with DirectClient() as world:
        c = world.client
        collision, visual = sim_objects.part_shapes(c, spec.parts, (1, 0, 0, 1))
        p.createMultiBody(0, collision, visual, basePosition=[0, 0, 0.5], physicsClientId=c)
        for eye, up in (([0, 0, 1.0], [0, 1, 0]), ([0, -0.5, 0.5], [0, 0, 1]), ([0.5, 0, 0.5], [0, 0, 1])):
            near, far = 0.1, 2.0
            view = p.computeViewMatrix(eye, [0, 0, 0.5], up, physicsClientId=c)
            projection = p.computeProjectionMatrixFOV(fov_deg, 1, near, far, physicsClientId=c)
            _, _, _, zbuffer, seg = p.getCameraImage(
                width, width, view, projection, renderer=p.ER_TINY_RENDERER, physicsClientId=c
            )
            z = np.reshape(zbuffer, (width, width))
            drawn_depth = far * near / (far - (far - near) * z)
            world_to_camera = np.array(view).reshape(4, 4).T[:3, :3]
            f = width / 2 / np.tan(np.radians(fov_deg / 2))
            u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(width) + 0.5)
            rays = np.stack([(u - width / 2) / f, -(v - width / 2) / f, -np.ones_like(u)], -1).reshape(-1, 3)
            ends = np.asarray(eye) + 1.5 * rays @ world_to_camera
            hits = []
            for batch in np.array_split(ends, 5):  # rayTestBatch takes at most 16,384 rays
                hits += p.rayTestBatch([eye] * len(batch), batch.tolist(), physicsClientId=c)
            points = np.array([h[3] if h[0] >= 0 else (np.nan,) * 3 for h in hits])
            collided_depth = -((points - eye) @ world_to_camera.T)[:, 2].reshape(width, width)
            drawn, collided = np.reshape(seg, (width, width)) >= 0, ~np.isnan(collided_depth)
            assert (collided & ~drawn).sum() < 0.07 * drawn.sum(), ((collided & ~drawn).sum(), drawn.sum())
            error_mm = np.abs(drawn_depth - collided_depth)[drawn & collided] * 1000
            assert np.median(error_mm) < 0.6 and np.percentile(error_mm, 90) < 2.5, np.percentile(error_mm, [50, 90])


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
            assert centres_on(mask, candidates) > 0, (seed, obj.name)


@pytest.mark.parametrize(("index", "q", "least_px"), [(3, "fixed60", 1900), (7, "fixed60", 1900), (7, "qhigh", 1000)])
def test_objects_beside_a_rim_or_under_a_bottle_leaning_on_it_are_no_wall(index, q, least_px):
    # A bin's outline ran on across chains of depth steps, a step and back (session 23, for the
    # inpainted ramp beside a wall), and what it reached became wall: at fixed60 objects behind the
    # near wall's rim, at qhigh the ducks under a bottle that leans out over the rim. It now goes
    # on only towards the camera, as the ramp climbs. Every object showing least_px pixels or more
    # gets candidates on its mask.
    # Before, none on scene 3's mug and scene 7's second bottle at fixed60, and on scene 7's first
    # duck at qhigh. (The ARC frames' rings of walls, whose region runs off the image, are no
    # container since session 26.)
    frame = render_scene(scene_spec(index, 0, ("bin",)), q)
    candidates = gf.find_candidates(frame.depth, None, camera=frame.intrinsics.to_camera())
    masks = object_masks(frame)
    for obj in frame.objects:
        if masks[obj.body_id].sum() >= least_px:
            assert centres_on(masks[obj.body_id], candidates) > 0, (index, q, obj.name)


@pytest.mark.parametrize("index", [0, 2, 4, 10])
def test_no_grasp_lies_across_a_bins_walls_seen_from_60_degrees(index):
    # From 60 degrees off vertical the near wall hides most of the bin's floor: it showed on 6-11
    # of the bin's 131-139 grid samples, and the floor fit's 200 draws of three found it only by
    # luck. Where they did not, the bin stayed one region, smaller than max_object_size_m at the
    # candidates' depth, and grasps 9-10 mm wide lay across its walls (scene 2: all six top grasps).
    # Where the draws miss it, the floor is now fitted through every sample at the table's normal
    # (fit_parallel_plane), and every grasp's centre lies on an object.
    frame = render_scene(scene_spec(index, 0, ("bin",)), "fixed60")
    grasps = gf.find_grasp(frame.depth, None, camera=frame.intrinsics.to_camera(), n_best=2 * len(frame.objects))
    masks = object_masks(frame)
    assert grasps
    off = [g.center for g in grasps if not any(on_mask(masks[o.body_id], g) for o in frame.objects)]
    assert not off, (index, off)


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
                if on_mask(masks[obj.body_id], g) and abs(g.width_m - diameter) < 0.2 * diameter
            ]
            assert heights, (seed, obj.name)
            assert all(0.0 <= h - diameter / 2 <= 0.012 for h in heights), (seed, obj.name, heights)


def test_a_piles_touching_objects_of_different_heights_are_objects_of_their_own():
    # The pile's objects touch: one component of the foreground. Split at the depth steps between
    # them (ObjectRegions::split_at_steps), each gets its own object_id. Without the split, seed 0's
    # candidates fall on 3 object ids, one of them spanning 5 true objects; with it, on 5 ids, none
    # on more than 4 (same-height neighbours still join). The candidates are read, not the grasps:
    # an object whose every grasp is blocked gets none (select_fitting), which says nothing of the
    # split. (Seed 1's pile was a second case until the mug collided as its open cup and the pile
    # settled otherwise; its candidates, and those of seeds 2-4, are the same with and without the
    # split: measured in session 16 with the split switched off.)
    frame = frames("pile", 0)["qhigh"]
    candidates = gf.find_candidates(frame.depth, frame.rgb, camera=frame.intrinsics.to_camera())
    masks = object_masks(frame)
    true_objects = {}
    for g in candidates:
        true_objects.setdefault(g.object_id, set()).update(k for k, m in masks.items() if on_mask(m, g))
    assert len(true_objects) >= 5
    assert max(len(s) for s in true_objects.values()) <= 4


def similar(a, b, similarity):
    """score.hpp's similarity: centres, widths and angles (mod pi) within its tolerances."""
    turn = abs(a.angle - b.angle) % np.pi
    return (
        np.hypot(*np.subtract(a.center, b.center)) <= similarity.radius_px
        and abs(a.width_px - b.width_px) <= similarity.width_tolerance_px
        and min(turn, np.pi - turn) <= similarity.angle_tolerance
    )


def test_a_small_object_fills_its_places_with_alternates_a_pads_width_apart():
    # A 5-8 cm mesh gives few grasps apart (a 5 cm similarity radius holds every grasp at an
    # angle), so the places left go to alternates before any grasp that does not fit: similar
    # grasps that fit, each more than a finger pad's width from every grasp listed before it,
    # after all the grasps apart. Seeds 2 and 3 at qhigh: before the alternates, the sixth place
    # went to a grasp whose fingers do not fit (clearance_passed false, score 0 and 1).
    for seed in (2, 3):
        frame = frames("meshes", seed)["qhigh"]
        camera = frame.intrinsics.to_camera()
        candidates = gf.find_candidates(frame.depth, frame.rgb, camera=camera)
        similarity = gf.similarity_for(candidates, camera=camera)
        pad_px = gf.Config().finger_pad_width_m * camera.fx / np.median([c.depth for c in candidates])
        assert similarity.alternate_radius_px == pytest.approx(pad_px)
        grasps = gf.find_grasp(frame.depth, frame.rgb, camera=camera, n_best=6)
        assert len(grasps) == 6, seed
        alternates = [i for i, g in enumerate(grasps) if any(similar(g, h, similarity) for h in grasps[:i])]
        assert alternates, seed
        assert alternates == list(range(alternates[0], 6)), (seed, alternates)  # after every grasp apart
        for i in alternates:
            assert grasps[i].clearance_passed, (seed, i)
            gaps = [np.hypot(*np.subtract(grasps[i].center, h.center)) for h in grasps[:i]]
            assert min(gaps) > similarity.alternate_radius_px, (seed, i, gaps)
