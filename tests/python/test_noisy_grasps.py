"""find_grasp's poses and fingers on sensor frames (graspfind.sim.sensors at twice their noise).

On such depth a normal from four readings 2 px apart tilts by tens of degrees, and a ragged
silhouette puts contacts a pixel or two inside an object's outline. The approach is fitted to
the surface between the contacts, and the fingers open past the outline they would strike.
"""

import math

import graspfind_cpp as gf
import numpy as np
import pytest

from grasp_masks import centres_on, on_mask
from graspfind.sim import SENSOR_NAMES, sensor_transform
from graspfind.sim.objects import object_masks
from graspfind.trials import SceneTrials, render_scene, scene_spec


def tilt_deg(normal, axis):
    return math.degrees(math.acos(min(1.0, abs(float(np.dot(normal, axis)) / np.linalg.norm(normal)))))


def four_point_normal(depth, intrinsics, u, v, reach=2):
    """The normal of the four readings `reach` px from (u, v): what the pose read before."""

    def point(uu, vv):
        z = float(depth[vv, uu])
        return np.array([(uu - intrinsics.cx) / intrinsics.fx * z, (vv - intrinsics.cy) / intrinsics.fy * z, z])

    return np.cross(point(u + reach, v) - point(u - reach, v), point(u, v + reach) - point(u, v - reach))


SENSORS = ("structured_light", "active_stereo", "inpainted")


def noisy_frame(name):
    """The UR5's three cubes at qhigh (the table straight below the camera), at twice the noise."""
    spec = scene_spec(0, seed=0)
    return sensor_transform(name, 2.0)(render_scene(spec), np.random.default_rng(spec.seed))


@pytest.fixture(scope="module", params=SENSORS)
def noisy(request):
    return request.param, noisy_frame(request.param)


def test_approaches_are_the_tables_normal_where_four_readings_tilt_by_tens_of_degrees(noisy):
    name, frame = noisy
    camera = frame.intrinsics.to_camera()
    grasps = gf.find_grasp(frame.depth, None, camera=camera, n_best=6)
    assert len(grasps) == 6, name
    axis = np.array([0.0, 0.0, 1.0])  # the table's normal: qhigh looks straight down
    tilts = [tilt_deg(np.asarray(g.pose)[:3, 2], axis) for g in grasps]
    assert max(tilts) < 5.0, (name, tilts)
    # The frame is one on which the old estimate failed: the four readings at the centres tilt.
    naive = []
    for g in grasps:
        u, v = (int(round(c)) for c in g.center)
        n = four_point_normal(frame.depth, frame.intrinsics, u, v)
        if np.linalg.norm(n) > 0 and all(
            frame.depth[v + dv, u + du] > 0 for du, dv in [(2, 0), (-2, 0), (0, 2), (0, -2)]
        ):
            naive.append(tilt_deg(n, axis))
    assert naive and max(naive) > 15.0, (name, naive)


def test_the_trials_hold_every_grasp_at_twice_a_structured_light_sensors_noise():
    """Before the fitted approach and the wider opening, 3 of these 6 fingers landed on the cubes."""
    spec = scene_spec(0, seed=0)
    with SceneTrials(spec, "qhigh", sensor_transform("structured_light", 2.0)) as scene:
        record = scene.run(None, 6)
    top = record["trials"][:6]
    assert len(top) == 6
    assert [t["reason"] for t in top] == ["held"] * 6


def openings_past_nominal(frame):
    """Each of the top 12 grasps' pre-grasp opening past its nominal (width + a margin a side), m,
    and the margin used: the config's plus the sensor's blended band (Explanation.clearance_margin_m)."""
    camera = frame.intrinsics.to_camera()
    grasps, why = gf.find_grasp_explained(frame.depth, None, camera=camera, n_best=12)
    margin = why.clearance_margin_m
    return [g.pre_grasp_opening_m - (g.width_m + 2 * margin) for g in grasps], margin


def test_jaws_open_past_a_ragged_outline_by_at_most_a_second_margin(noisy):
    name, frame = noisy
    extra, margin = openings_past_nominal(frame)
    assert min(extra) > -1e-9 and max(extra) < 2 * margin + 1e-9, (name, extra)


def test_a_sensors_margin_adds_its_blended_band_at_the_median_depth(noisy):
    """Contacts sit on the first unblended pixel, up to 2 px inside the object's true side."""
    name, frame = noisy
    _, why = gf.find_grasp_explained(frame.depth, None, camera=frame.intrinsics.to_camera())
    band = 2 * why.noise.reference_m / frame.intrinsics.fx
    assert why.clearance_margin_m == pytest.approx(gf.Config().clearance_margin_m + band), name
    clean = render_scene(scene_spec(0, seed=0))
    _, clean_why = gf.find_grasp_explained(clean.depth, None, camera=clean.intrinsics.to_camera())
    assert clean_why.clearance_margin_m == gf.Config().clearance_margin_m


def test_on_these_frames_some_fingers_would_strike_the_outline_at_the_nominal_opening():
    """The frames above exercise the widening: some grasps open past the nominal."""
    widened = {name: sum(e > 0.001 for e in openings_past_nominal(noisy_frame(name))[0]) for name in SENSORS}
    assert sum(widened.values()) >= 3, widened


def centres_on_objects(frame, found):
    """How many of the grasps' or candidates' centres lie on an object's mask."""
    masks = object_masks(frame).values()
    return sum(any(on_mask(m, g) for m in masks) for g in found)


@pytest.mark.parametrize("name", SENSOR_NAMES)
def test_a_bin_seen_by_any_sensor_gets_grasps_all_on_its_objects(name):
    """Before session 23 no bin under any sensor model got a grasp. The noise drops the pixels of
    its floor, 10 mm above the table, out of the mask, and those holes were read as the outside,
    so the bin was no container. Under inpainting, the ramp filled in beside a wall then put the
    rim's outline 3 cm out, and the rim passed for an object."""
    for seed in (0, 1):
        spec = scene_spec(0, seed, ("bin",))
        frame = sensor_transform(name, 1.0)(render_scene(spec), np.random.default_rng(spec.seed))
        grasps = gf.find_grasp(frame.depth, None, camera=frame.intrinsics.to_camera(), n_best=6)
        assert len(grasps) == 6, (name, seed)
        assert centres_on_objects(frame, grasps) == 6, (name, seed)


def test_every_block_whose_sides_the_spatial_filter_spread_into_ramps_gets_candidates():
    """The RealSense spatial filter turns a 30 mm block's sides into ramps of 1-7 mm a pixel over
    eight pixels, under the 7.5 mm edge threshold: the mixed scene's second block got none."""
    spec = scene_spec(1, seed=0)
    assert spec.kind == "mixed"
    frame = sensor_transform("active_stereo_filtered", 1.0)(render_scene(spec), np.random.default_rng(spec.seed))
    candidates = gf.find_candidates(frame.depth, None, camera=frame.intrinsics.to_camera())
    masks = object_masks(frame)
    for obj in frame.objects:
        assert centres_on(masks[obj.body_id], candidates), obj.name
