"""graspfind.sim: the UR5 model, the named views, the renderer's geometry and the ground truth."""

import numpy as np
import pytest

from graspfind.sim import (
    CONFIGURATIONS,
    JOINT_NAMES,
    TABLE_TOP_Z_M,
    Intrinsics,
    Scene,
    backproject,
    camera_pose_world,
    flange_pose_world,
    grasp_pose_to_world,
    pixel_angle,
    project,
    true_grasps,
    world_to_camera,
)
from graspfind.sim.placement import Disc, footprint, footprint_distance, polygon_distance

STATED_VIEWS = {  # name: (camera height above the table top in m or None, tilt deg, distance m)
    "qhigh": (0.60, 0.0, 0.60),
    "qlow": (0.35, 0.0, 0.35),
    "qhigher": (0.90, 0.0, 0.90),
    "qtilt15": (None, 15.0, 0.60),
    "qtilt30": (None, 30.0, 0.60),
}
SEEDS = (0, 1, 2)
MIXED_SHAPES = ["cylinder", "box", "cylinder", "box"]
MIXED_SIZES = [0.05, (0.08, 0.03, 0.04), (0.04, 0.04, 0.06), 0.06]


@pytest.fixture(scope="module")
def scene():
    with Scene(seed=0) as world:
        yield world


@pytest.fixture(scope="module")
def qhigh_frame(scene):
    return scene.render("qhigh")


def _plane_depth(frame, u, v):
    """z-depth of the table plane along the rays of pixels (u, v), from the camera's pose."""
    T = frame.camera_pose_world
    normal_cam = T[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    rays = backproject(frame.intrinsics, u, v, 1.0)  # points at z = 1 on each ray
    return (TABLE_TOP_Z_M - T[2, 3]) / (rays @ normal_cam)


def test_urdf_flange_and_camera_match_the_dh_forward_kinematics(scene):
    rng = np.random.default_rng(0)
    joint_vectors = [*CONFIGURATIONS.values(), np.zeros(6), *rng.uniform(-np.pi, np.pi, (6, 6))]
    for q in joint_vectors:
        scene.set_joint_positions(q)
        for link, dh_pose in (
            ("flange", flange_pose_world(q)),
            ("camera_link", camera_pose_world(q)),
        ):
            pose = scene.link_pose_world(link)
            assert np.linalg.norm(pose[:3, 3] - dh_pose[:3, 3]) < 1e-3, (link, q)
            assert np.abs(pose[:3, :3] - dh_pose[:3, :3]).max() < 1e-4, (link, q)


def test_urdf_has_the_six_named_revolute_joints_and_two_fingers(scene):
    assert list(scene.joint_index)[:6] == list(JOINT_NAMES)
    assert {"left_finger_joint", "right_finger_joint"} <= set(scene.joint_index)
    assert "camera_link" in scene.link_index


def test_each_named_configuration_has_its_stated_height_tilt_and_target(scene):
    for name, (height_m, tilt_deg, distance_m) in STATED_VIEWS.items():
        scene.set_joint_positions(name)
        T = scene.camera_pose_world()
        axis, position = T[:3, 2], T[:3, 3]
        tilt = np.degrees(np.arccos(-axis[2]))
        assert abs(tilt - tilt_deg) < 1.0, name
        if height_m is not None:
            assert abs(position[2] - TABLE_TOP_Z_M - height_m) < 0.01, name
        # the optical axis meets the table at the block area's centre, distance_m away
        hit = position + axis * (TABLE_TOP_Z_M - position[2]) / axis[2]
        assert np.linalg.norm(hit[:2]) < 0.01, name
        assert abs(np.linalg.norm(position - [0, 0, TABLE_TOP_Z_M]) - distance_m) < 0.01, name


def test_frame_has_documented_dtypes_shapes_and_intrinsics(qhigh_frame, scene):
    f = qhigh_frame
    assert f.rgb.shape == (480, 640, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (480, 640) and f.depth.dtype == np.float32
    assert f.segmentation.shape == (480, 640) and f.segmentation.dtype == np.int32
    assert f.camera_pose_world.shape == (4, 4) and f.camera_pose_world.dtype == np.float64
    K = f.intrinsics
    assert (K.width, K.height, K.cx, K.cy) == (640, 480, 319.5, 239.5)
    assert K.fx == K.fy == pytest.approx(480 / (2 * np.tan(np.radians(30))))
    small = scene.render("qhigh", width=161, height=97)
    assert small.rgb.shape == (97, 161, 3) and small.depth.shape == (97, 161)
    assert small.intrinsics.cx == 80.0 and small.intrinsics.cy == 48.0


def test_table_depth_at_qhigh_is_the_true_z_depth_of_the_table_plane(qhigh_frame, scene):
    f = qhigh_frame
    v, u = np.nonzero(f.segmentation == scene.table_id)
    assert np.abs(f.depth[v, u] - _plane_depth(f, u, v)).max() < 0.002
    height_m = f.camera_pose_world[2, 3] - TABLE_TOP_Z_M
    assert np.abs(f.depth[v, u] - height_m).max() < 0.002  # straight down: z is the height


def test_intrinsics_match_the_renderer_to_a_small_fraction_of_a_pixel(scene):
    # A tilted and rolled view makes the table's depth vary along u and v; half a pixel of
    # error in cx or cy would show as ~0.3 mm of mean depth error here.
    q = CONFIGURATIONS["qtilt30"] + np.array([0, 0, 0, 0, 0, 0.7])
    for width, height in ((640, 480), (321, 201)):
        f = scene.render(q, width=width, height=height)
        v, u = np.nonzero((f.segmentation == scene.table_id) & (f.depth < 1.2))
        assert np.abs(f.depth[v, u] - _plane_depth(f, u, v)).mean() < 5e-5


def test_camera_sees_no_robot_and_the_table_fills_every_named_view(scene):
    for name in CONFIGURATIONS:
        seg = scene.render(name).segmentation
        assert not np.any(seg == scene.robot_id), name
        assert not np.any(seg < 0), name  # no background: the table fills the view


def check_top_centres(f, where):
    """Each object's top-face centre projects onto it in the segmentation mask, and the pixel
    backprojected with its depth lands within 5 mm of it in the world."""
    for obj in f.objects:
        top = obj.top_center_world()
        u, v = project(f.intrinsics, f.camera_pose_world, top)
        col, row = round(float(u)), round(float(v))
        assert f.segmentation[row, col] == obj.body_id, (where, obj.name)
        p_cam = backproject(f.intrinsics, col, row, f.depth[row, col])
        p_world = f.camera_pose_world @ np.append(p_cam, 1.0)
        assert np.linalg.norm(p_world[:3] - top) < 0.005, (where, obj.name)


@pytest.mark.parametrize("seed", SEEDS)
def test_top_face_centres_project_onto_their_blocks_and_backproject_within_5mm(seed):
    with Scene(seed=seed) as world:
        for name in CONFIGURATIONS:
            f = world.render(name)
            check_top_centres(f, (seed, name))


def test_same_seed_gives_identical_frames():
    frames = []
    for _ in range(2):
        with Scene(seed=7) as world:
            frames.append(world.render("qtilt15"))
    a, b = frames
    for field in ("rgb", "depth", "segmentation", "camera_pose_world"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert [o.position_m for o in a.objects] == [o.position_m for o in b.objects]


def test_different_seeds_give_different_placements():
    placements = set()
    for seed in range(5):
        with Scene(seed=seed) as world:
            placements.add(tuple(o.position_m + (o.yaw_rad,) for o in world.objects))
    assert len(placements) == 5


def test_default_blocks_are_the_three_coloured_cubes(scene):
    assert [o.color_name for o in scene.objects] == ["orange", "red", "yellow"]
    for obj in scene.objects:
        assert obj.size_m == (0.05, 0.05, 0.05)
        assert 0 <= obj.yaw_rad < np.pi / 2
        assert obj.position_m[2] == pytest.approx(TABLE_TOP_Z_M + 0.025)


def test_blocks_never_overlap_and_keep_a_2cm_gap_in_many_seeds():
    for seed in range(40):
        with Scene(seed=seed, n_blocks=4, sizes=[0.05, (0.08, 0.03, 0.04), 0.04, 0.06]) as world:
            polys = [footprint(o.position_m[:2], o.size_m[:2], o.yaw_rad) for o in world.objects]
            for i in range(len(polys)):
                for j in range(i):
                    assert polygon_distance(polys[i], polys[j]) >= 0.02 - 1e-12, (seed, i, j)


def test_polygon_distance_is_exact_for_axis_aligned_squares():
    a = footprint((0, 0), (0.05, 0.05), 0.0)
    assert polygon_distance(a, footprint((0.07, 0), (0.05, 0.05), 0.0)) == pytest.approx(0.02)
    assert polygon_distance(a, footprint((0.04, 0.01), (0.05, 0.05), 0.3)) == 0.0


def test_non_cubes_colours_and_counts_are_options():
    sizes = [(0.08, 0.03, 0.04), (0.04, 0.04, 0.02)]
    colors = ["yellow", ("blue", (0.1, 0.2, 0.9))]
    with Scene(seed=3, n_blocks=2, sizes=sizes, colors=colors) as world:
        f = world.render("qhigh")
        assert [o.size_m for o in f.objects] == sizes
        assert [o.color_name for o in f.objects] == ["yellow", "blue"]
        for obj in f.objects:
            u, v = project(f.intrinsics, f.camera_pose_world, obj.top_center_world())
            assert f.segmentation[round(float(v)), round(float(u))] == obj.body_id


def test_true_grasps_follow_the_angle_convention_and_the_projected_width(qhigh_frame):
    f = qhigh_frame
    for obj, truth in zip(f.objects, true_grasps(f.objects, f.intrinsics, f.camera_pose_world)):
        assert truth.body_id == obj.body_id and len(truth.grasps) == 2
        a, b = truth.grasps
        assert abs(np.cos(a.angle - b.angle)) < 0.02  # the two axes are perpendicular
        for g in truth.grasps:
            assert 0 <= g.angle < np.pi and g.fits_gripper
            closing = np.subtract(g.p2, g.p1) / g.width_px
            assert abs(abs(np.dot(closing, (np.sin(g.angle), -np.cos(g.angle)))) - 1) < 1e-9
            depth_m = f.camera_pose_world[2, 3] - obj.top_center_world()[2]
            assert g.width_px == pytest.approx(0.05 * f.intrinsics.fx / depth_m, rel=0.01)
            for t in (0.1, 0.9):  # points between the contacts lie on the block
                u, v = np.add(g.p1, t * np.subtract(g.p2, g.p1))
                assert f.segmentation[round(v), round(u)] == obj.body_id


def test_pixel_angle_is_zero_for_vertical_closing_and_half_pi_for_horizontal():
    assert pixel_angle((10, 20), (10, 0)) == pytest.approx(0.0)
    assert pixel_angle((10, 0), (10, 20)) == pytest.approx(0.0)
    assert pixel_angle((0, 5), (20, 5)) == pytest.approx(np.pi / 2)


def test_project_and_backproject_are_inverses_and_poses_compose(qhigh_frame):
    f, rng = qhigh_frame, np.random.default_rng(1)
    points = rng.uniform([-0.2, -0.2, 0.0], [0.2, 0.2, 0.1], (20, 3))
    u, v = project(f.intrinsics, f.camera_pose_world, points)
    u_k, v_k = project(f.intrinsics.matrix(), f.camera_pose_world, points)
    assert np.allclose(u, u_k) and np.allclose(v, v_k)
    z = world_to_camera(f.camera_pose_world, points)[:, 2]
    p_cam = backproject(f.intrinsics, u, v, z)
    assert np.allclose((p_cam @ f.camera_pose_world[:3, :3].T) + f.camera_pose_world[:3, 3], points)
    pose_cam = np.eye(4)
    pose_cam[:3, 3] = p_cam[0]
    assert np.allclose(grasp_pose_to_world(f.camera_pose_world, pose_cam)[:3, 3], points[0])
    with pytest.raises(ValueError, match="pose_cam"):
        grasp_pose_to_world(f.camera_pose_world, np.eye(3))


def test_any_joint_vector_is_accepted_and_bad_ones_name_the_argument(scene):
    scene.set_joint_positions([0.1, -1.0, -1.8, -1.8, -1.5, 0.3])
    with pytest.raises(ValueError, match="q"):
        scene.set_joint_positions([0.0] * 5)
    with pytest.raises(ValueError, match="colors"):
        Scene(colors=["mauve"])


def test_several_worlds_can_exist_and_close_independently(qhigh_frame):
    with Scene(seed=0) as other:
        frame = other.render("qhigh")
    assert np.array_equal(frame.depth, qhigh_frame.depth)


def test_intrinsics_convert_to_the_cpp_camera():
    gf = pytest.importorskip("graspfind_cpp")
    camera = Intrinsics.from_vertical_fov(640, 480, 60.0).to_camera()
    assert isinstance(camera, gf.Camera)
    assert camera.fx == pytest.approx(480 / (2 * np.tan(np.radians(30))))


def test_blocks_lie_inside_every_named_view_with_a_margin():
    intrinsics = Intrinsics.from_vertical_fov(640, 480, 60.0)
    for seed in range(40):
        with Scene(seed=seed) as world:
            corners = np.concatenate([o.top_corners_world() for o in world.objects])
        for name, q in CONFIGURATIONS.items():
            u, v = project(intrinsics, camera_pose_world(q), corners)
            assert u.min() > 10 and u.max() < 629 and v.min() > 10 and v.max() < 469, (seed, name)


@pytest.fixture(scope="module")
def cylinder_frame():
    """One 5 cm-diameter, 5 cm-high upright cylinder at qhigh."""
    with Scene(seed=0, n_blocks=1, sizes=[0.05], shapes="cylinder") as world:
        return world.render("qhigh")


def test_cylinders_are_scene_objects_with_a_shape_and_a_radius():
    with Scene(seed=4, n_blocks=4, sizes=MIXED_SIZES, shapes=MIXED_SHAPES) as world:
        objects = world.objects
    assert [o.shape for o in objects] == MIXED_SHAPES
    assert [o.name for o in objects] == ["cylinder_0", "block_1", "cylinder_2", "block_3"]
    assert [o.radius_m for o in objects] == [0.025, None, 0.02, None]
    assert objects[2].size_m == (0.04, 0.04, 0.06)  # a cylinder's size is its bounding box
    assert objects[2].top_center_world()[2] == pytest.approx(TABLE_TOP_Z_M + 0.06)
    ax, ay = objects[0].top_axes_world()
    assert abs(ax @ ay) < 1e-12 and abs(ax[2]) < 1e-12 and abs(ay[2]) < 1e-12  # two horizontal diameters


@pytest.mark.parametrize("seed", SEEDS)
def test_cylinder_top_centres_project_onto_their_cylinders_and_backproject_within_5mm(seed):
    with Scene(seed=seed, n_blocks=4, sizes=MIXED_SIZES, shapes=MIXED_SHAPES) as world:
        for name in CONFIGURATIONS:
            f = world.render(name)
            assert f.rgb.shape == (480, 640, 3) and f.depth.dtype == np.float32
            check_top_centres(f, (seed, name))


def test_a_cylinder_looks_round_from_above(cylinder_frame):
    # The TinyRenderer draws a cylinder as a 32-sided prism: its top's outline lies within the
    # prism's sagitta (r (1 - cos(pi / 32)) = 0.12 mm) of the true circle, i.e. within a pixel.
    f, obj = cylinder_frame, cylinder_frame.objects[0]
    mask = f.segmentation == obj.body_id
    u, v = project(f.intrinsics, f.camera_pose_world, obj.top_center_world())
    depth_m = f.camera_pose_world[2, 3] - obj.top_center_world()[2]
    radius_px = obj.radius_m * f.intrinsics.fx / depth_m
    rows, cols = np.indices(mask.shape)
    r = np.hypot(cols - u, rows - v)
    top = mask & (np.abs(f.depth - depth_m) < 0.002)  # the flat top, not the side wall
    assert top[r < radius_px - 1.5].all()
    assert not top[r > radius_px + 1.5].any()


def test_cylinders_and_boxes_keep_a_2cm_gap_in_many_seeds():
    for seed in range(40):
        with Scene(seed=seed, n_blocks=4, sizes=MIXED_SIZES, shapes=MIXED_SHAPES) as world:
            fps = [
                Disc(np.array(o.position_m[:2]), o.radius_m)
                if o.shape == "cylinder"
                else footprint(o.position_m[:2], o.size_m[:2], o.yaw_rad)
                for o in world.objects
            ]
            for i in range(len(fps)):
                for j in range(i):
                    assert footprint_distance(fps[i], fps[j]) >= 0.02 - 1e-12, (seed, i, j)


def test_footprint_distance_is_exact_for_discs_and_squares():
    square = footprint((0, 0), (0.05, 0.05), 0.0)
    disc = Disc(np.array([0.07, 0.0]), 0.025)
    assert footprint_distance(disc, Disc(np.array([0.0, 0.12]), 0.03)) == pytest.approx(np.hypot(0.07, 0.12) - 0.055)
    assert footprint_distance(square, disc) == pytest.approx(0.02)
    assert footprint_distance(disc, square) == pytest.approx(0.02)
    corner = Disc(np.array([0.035, 0.035]), 0.01)  # nearest the square's corner (0.025, 0.025)
    assert footprint_distance(square, corner) == pytest.approx(np.hypot(0.01, 0.01) - 0.01)
    assert footprint_distance(square, Disc(np.array([0.01, 0.0]), 0.001)) == 0.0  # centre inside
    assert footprint_distance(square, Disc(np.array([0.03, 0.0]), 0.01)) == 0.0  # overlapping


def test_cylinder_true_grasps_allow_any_angle_and_have_the_projected_diameter(cylinder_frame):
    f, obj = cylinder_frame, cylinder_frame.objects[0]
    (truth,) = true_grasps(f.objects, f.intrinsics, f.camera_pose_world)
    depth_m = f.camera_pose_world[2, 3] - obj.top_center_world()[2]
    assert len(truth.grasps) == 2
    for g in truth.grasps:
        assert g.any_angle and g.fits_gripper and g.width_m == 0.05
        assert g.width_px == pytest.approx(0.05 * f.intrinsics.fx / depth_m, rel=1e-3)
    with Scene(seed=0) as world:  # boxes keep their angle
        box_truth = true_grasps(world.objects, f.intrinsics, f.camera_pose_world)
    assert not any(g.any_angle for t in box_truth for g in t.grasps)


def test_detector_finds_a_centred_grasp_of_the_diameter_on_a_5cm_cylinder(cylinder_frame):
    gf = pytest.importorskip("graspfind_cpp")
    from graspfind.evaluate import matches, world_pose

    f, obj = cylinder_frame, cylinder_frame.objects[0]
    grasps = gf.find_grasp(f.depth, f.rgb, camera=f.intrinsics.to_camera())
    assert grasps, "no grasp on the cylinder"
    top = obj.top_center_world()
    good = [
        g
        for g in grasps
        if np.linalg.norm(world_pose(g, f.camera_pose_world)[:3, 3] - top) < 0.01
        and abs(g.width_m - 2 * obj.radius_m) <= 0.15 * 2 * obj.radius_m
    ]
    assert good, [(g.center, g.width_m) for g in grasps]
    (truth,) = true_grasps(f.objects, f.intrinsics, f.camera_pose_world)
    assert any(matches(g, t) for g in good for t in truth.grasps)


def test_bad_shapes_and_cylinder_sizes_name_the_argument():
    with pytest.raises(ValueError, match="shapes: unknown shape 'sphere'"):
        Scene(n_blocks=1, sizes=[0.05], shapes=["sphere"])
    with pytest.raises(ValueError, match="shapes: expected one shape or 2, got 3"):
        Scene(n_blocks=2, shapes=["box", "cylinder", "box"])
    with pytest.raises(ValueError, match="sizes: a cylinder's size is its diameter"):
        Scene(n_blocks=1, sizes=[(0.05, 0.04, 0.05)], shapes="cylinder")
