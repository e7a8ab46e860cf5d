"""graspfind.sim.sensors: the sensor models' physics on rendered frames, and their bad input."""

import math

import numpy as np
import pybullet as p
import pytest

from graspfind.__main__ import main
from graspfind.sim import SENSOR_NAMES, Scene, device_depth, sensor_model, sensor_transform
from graspfind.sim.client import DirectClient
from graspfind.sim.scene import block_shapes
from graspfind.sim.sensors import (
    incidence_angle,
    inpaint_depth,
    occluded_from_second_view,
    render_depth_from,
    spatial_edge_preserving_filter,
)
from graspfind.trials import EVERYDAY_KINDS, SceneTrials, scene_specs

BLACK = ("black", (0.03, 0.03, 0.03))


@pytest.fixture(scope="module")
def frame():
    """qhigh over three 5 cm cubes: the table is a plane at 0.6 m, straight below the camera."""
    with Scene(seed=0) as scene:
        return scene.render("qhigh")


@pytest.fixture(scope="module")
def degraded(frame):
    return {name: sensor_model(name).apply(frame, 3) for name in SENSOR_NAMES}


def open_table(frame, margin_px=12):
    """Table pixels at least margin_px from every object pixel (no edge effects there)."""
    table = frame.segmentation == frame.segmentation[2, 2]
    objects = ~table
    near = np.zeros_like(objects)
    for dv in range(-margin_px, margin_px + 1, 3):
        for du in range(-margin_px, margin_px + 1, 3):
            near |= np.roll(objects, (dv, du), axis=(0, 1))
    return table & ~near


def residual_std(clean, noisy, region):
    region = region & (noisy > 0)
    return float(np.std(noisy[region].astype(np.float64) - clean[region]))


@pytest.mark.parametrize("name", SENSOR_NAMES)
def test_a_seed_reproduces_the_bytes_and_another_seed_does_not(frame, degraded, name):
    again = sensor_model(name).apply(frame, np.random.default_rng(3))
    assert again.depth.tobytes() == degraded[name].depth.tobytes()
    assert sensor_model(name).apply(frame, 4).depth.tobytes() != again.depth.tobytes()
    assert again.depth.dtype == np.float32 and again.depth.shape == frame.depth.shape
    assert again.rgb is frame.rgb and again.segmentation is frame.segmentation


def test_frame_depth_is_flat_at_0_6_m_where_the_noise_is_measured(frame):
    table = open_table(frame)
    assert table.sum() > 100_000
    assert np.ptp(frame.depth[table]) < 1e-5 and abs(float(frame.depth[table].mean()) - 0.6) < 1e-5


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_structured_light_noise_on_the_table_is_nguyens_axial_sigma(frame, scale):
    model = sensor_model("structured_light")
    noisy = model.apply(frame, 11, scale).depth
    expected = scale * float(model.axial_sigma_m(0.6))  # 1.28 mm at scale 1
    measured = residual_std(frame.depth, noisy, open_table(frame))
    assert measured == pytest.approx(expected, rel=0.2)


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_active_stereo_noise_on_the_table_is_the_d400_rms_formula(frame, scale):
    model = sensor_model("active_stereo")
    noisy = model.apply(frame, 12, scale).depth
    expected = scale * 0.6**2 * 0.08 / (frame.intrinsics.fx * 0.050)  # 1.39 mm at scale 1
    assert float(model.rms_error_m(0.6, frame.intrinsics.fx)) == pytest.approx(expected / scale)
    assert residual_std(frame.depth, noisy, open_table(frame)) == pytest.approx(expected, rel=0.2)


@pytest.mark.parametrize("scale", [1.0, 2.0])
def test_industrial_noise_is_sub_millimetre_as_its_datasheet_model(frame, scale):
    model = sensor_model("industrial")
    expected = scale * float(model.sigma_m(0.6))  # 0.085 mm at scale 1
    assert expected < 1e-3
    noisy = model.apply(frame, 13, scale).depth
    assert residual_std(frame.depth, noisy, open_table(frame)) == pytest.approx(expected, rel=0.2)


def test_structured_light_depths_are_whole_eighths_of_a_pixel_of_disparity(frame, degraded):
    model, fx = sensor_model("structured_light"), frame.intrinsics.fx
    z = degraded["structured_light"].depth[open_table(frame)].astype(np.float64)
    z = z[z > 0]
    eighths = fx * model.baseline_m / z / model.disparity_step_px
    assert np.max(np.abs(eighths - np.rint(eighths))) < 1e-3
    levels = np.unique(np.round(z, 7))
    levels = levels[np.abs(levels - 0.6) < 0.003]  # the levels around the table's depth
    step = float(model.depth_step_m(0.6, fx))  # 1.44 mm at 0.6 m with this frame's fx
    assert len(levels) >= 3
    assert np.diff(levels) == pytest.approx(step, rel=0.02)


def world_height(frame):
    """Each pixel's height above the table (m), from its depth and the camera's pose."""
    K, T = frame.intrinsics, frame.camera_pose_world
    v, u = np.indices(frame.depth.shape)
    z = frame.depth.astype(np.float64)
    points_cam = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], axis=-1)
    return points_cam @ T[2, :3] + T[2, 3]


def projector_blocked(frame, baseline_m, pixels):
    """Independent of the renderer: does the segment from the projector to each pixel's 3-D point
    (stopped 3 mm short of it) hit an object? pybullet ray tests against the objects' shapes."""
    K, T = frame.intrinsics, frame.camera_pose_world
    v, u = pixels
    z = frame.depth[v, u].astype(np.float64)
    points_cam = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], axis=-1)
    points = points_cam @ T[:3, :3].T + T[:3, 3]
    projector = T[:3, :3] @ np.array([baseline_m, 0.0, 0.0]) + T[:3, 3]
    direction = points - projector
    ends = points - 0.003 * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    with DirectClient() as world:
        for obj in frame.objects:
            collision, _ = block_shapes(world.client, obj.shape, obj.size_m, [1, 1, 1, 1])
            p.createMultiBody(
                baseMass=0,
                baseCollisionShapeIndex=collision,
                basePosition=list(obj.pose_world[:3, 3]),
                baseOrientation=p.getQuaternionFromEuler([0, 0, obj.yaw_rad]),
                physicsClientId=world.client,
            )
        hits = []
        for start in range(0, len(ends), 4000):
            batch = p.rayTestBatch(
                [projector.tolist()] * len(ends[start : start + 4000]),
                ends[start : start + 4000].tolist(),
                physicsClientId=world.client,
            )
            hits += [hit[0] >= 0 for hit in batch]
    return np.array(hits)


@pytest.mark.parametrize("name", ["structured_light", "active_stereo", "industrial"])
def test_shadow_holes_are_where_a_ray_from_the_projector_is_blocked(frame, name):
    baseline = sensor_model(name).baseline_m
    shadow = occluded_from_second_view(frame, baseline)
    # Every pixel within reach of an object's shadow (the top faces and the table around them; not
    # the side faces, seen edge-on by the projector: a ray to those grazes the face and hits it).
    around = ~open_table(frame, margin_px=int(frame.intrinsics.fx * baseline * (1 / 0.55 - 1 / 0.6)) + 6)
    around &= np.isin(np.round(world_height(frame), 3), (0.0, 0.05))  # every block here is a 5 cm cube
    pixels = np.nonzero(around)
    blocked = projector_blocked(frame, baseline, pixels)
    assert shadow[pixels].sum() > 300
    # Exact but within 2 px of a shadow's or an object's outline, where the ray grazes an object's
    # edge by less than the second view's pixel.
    outline = np.zeros_like(shadow)
    for image in (shadow, frame.segmentation):
        for axis in (0, 1):
            outline |= image != np.roll(image, 1, axis=axis)
    edge = np.zeros_like(outline)
    for dv in range(-2, 3):
        for du in range(-2, 3):
            edge |= np.roll(outline, (dv, du), axis=(0, 1))
    disagree = blocked != shadow[pixels]
    assert not np.any(disagree & ~edge[pixels]), np.transpose(pixels)[disagree & ~edge[pixels]][:5]
    assert np.mean(disagree) < 0.015, f"{name}: {np.mean(disagree):.4f} of {len(blocked)} pixels disagree"
    assert not shadow[open_table(frame, margin_px=60)].any()


@pytest.mark.parametrize("name", ["structured_light", "active_stereo", "industrial"])
def test_shadows_fall_on_the_side_of_each_object_away_from_the_projector(frame, name):
    baseline = sensor_model(name).baseline_m
    shadow = occluded_from_second_view(frame, baseline)
    reach = int(math.ceil(frame.intrinsics.fx * baseline * (1 / 0.55 - 1 / 0.6))) + 1  # a shadow's width
    table = frame.segmentation == frame.segmentation[2, 2]
    # The projector is at +x (image right): every shadow pixel has an object at most `reach` pixels
    # to its right along its row, and every object casts a shadow to its left.
    object_to_the_right = np.zeros_like(shadow)
    for du in range(1, reach + 1):
        object_to_the_right[:, :-du] |= ~table[:, du:]
    assert shadow.any() and np.all(object_to_the_right[shadow])
    for obj in frame.objects:
        to_its_left = np.zeros_like(shadow)
        for du in range(1, reach + 1):
            to_its_left[:, :-du] |= frame.segmentation[:, du:] == obj.body_id
        assert (shadow & to_its_left).sum() > 10


@pytest.mark.parametrize("kind", EVERYDAY_KINDS)
def test_the_second_view_rebuilds_the_scene_the_camera_sees(kind):
    # From the camera's own pose the rebuilt world must give the camera's own depth: each object
    # with its parts and its whole pose, and the bin. Rebuilt as blocks at their yaw, lying bodies
    # stood upright and meshes were their bounding boxes (1-19% of these frames off by over 1 mm),
    # and from the second view they hid what the camera saw of them.
    spec = scene_specs(1, 0, kinds=[kind])[0]
    with SceneTrials(spec, "qhigh") as trials:
        f = trials.frame
    rebuilt = render_depth_from(f, f.intrinsics, f.camera_pose_world)
    off = np.abs(rebuilt.astype(np.float64) - f.depth) > 1e-3
    assert off.sum() <= 10, f"{kind}: {off.sum()} pixels differ by more than 1 mm"


def test_wider_baseline_casts_wider_shadows(frame):
    widths = [occluded_from_second_view(frame, b).sum() for b in (0.05, 0.075, 0.25)]
    assert widths[0] < widths[1] < widths[2]
    # About fx b (1/z_top - 1/z_table) pixels per row of shadow: 3.1, 4.7 and 15.7 px.
    assert widths[2] / widths[0] == pytest.approx(5.0, rel=0.25)


def test_structured_light_drops_dark_surfaces_and_keeps_bright_ones():
    with Scene(seed=2, n_blocks=2, colors=(BLACK, "orange")) as scene:
        dark_frame = scene.render("qhigh")
    noisy = sensor_model("structured_light").apply(dark_frame, 0).depth
    black, orange = (dark_frame.segmentation == obj.body_id for obj in dark_frame.objects)
    assert np.mean(noisy[black] > 0) < 0.02
    assert np.mean(noisy[orange] > 0) > 0.85


def test_incidence_angle_is_that_of_a_tilted_plane_and_ignores_depth_steps(frame):
    K = frame.intrinsics
    v, u = np.indices(frame.depth.shape)
    for tilt_deg in (0.0, 40.0, 80.0):
        # The plane z = 0.6 + tan(tilt) x through the optical axis, seen at the centre pixel.
        slope = math.tan(math.radians(tilt_deg))
        depth = 0.6 / (1 - slope * (u - K.cx) / K.fx)
        angle = incidence_angle(depth, K)[int(K.cy), int(K.cx)]
        assert math.degrees(angle) == pytest.approx(tilt_deg, abs=0.5)
    angle = incidence_angle(frame.depth, K)
    top = (frame.segmentation == frame.objects[0].body_id) & (np.abs(world_height(frame) - 0.05) < 1e-3)
    # No top-face pixel, those beside the edges included, is taken for a grazing surface.
    assert np.nanmax(angle[top]) < sensor_model("structured_light").grazing_limit_rad
    assert np.median(angle[top]) < math.radians(20)


def test_structured_light_flying_pixels_lie_between_the_sides_of_edges(frame, degraded):
    noisy = degraded["structured_light"].depth
    between = (noisy > 0.55 + 0.008) & (noisy < 0.6 - 0.008)  # beyond 6 sigma of the noise
    assert between.sum() > 30
    assert not between[open_table(frame, margin_px=6)].any()


def test_active_stereo_has_the_d400_invalid_band_at_the_left_of_the_image(frame, degraded):
    depth = degraded["active_stereo"].depth
    band_px = frame.intrinsics.fx * 0.050 / 0.6  # fx b / z: 34.6 px on the table at 0.6 m
    assert np.all(depth[:, : int(band_px)] == 0)
    assert np.all(depth[:, int(band_px) + 1 : int(band_px) + 20] > 0)  # no object is that far left


def test_active_stereo_rounds_its_depth_edges(frame):
    model = sensor_model("active_stereo")
    smooth = model.apply(frame, 0, scale=0.0).depth  # no noise: only the geometry and the filter
    between = (smooth > 0.55 + 0.005) & (smooth < 0.6 - 0.005)
    clean_between = (frame.depth > 0.55 + 0.005) & (frame.depth < 0.6 - 0.005)
    assert between.sum() > clean_between.sum() + 100
    assert not between[open_table(frame, margin_px=6)].any()


def test_inpainted_frame_has_no_holes_and_fills_them_between_its_neighbours(frame, degraded):
    holed = sensor_model("structured_light").apply(frame, 3).depth
    filled = degraded["inpainted"].depth
    holes = holed == 0
    assert holes.sum() > 300 and np.all(filled > 0)
    assert np.array_equal(filled[~holes], holed[~holes])
    assert np.all((filled[holes] >= 0.55 - 0.01) & (filled[holes] <= 0.6 + 0.01))


def test_inpaint_of_a_step_with_a_hole_smears_it():
    depth = np.full((40, 40), 0.6)
    depth[:, 20:] = 0.5
    depth[:, 17:23] = 0.0
    filled = inpaint_depth(depth)
    assert np.all(filled > 0)
    row = filled[20, 16:24]
    assert np.all(np.diff(row) <= 1e-12) and 0.5 < row[3] < 0.6  # from 0.6 down to 0.5, in steps


def test_device_depth_is_the_uint16_stream_at_the_models_scale(frame, degraded):
    for name in SENSOR_NAMES:
        model, depth = sensor_model(name), degraded[name].depth
        raw = device_depth(depth, model.depth_scale)
        assert raw.dtype == np.uint16
        assert np.array_equal(raw == 0, depth == 0)
        assert np.max(np.abs(raw * model.depth_scale - depth)) <= model.depth_scale / 2 + 1e-7
    assert device_depth(np.array([[7.0, np.nan, -1.0]]), 0.0001).tolist() == [[0, 0, 0]]


def test_unknown_sensor_name_is_a_value_error_naming_the_choices():
    with pytest.raises(ValueError, match=r"sensor: unknown sensor model 'kinect2'; give one of \['structured_light'"):
        sensor_model("kinect2")


@pytest.mark.parametrize("scale", [-1.0, float("nan"), float("inf"), "twice"])
def test_bad_noise_scale_is_a_value_error_naming_it(frame, scale):
    with pytest.raises(ValueError, match="scale: "):
        sensor_model("active_stereo").apply(frame, 0, scale)
    with pytest.raises(ValueError, match="scale: "):
        sensor_transform("active_stereo", scale)


@pytest.mark.parametrize("rng", [None, 1.5, "0", True])
def test_missing_or_odd_seed_is_a_value_error_naming_rng(frame, rng):
    with pytest.raises(ValueError, match="rng: expected an int seed or a numpy Generator"):
        sensor_model("industrial").apply(frame, rng)


def test_a_frame_that_is_not_a_frame_is_a_value_error(frame):
    with pytest.raises(ValueError, match="frame: expected a graspfind.sim.Frame, got ndarray"):
        sensor_model("industrial").apply(frame.depth, 0)


@pytest.mark.parametrize("depth_scale", [0.0, -0.001, float("nan")])
def test_bad_depth_scale_is_a_value_error_naming_it(depth_scale):
    with pytest.raises(ValueError, match="depth_scale: must be positive and finite"):
        device_depth(np.ones((2, 2)), depth_scale)


def test_evaluate_rejects_an_unknown_sensor_with_status_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", "--scenes", "1", "--sensor", "kinect2"])
    assert exit_info.value.code == 2
    assert "unknown sensor model 'kinect2'" in capsys.readouterr().err


def test_evaluate_rejects_a_negative_noise_scale_with_status_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["evaluate", "--scenes", "1", "--sensor", "active_stereo", "--noise-scale", "-2"])
    assert exit_info.value.code == 2
    assert "scale: the noise multiplier must be finite and >= 0" in capsys.readouterr().err


def test_evaluate_runs_its_trials_on_sensor_frames(tmp_path, capsys):
    import json

    out = tmp_path / "eval.json"
    main(["evaluate", "--scenes", "1", "--seed", "0", "--n-best", "2", "--sensor", "industrial", "--json", str(out)])
    assert "sensor industrial x 1" in capsys.readouterr().out
    document = json.loads(out.read_text())
    assert document["sensor"] == "industrial" and document["noise_scale"] == 1.0
    assert document["figures"]["top1"]["n"] == 1


def sensor_targets():
    """bench/sensor_targets.py as a module (bench/ is no package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "bench" / "sensor_targets.py"
    spec = importlib.util.spec_from_file_location("sensor_targets", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_target_table_takes_n_scenes_of_each_kind_but_cylinders():
    specs = sensor_targets().target_specs(2, seed=0)
    assert sorted(s.kind for s in specs) == sorted(["ur5", "mixed", "many", "depth_only"] * 2)


def test_target_table_verdict_needs_the_target_and_3_points_of_clean():
    verdict = sensor_targets().verdict
    figures = {key: {"rate": rate} for key, rate in (("top1", 1.0), ("top_n", 0.96), ("coverage", 0.95))}
    assert verdict(figures, figures) == "ok"
    clean = {key: {"rate": 1.0} for key in figures}
    assert verdict(figures, clean) == "miss top_n,coverage"  # 4 and 5 points below clean


def test_target_table_rejects_zero_scenes_with_status_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        sensor_targets().main(["--scenes-per-kind", "0"])
    assert exit_info.value.code == 2
    assert "--scenes-per-kind: must be at least 1" in capsys.readouterr().err


def test_the_spatial_filter_keeps_steps_and_flat_surfaces_and_holes():
    depth = np.full((20, 60), 0.6)
    depth[:, 30:] = 0.55  # a 50 mm step: above the filter's 20 mm
    depth[5:8, 10:14] = 0.0
    out = spatial_edge_preserving_filter(depth)
    np.testing.assert_allclose(out, depth, atol=1e-12)


def test_the_spatial_filter_flattens_a_curved_bodys_fall_to_its_contour():
    # A lying cylinder of 40 mm seen from above at 1 mm a pixel, its axis 40 mm above the table:
    # the contour's step to the table (40 mm) stays, the body's fall before it (7 mm in the first
    # pixel, less further in) is smoothed, so its last pixels come out nearer than the body.
    r, x = 40, np.arange(120) - 60.0
    row = np.where(np.abs(x) < r, 0.6 - r * 1e-3 - np.sqrt(np.clip(r**2 - x**2, 0, None)) * 1e-3, 0.6)
    out = spatial_edge_preserving_filter(np.tile(row, (9, 1)))[4]
    body = np.abs(x) < r
    np.testing.assert_array_equal(out[~body], row[~body])
    contour = np.flatnonzero(body)[[0, -1]]
    assert np.all(row[contour] - out[contour] > 2e-3)
    assert abs(out[60] - row[60]) < 5e-4  # the crest, nearly flat, is kept within half a millimetre
