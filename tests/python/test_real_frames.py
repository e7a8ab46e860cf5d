"""find_grasp on real RealSense frames (third_party/real_frames): units, holes, noise, the
explanation of each result, and where grasps land against the frames' object masks."""

from pathlib import Path

import numpy as np
import pytest

from grasp_masks import centres_on, on_mask

gf = pytest.importorskip("graspfind_cpp")
Image = pytest.importorskip("PIL.Image")

FRAMES = Path(__file__).resolve().parents[2] / "third_party" / "real_frames"
TABLETOP = [
    "blue_mug",
    "cheezit",
    "cylinder",
    "green_bowl",
    "mustard",
    "pepper",
    "red_mug",
    "sugar",
    "white_bowl",
    "white_mug",
]
BIN = ["arc-parallel-jaw/input-0", "arc-parallel-jaw/input-1", "arc-suction/test-image"]
ARC_DEPTH_SCALE = 1e-4  # the SR300 frames' 16-bit PNGs are in 0.1 mm


def camera_of(k):
    return gf.Camera(fx=k[0, 0], fy=k[1, 1], cx=k[0, 2], cy=k[1, 2])


def arc_depth_and_camera(folder, stem):
    """An ARC frame's depth (metres float32, 0 for no reading) and its camera."""
    base = FRAMES / folder
    depth = np.asarray(Image.open(base / f"{stem}.depth.png")).astype(np.float32) * np.float32(ARC_DEPTH_SCALE)
    camera_file = "test-camera-intrinsics.txt" if folder == "arc-suction" else f"camera-{stem[-1]}.intrinsics.txt"
    return depth, camera_of(np.loadtxt(base / camera_file))


def load(name):
    """(depth metres float32 with 0 or NaN for no reading, rgb, camera, object mask)."""
    if name in TABLETOP:
        f = np.load(FRAMES / "6dof-graspnet" / f"{name}.npz")
        return f["depth"], f["rgb"], camera_of(f["K"]), f["object_mask"] > 0
    folder, stem = name.split("/")
    depth, camera = arc_depth_and_camera(folder, stem)
    rgb = np.asarray(Image.open(FRAMES / folder / f"{stem}.color.png").convert("RGB"))
    mask = np.asarray(Image.open(FRAMES / folder / f"{stem}.mask.png")) > 0
    return depth, rgb, camera, mask


def resampled(depth, mask, camera, scale):
    """The frame as a camera of `scale` times the resolution would give it: nearest-neighbour (a
    sensor's pixels are readings, never blends of two), the intrinsics by Camera.resized."""
    import cv2

    rows, cols = depth.shape
    size = (round(cols * scale), round(rows * scale))
    depth = cv2.resize(depth, size, interpolation=cv2.INTER_NEAREST)
    if mask is not None:
        mask = cv2.resize(mask.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST) > 0
    sized = gf.Camera(camera.fx, camera.fy, camera.cx, camera.cy, width=cols, height=rows)
    return depth, mask, sized.resized(*size)


@pytest.mark.parametrize("name", TABLETOP + BIN)
@pytest.mark.parametrize("with_rgb", [True, False])
def test_every_real_frame_is_conditioned_and_explained(name, with_rgb):
    depth, rgb, camera, _ = load(name)
    holes = int((~(np.isfinite(depth) & (depth > 0))).sum())
    grasps, why = gf.find_grasp_explained(depth, rgb if with_rgb else None, camera=camera)
    assert why.pixels == depth.size
    assert why.valid_pixels == depth.size - holes
    # Real sensors leave holes beside almost every step: many are bounded, and filled.
    assert 0 < why.filled_pixels <= holes
    # RealSense depth: between a tenth of a millimetre and a centimetre at the frame's depth.
    assert why.noise.samples >= 50
    assert 1e-4 < why.noise.sigma_m < 1e-2, why.noise
    assert why.edge_threshold >= gf.Config().edge_threshold
    assert why.grasps == len(grasps)
    assert why.emptied_by == ("" if grasps else "search"), str(why)
    assert sum(why.search.values()) - why.search["edge_pixels"] == why.search["edge_pixels"]


def test_an_rgb_image_does_not_change_what_the_default_object_test_finds():
    # The default test is depth's: colour is asked for by name, so an RGB image changes nothing.
    for name in ["red_mug", "arc-parallel-jaw/input-0"]:
        depth, rgb, camera, _ = load(name)
        with_rgb = gf.grasps_to_array(gf.find_grasp(depth, rgb, camera=camera))
        without = gf.grasps_to_array(gf.find_grasp(depth, None, camera=camera))
        np.testing.assert_array_equal(with_rgb, without)


# The target: a frame with a graspable object gets grasps, and their centres lie on it.
# Measured today (README, "The support rule"): all ten tabletop frames and both views of the first
# ARC bin get grasps, all on their objects (the bin's walls are fixtures, larger than
# max_object_size_m). The suction bin gets none: its floor, which its heap hides but for a tenth,
# is now its support, but the heap's objects touch each other and the walls, and stand in front of
# the floor as one region, a fixture. Strict: a fix makes it fail until the mark comes off.
KNOWN_MISSES = {"arc-suction/test-image"}


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(strict=True, reason="issue 12/13: see README"))
        if n in KNOWN_MISSES
        else n
        for n in TABLETOP + BIN
    ],
)
def test_grasps_on_a_real_frame_lie_on_its_objects(name):
    depth, _, camera, mask = load(name)
    grasps = gf.find_grasp(depth, None, camera=camera)
    assert grasps, "no grasp"
    on = centres_on(mask, grasps)
    assert on >= 0.95 * len(grasps), f"{on} of {len(grasps)} on the object"


# No rule is in pixels of one camera: the same frames at 0.5, 0.75 and 2 times their resolution
# (320 x 240, 480 x 360 and 1280 x 960) still put 95% of their grasps on an object (all of them,
# measured), and at least nine of the ten tabletop frames get one (the 90%; the white bowl
# gets none at 0.5 and 0.75). A variant of session 26's container floor lost three tabletop frames'
# grasps at 0.5 or 0.75; on the one traced, a standing box's foot, level with a floor, passed for one.
@pytest.mark.parametrize("scale", [0.5, 0.75, 2.0])
def test_grasps_on_a_real_frame_at_another_resolution_lie_on_its_objects(scale):
    grasps_on, grasps_all, tabletop_with_grasps = 0, 0, 0
    for name in TABLETOP + BIN:
        depth, _, camera, mask = load(name)
        depth, mask, camera = resampled(depth, mask, camera, scale)
        grasps = gf.find_grasp(depth, None, camera=camera)
        grasps_on += centres_on(mask, grasps)
        grasps_all += len(grasps)
        tabletop_with_grasps += bool(grasps) and name in TABLETOP
    assert tabletop_with_grasps >= 0.9 * len(TABLETOP), f"{tabletop_with_grasps} of {len(TABLETOP)} tabletop frames"
    assert grasps_on >= 0.95 * grasps_all, f"{grasps_on} of {grasps_all} on the objects"


# The second ARC view's bin, empty: its walls and the surround they stand in are one region larger
# than an object, a fixture, at any resolution. At 320 x 240 the surround once passed for a
# container's floor (it lies 27 degrees off the bin's floor), and the walls' inner faces for objects
# in it, grasped (objects.cpp, kFloorTiltRad).
@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0])
def test_an_empty_real_bin_gets_no_grasp(scale):
    depth, camera = arc_depth_and_camera("arc-parallel-jaw", "background-1")
    depth, _, camera = resampled(depth, None, camera, scale)
    grasps, why = gf.find_grasp_explained(depth, None, camera=camera)
    assert grasps == [], str(why)


# A RealSense blurs the last pixels before an occluding contour, so the chords there run along the
# closing line; the body's section, a circle whose contours' rays touch it, shows the contour
# instead (round_section, search.cpp). Before it, the red mug was grasped by its handle only and
# the mustard bottle by its shoulders; both are grasped across the body, 7-8 cm, with fingers that fit.
@pytest.mark.parametrize("name", ["red_mug", "mustard"])
def test_a_real_mug_and_bottle_are_grasped_across_their_body(name):
    depth, _, camera, mask = load(name)
    grasps = gf.find_grasp(depth, None, camera=camera)
    across = [g for g in grasps if g.width_m > 0.06 and g.clearance_passed and on_mask(mask, g)]
    assert across, [(round(g.width_m, 3), g.clearance_passed) for g in grasps]
