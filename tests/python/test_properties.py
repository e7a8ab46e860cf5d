"""Properties that hold for every depth image (issue 5), checked with hypothesis on random frames.

Frames: a base (constant, ramp or noise) with random boxes, steps, and NaN and zero holes, with and
without RGB and a camera. For each: no exception; every grasp possible (inside the image, angle in
[0, pi), no wider than the gripper opens, contacts on valid depth, finite score); the same input
gives the same output; a mirrored frame gives the mirrored candidates and grasps of the same quality.
Derandomized, so CI sees the same examples every run; GRASPFIND_PROPERTY_EXAMPLES raises the count.
"""

import math
import os

import graspfind_cpp as gf
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("GRASPFIND_PROPERTY_EXAMPLES", "150"))
SETTINGS = settings(
    max_examples=EXAMPLES,
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
COLOURS = [(220, 30, 30), (240, 140, 20), (230, 220, 40), (40, 90, 220)]  # red, orange, yellow, blue


@st.composite
def frames(draw, max_side=80):
    """(depth, rgb or None, camera or None): a random scene, all from one numpy seed hypothesis picks.

    Mostly table tops (a base at 0.4-1.2 m with boxes 1-10 cm nearer, which give grasps), with
    noise, steps and holes of every kind of invalid reading, and sometimes pure noise or tiny
    frames, which give none.
    """
    # Hypothesis favours small draws (tiny frames, no boxes); the numpy generator spreads them out.
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    tiny = draw(st.integers(0, 9)) == 0
    h, w = (int(rng.integers(2, 12) if tiny else rng.integers(24, max_side + 1)) for _ in range(2))
    base = draw(st.sampled_from(["constant", "ramp", "noise"]))
    z0 = rng.uniform(0.4, 1.2)
    v, u = np.mgrid[0:h, 0:w]
    if base == "constant":
        depth = np.full((h, w), z0)
    elif base == "ramp":
        depth = z0 + rng.uniform(-0.002, 0.002) * u + rng.uniform(-0.002, 0.002) * v
    else:
        depth = z0 + rng.normal(0.0, draw(st.sampled_from([0.0003, 0.002, 0.02])), (h, w))
    rgb = np.full((h, w, 3), 110, np.uint8)
    for _ in range(int(rng.integers(0, 5))):  # boxes, nearer than the base
        bh, bw = (int(rng.integers(min(6, side), min(40, side) + 1)) for side in (h, w))
        r0, c0 = int(rng.integers(0, h - bh + 1)), int(rng.integers(0, w - bw + 1))
        depth[r0 : r0 + bh, c0 : c0 + bw] -= rng.uniform(0.01, 0.1)
        rgb[r0 : r0 + bh, c0 : c0 + bw] = COLOURS[int(rng.integers(len(COLOURS)))]
    if draw(st.booleans()):  # a step across the image
        if rng.random() < 0.5:
            depth[:, int(rng.integers(w)) :] += rng.uniform(-0.1, 0.1)
        else:
            depth[int(rng.integers(h)) :, :] += rng.uniform(-0.1, 0.1)
    holes = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.0, 0.003, 0.03, 0.3]))
    depth[holes] = rng.choice([0.0, np.nan, np.inf, -np.inf, -1.0], size=int(holes.sum()))
    depth = depth.astype(draw(st.sampled_from([np.float32, np.float64])))
    camera = None
    if draw(st.booleans()):
        f = rng.uniform(300.0, 900.0)
        camera = gf.Camera(fx=f, fy=f * rng.uniform(0.95, 1.05), cx=(w - 1) / 2, cy=(h - 1) / 2)
    return depth, (rgb if draw(st.booleans()) else None), camera


def max_opening_px(grasp, depth, camera, config):
    """The widest the gripper opens, in pixels, where the grasp's search started."""
    if camera is None:
        return config.max_opening_px
    z = float(depth[grasp.p1[1], grasp.p1[0]])
    return config.max_opening_m * camera.fx / z


def assert_possible(grasps, depth, camera, config, n_best):
    h, w = depth.shape
    assert len(grasps) <= n_best
    for g in grasps:
        u, v = g.center
        assert 0 <= u <= w - 1 and 0 <= v <= h - 1, g
        assert 0.0 <= g.angle < math.pi, g
        assert math.isfinite(g.score), g
        for pu, pv in (g.p1, g.p2):
            assert 0 <= pu < w and 0 <= pv < h, g
            z = float(depth[pv, pu])
            assert math.isfinite(z) and z > 0, (g, z)
        assert 0 < g.width_px <= max_opening_px(g, depth, camera, config) + 1.0, g  # 1 px slack
        if camera is not None and g.pose is not None:
            assert np.isfinite(g.pose).all() and math.isfinite(g.width_m), g


@SETTINGS
@given(frames(), st.integers(1, 12))
def test_every_grasp_is_possible(frame, n_best):
    depth, rgb, camera = frame
    config = gf.Config()
    grasps = gf.find_grasp(depth, rgb, camera=camera, config=config, n_best=n_best)
    assert_possible(grasps, depth, camera, config, n_best)
    for c in gf.find_candidates(depth, rgb, camera=camera, config=config):
        assert 0.0 <= c.angle < math.pi
        for pu, pv in (c.p1, c.p2):
            z = float(depth[pv, pu])
            assert math.isfinite(z) and z > 0


@SETTINGS
@given(frames())
def test_spatial_hash_scores_equal_brute_force_scores(frame):
    depth, rgb, camera = frame
    candidates = gf.find_candidates(depth, rgb, camera=camera)
    hashed = gf.score_candidates(candidates, camera=camera)
    brute = gf.score_candidates_brute_force(candidates, camera=camera)
    assert [(s.support, s.score) for s in hashed] == [(s.support, s.score) for s in brute]


@SETTINGS
@given(frames())
def test_the_same_input_gives_the_same_output(frame):
    depth, rgb, camera = frame
    first = gf.grasps_to_array(gf.find_grasp(depth, rgb, camera=camera))
    again = gf.grasps_to_array(
        gf.find_grasp(depth.copy(), None if rgb is None else rgb.copy(), camera=camera, config=gf.Config())
    )
    np.testing.assert_array_equal(first, again)


# --- mirror symmetry ----------------------------------------------------------------------------


def mirrored(depth, rgb, camera, axis):
    """The frame flipped left-right (axis 1) or up-down (axis 0), with the camera's centre mirrored too."""
    h, w = depth.shape
    flip = np.fliplr if axis == 1 else np.flipud
    if camera is not None:
        cx = w - 1 - camera.cx if axis == 1 else camera.cx
        cy = h - 1 - camera.cy if axis == 0 else camera.cy
        camera = gf.Camera(fx=camera.fx, fy=camera.fy, cx=cx, cy=cy)
    return flip(depth), None if rgb is None else flip(rgb), camera


def mirror_point(p, shape, axis):
    h, w = shape
    u, v = p
    return (w - 1 - u, v) if axis == 1 else (u, h - 1 - v)


def contact_pairs(candidates):
    """The candidates as a multiset of unordered contact pairs."""
    pairs = {}
    for c in candidates:
        key = frozenset([tuple(c.p1), tuple(c.p2)])
        pairs[key] = pairs.get(key, 0) + 1
    return pairs


@SETTINGS
@given(frames(), st.sampled_from([0, 1]))
def test_a_mirrored_frame_gives_the_mirrored_candidates(frame, axis):
    depth, rgb, camera = frame
    # With a camera the search keeps only surfaces within max_surface_slope of the table plane,
    # which RANSAC fits from samples whose order the mirror changes: on these noisy frames the
    # two fits may differ in the last digits and flip a borderline surface. Opening the slope
    # limit fully keeps every other step of the camera path under the exact mirror test.
    config = gf.Config()
    config.max_surface_slope = np.pi / 2
    original = gf.find_candidates(depth, rgb, camera=camera, config=config)
    flipped = gf.find_candidates(*mirrored(depth, rgb, camera, axis), config=config)
    expected = {}
    for pair, n in contact_pairs(original).items():
        expected[frozenset(mirror_point(p, depth.shape, axis) for p in pair)] = n
    assert contact_pairs(flipped) == expected


def same_plane_mirrored(plane, flipped, shape, axis):
    """Whether `flipped` (1/z = a u + b v + c, or None) is `plane` mirrored about `axis` (0: rows)."""
    if plane is None or flipped is None:
        return plane is None and flipped is None
    a, b, c = plane
    mirror = (a, -b, c + b * (shape[0] - 1)) if axis == 0 else (-a, b, c + a * (shape[1] - 1))
    return np.allclose(mirror, flipped, rtol=1e-6, atol=1e-9)


@SETTINGS
@given(frames(), st.sampled_from([0, 1]))
def test_a_mirrored_frame_without_a_camera_gives_grasps_of_the_same_quality(frame, axis):
    # With a camera the candidates' depths set the similarity radius: see
    # test_mirrored_scores_with_a_camera below.
    # The foreground test reads the supporting plane, and RANSAC draws its samples in raster order
    # from a grid the mirror does not map onto itself: where two planes nearly tie (a frame of a
    # few flat levels), the two fits may choose differently. The property holds where both fits
    # chose the same plane.
    depth, rgb, _ = frame
    original, why = gf.find_grasp_explained(depth, rgb, n_best=6)
    flipped, why_flipped = gf.find_grasp_explained(*mirrored(depth, rgb, None, axis), n_best=6)
    assume(same_plane_mirrored(why.support_plane, why_flipped.support_plane, depth.shape, axis))
    assert len(flipped) == len(original)
    np.testing.assert_allclose(sorted(g.score for g in flipped), sorted(g.score for g in original), atol=1e-9)


def test_mirrored_scores_with_a_camera():
    # Three 5 cm boxes on a noisy table at 0.4 m. Seed 182 of this generator once showed an
    # asymmetry (scores 2.017964 and, flipped up-down, 2.017989): the core read a centre's depth
    # at lround(centre); it now averages the pixels a half-pixel centre touches.
    rng = np.random.default_rng(182)
    depth = (0.4 + rng.normal(0.0, 0.002, (64, 64))).astype(np.float32)
    for _ in range(3):
        bh, bw = (int(x) for x in rng.integers(9, 30, 2))
        r0, c0 = (int(x) for x in rng.integers(0, 64 - 30, 2))
        depth[r0 : r0 + bh, c0 : c0 + bw] -= 0.05
    camera = gf.Camera(fx=600.0, fy=600.0, cx=31.5, cy=31.5)
    config = gf.Config()
    config.require_clearance = False  # these 6-20 mm boxes stand closer together than the fingers need
    original = gf.find_grasp(depth, None, camera=camera, config=config)
    flipped = gf.find_grasp(*mirrored(depth, None, camera, 0), config=config)
    assert len(original) > 0
    assert sorted(g.score for g in flipped) == pytest.approx(sorted(g.score for g in original), abs=1e-9)


@pytest.mark.parametrize("axis", [0, 1])
def test_the_mirror_helpers_are_their_own_inverse(axis):
    depth = np.arange(12.0).reshape(3, 4)
    d2, _, _ = mirrored(*mirrored(depth, None, None, axis), axis)
    np.testing.assert_array_equal(d2, depth)
    assert mirror_point(mirror_point((1, 2), depth.shape, axis), depth.shape, axis) == (1, 2)
