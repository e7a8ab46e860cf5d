"""Sensor models: what a real depth camera would stream for a rendered Frame.

    model = sensor_model("structured_light")     # or SENSORS[name]: see SENSOR_NAMES
    noisy = model.apply(frame, seed, scale=1.0)  # a new Frame: float32 metres, 0 = no reading
    raw = device_depth(noisy.depth, model.depth_scale)  # the uint16 stream of the device

Every model is seeded and deterministic: the same frame, seed (an int or a numpy Generator) and
scale give the same bytes. `scale` multiplies the random noise, the axial and lateral standard
deviations (the issue's "twice typical" is scale=2); quantisation, shadows and dropouts belong
to the device and do not scale. Only the depth changes: rgb, segmentation, the camera and the
objects stay those of the rendered frame, so trials and ground truth still see the clean world.

Shadows are geometric, never random blobs. A triangulating sensor measures a point only if both
of its viewpoints see it: the camera, and a projector (structured light) or a second imager
(active stereo) beside it. The frame's table and objects are rendered again from that second
viewpoint, `baseline_m` along the camera's +x (image right) with the same orientation, and a
camera pixel whose 3-D point lies behind that view's z-buffer gets no reading. The Kinect's
projector, the D400's right imager and Zivid's projector all sit on that side (Zivid: "the x-axis
points right towards the projector"), so the holes fall on the left (-u) of near objects.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as p

from .camera import Intrinsics, backproject
from .client import DirectClient
from .frame import Frame
from .objects import build_body
from .render import render_pinhole
from .scene import TABLE_SIZE_M, block_shapes

SECOND_VIEW_NEAR_M = 0.05  # the second viewpoint's near plane; nothing of the scene is closer
SECOND_VIEW_FAR_M = 5.0
SECOND_VIEW_RGBA = (0.5, 0.5, 0.5, 1.0)  # only its depth is read
DEPTH_STEP_M = 0.01  # neighbours this far apart in depth sit on two sides of a depth edge


# --- the pieces every model is made of --------------------------------------------------------


def _valid(depth):
    return np.isfinite(depth) & (depth > 0)


def render_depth_from(frame, intrinsics, T_world_view, near_m=SECOND_VIEW_NEAR_M, far_m=SECOND_VIEW_FAR_M):
    """z-depth (float32, metres) of the frame's table, objects and fixtures seen by a pinhole at T_world_view.

    The world is rebuilt from the Frame alone (the table, and each object and fixture as
    build_body rebuilds it: its parts and its whole pose) on a pybullet client of its own, so a
    frame can be degraded after its Scene has closed. (Rebuilt as a block of its size at its yaw,
    a lying body stood upright and a mesh was its bounding box: from the second view they hid
    most of what the camera saw of them, 97% of a small mesh's pixels.)
    """
    with DirectClient() as world:
        c = world.client
        table_z = frame.table_top_z_m - TABLE_SIZE_M[2] / 2
        collision, visual = block_shapes(c, "box", TABLE_SIZE_M, SECOND_VIEW_RGBA)
        p.createMultiBody(0, collision, visual, basePosition=[0.0, 0.0, table_z], physicsClientId=c)
        for obj in (*frame.objects, *frame.fixtures):
            build_body(c, obj, SECOND_VIEW_RGBA)
        _, depth, _ = render_pinhole(c, intrinsics, T_world_view, near_m, far_m)
    return depth


def occluded_from_second_view(frame, baseline_m, tolerance_m=0.002, relative_tolerance=0.005):
    """Pixels (bool (H, W)) whose surface point a viewpoint baseline_m along the camera's +x cannot see.

    The second view has the camera's orientation and focal length, so a camera point at depth z
    lands on the same image row, fx * baseline_m / z pixels to the left; its image is widened to
    the left by the largest such shift, so that every camera point falls inside it. A point is
    occluded when the second view's z-buffer, interpolated there, is nearer than the point by
    more than tolerance_m + relative_tolerance * z (the rendered depths of one surface agree to
    far less).
    """
    depth = np.asarray(frame.depth, dtype=np.float64)
    valid = _valid(depth)
    if not valid.any() or baseline_m == 0:
        return np.zeros(depth.shape, dtype=bool)
    K = frame.intrinsics
    # (at most twice the image's width: what lies nearer than that reads the second view's border)
    margin = min(int(math.ceil(K.fx * baseline_m / depth[valid].min())) + 2, 2 * K.width)
    view = Intrinsics(fx=K.fx, fy=K.fy, cx=K.cx + margin, cy=K.cy, width=K.width + margin, height=K.height)
    offset = np.eye(4)
    offset[0, 3] = baseline_m
    zbuffer = render_depth_from(frame, view, np.asarray(frame.camera_pose_world) @ offset).astype(np.float64)
    z = np.where(valid, depth, 1.0)
    rows, cols = np.indices(depth.shape)
    cols_view = np.clip(cols + margin - K.fx * baseline_m / z, 0, view.width - 1)
    # The surface the second view sees, linearly between its two pixel columns around the point:
    # a surface it sees edge-on (a side face) is then not taken for an occluder of itself.
    left = np.floor(cols_view).astype(int)
    right = np.minimum(left + 1, view.width - 1)
    weight = cols_view - left
    seen = (1 - weight) * zbuffer[rows, left] + weight * zbuffer[rows, right]
    return valid & (seen < depth - (tolerance_m + relative_tolerance * depth))


def outside_second_view(depth, intrinsics, baseline_m):
    """Pixels (bool) whose point falls off the left of a second imager of the camera's own size
    baseline_m along +x: the D400's "left invalid depth band", fx b / z pixels wide."""
    depth = np.asarray(depth, dtype=np.float64)
    valid = _valid(depth)
    cols = np.indices(depth.shape)[1]
    return valid & (cols - intrinsics.fx * baseline_m / np.where(valid, depth, np.inf) < -0.5)


def _neighbours(a, fill):
    """The four 4-neighbours of every pixel (right, left, down, up), `fill` beyond the border."""
    padded = np.pad(a, 1, constant_values=fill)
    return np.stack([padded[1:-1, 2:], padded[1:-1, :-2], padded[2:, 1:-1], padded[:-2, 1:-1]])


def incidence_angle(depth, intrinsics):
    """The angle (rad) between each pixel's surface normal and its viewing ray; NaN without depth.

    The normal is the cross product of the surface's tangents along u and v, each a one-sided
    difference of back-projected points taken on the side whose depth changes less, so that a
    depth step is not taken for a surface seen edge-on, while a real grazing surface (a side
    face seen from a tilted camera) is.
    """
    depth = np.where(_valid(depth), np.asarray(depth, dtype=np.float64), np.nan)
    v, u = np.indices(depth.shape)
    points = backproject(intrinsics, u, v, depth)
    tangents = []
    for axis in (1, 0):
        forward = np.diff(points, axis=axis, append=np.nan)
        backward = np.diff(points, axis=axis, prepend=np.nan)
        dz_forward = np.nan_to_num(np.abs(forward[..., 2]), nan=np.inf)
        dz_backward = np.nan_to_num(np.abs(backward[..., 2]), nan=np.inf)
        tangents.append(np.where((dz_forward <= dz_backward)[..., None], forward, backward))
    normal = np.cross(tangents[0], tangents[1])
    cos = np.abs(np.sum(normal * points, axis=-1)) / (np.linalg.norm(normal, axis=-1) * np.linalg.norm(points, axis=-1))
    with np.errstate(invalid="ignore"):
        return np.arccos(np.clip(cos, 0.0, 1.0))


def dark_surface_dropout(rgb, rng, dark=15.0, bright=30.0):
    """Pixels (bool) too dark to return the pattern: certain at luminance <= dark, none >= bright.

    Luminance is Rec. 601's 0.299 R + 0.587 G + 0.114 B on 0..255, a stand-in for the surface's
    reflectance in the near infrared; in between, the chance of a dropout falls linearly.
    """
    luminance = np.asarray(rgb, dtype=np.float64) @ np.array([0.299, 0.587, 0.114])
    chance = np.clip((bright - luminance) / (bright - dark), 0.0, 1.0)
    return rng.random(luminance.shape) < chance


def lateral_jitter(depth, rng, sigma_px):
    """Each pixel reads the depth of a pixel displaced by N(0, sigma_px) in u and v (nearest), so
    depth edges come out ragged while a surface keeps its depths."""
    h, w = depth.shape
    v, u = np.indices(depth.shape)
    dv, du = rng.normal(0.0, 1.0, (2, h, w)) * sigma_px
    return depth[np.clip(np.rint(v + dv).astype(int), 0, h - 1), np.clip(np.rint(u + du).astype(int), 0, w - 1)]


def flying_pixels(depth, rng, fraction, step_m=DEPTH_STEP_M):
    """A fraction of the pixels beside a depth edge get a depth between theirs and their neighbour's
    across the edge (mixed returns from both surfaces), uniformly anywhere in between."""
    neighbours = _neighbours(depth, np.nan)
    jump = np.nan_to_num(np.abs(neighbours - depth), nan=0.0)
    across = np.take_along_axis(neighbours, np.argmax(jump, axis=0)[None], axis=0)[0]
    edge = _valid(depth) & (jump.max(axis=0) > step_m) & _valid(across)
    mixed = rng.random(depth.shape) < fraction
    weight = rng.random(depth.shape)
    return np.where(edge & mixed, depth + weight * (across - depth), depth)


def smooth_depth_edges(depth, step_m=DEPTH_STEP_M):
    """The pixels beside a depth edge take the mean of the valid depths of their 3 x 3 window: a
    stereo matcher's window straddles the edge there, and rounds it off."""
    valid = _valid(depth)
    z = np.where(valid, depth, 0.0)
    padded, weights = np.pad(z, 1), np.pad(valid.astype(np.float64), 1)
    h, w = depth.shape
    total = sum(padded[i : i + h, j : j + w] for i in range(3) for j in range(3))
    count = sum(weights[i : i + h, j : j + w] for i in range(3) for j in range(3))
    jump = np.nan_to_num(np.abs(_neighbours(depth, np.nan) - depth), nan=0.0).max(axis=0)
    edge = valid & (jump > step_m)
    return np.where(edge, total / np.maximum(count, 1.0), depth)


def _recursive_pass(z, alpha, delta_m, reverse):
    """One pass of spatial_edge_preserving_filter along axis 1, all rows at once."""
    columns = range(z.shape[1] - 1, -1, -1) if reverse else range(z.shape[1])
    out = z.copy()
    state = previous = z[:, columns[0]]  # the first column starts the state, unfiltered
    for c in columns[1:]:
        raw = z[:, c]
        same_surface = (raw > 0) & (previous > 0) & (np.abs(raw - previous) < delta_m)
        state = np.where(same_surface, alpha * raw + (1.0 - alpha) * state, raw)
        out[:, c] = state
        previous = raw
    return out


def spatial_edge_preserving_filter(depth, alpha=0.5, delta_m=0.020, iterations=2):
    """The RealSense SDK's spatial edge-preserving filter (librealsense's `spatial_filter`, after
    Gastal and Oliveira's domain transform; its defaults: alpha 0.5, delta 20 depth units, 1 mm
    each at the D400's default scale, 2 iterations): a recursive exponential filter along each row,
    both ways, then each column, reset wherever neighbours differ by delta_m or more (an edge) or
    either has no reading. It keeps steps, but smooths across whatever falls by less than delta_m
    a pixel, so the last pixels before a curved body's contour (a 40 mm cylinder falls 7 mm in its
    first pixel) come out nearer and flatter than the body: the blurred contour that real D400
    frames show (`third_party/real_frames/6dof-graspnet`: 0.2-1.4 mm a pixel over a mug's last six)."""
    z = np.asarray(depth, dtype=np.float64)
    for _ in range(iterations):
        z = _recursive_pass(z, alpha, delta_m, reverse=False)
        z = _recursive_pass(z, alpha, delta_m, reverse=True)
        z = _recursive_pass(z.T, alpha, delta_m, reverse=False)
        z = _recursive_pass(z, alpha, delta_m, reverse=True).T
    return z


def quantise_disparity(depth, focal_px, baseline_m, step_px):
    """Depth as a triangulating sensor reports it: disparity d = f b / z rounded to step_px, then
    z = f b / d. The depth step is z^2 step_px / (f b), growing with z squared."""
    fb = focal_px * baseline_m
    valid = _valid(depth)
    disparity = np.rint(fb / np.where(valid, depth, 1.0) / step_px) * step_px
    return np.where(valid & (disparity > 0), fb / np.maximum(disparity, step_px), 0.0)


def inpaint_depth(depth, rescale_factor=0.5):
    """Holes filled as gqcnn's examples fill them (autolab_core's DepthImage.inpaint, with gqcnn's
    inpaint_rescale_factor 0.5): downscale by nearest neighbour, fill the holes of the small image
    by repeatedly averaging their valid 8-neighbours until none is left, upscale bilinearly and
    take the filled values at the holes only. Edges beside holes come out smeared.
    """
    from scipy import ndimage

    depth = np.where(_valid(depth), np.asarray(depth, dtype=np.float64), 0.0)
    if not depth.any():
        return depth
    h, w = depth.shape
    sh, sw = max(1, int(round(h * rescale_factor))), max(1, int(round(w * rescale_factor)))
    rows = np.minimum((np.arange(sh) * h / sh).astype(int), h - 1)
    cols = np.minimum((np.arange(sw) * w / sw).astype(int), w - 1)
    known = depth[np.ix_(rows, cols)]
    small = known.copy()
    ring = np.array([[1.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 1.0]])
    while not small.all():
        count = ndimage.convolve((small > 0).astype(np.float64), ring, mode="reflect")
        total = ndimage.convolve(small, ring, mode="reflect")
        small = np.where(known > 0, known, np.where(count > 0, total / np.maximum(count, 1.0), 0.0))
    # Pixel centres aligned, as an image resize does: source = (target + 0.5) * small / large - 0.5.
    v = (np.arange(h) + 0.5) * sh / h - 0.5
    u = (np.arange(w) + 0.5) * sw / w - 0.5
    grid = np.meshgrid(v, u, indexing="ij")
    filled = ndimage.map_coordinates(small, grid, order=1, mode="nearest")
    return np.where(depth > 0, depth, filled)


def device_depth(depth_m, depth_scale):
    """The uint16 image a device streams: round(depth / depth_scale), 0 for no reading (and for a
    depth beyond 65535 units, which the format cannot hold)."""
    depth_scale = float(depth_scale)
    if not (math.isfinite(depth_scale) and depth_scale > 0):
        raise ValueError(f"depth_scale: must be positive and finite (metres per unit), got {depth_scale}")
    depth_m = np.asarray(depth_m, dtype=np.float64)
    units = np.rint(np.where(_valid(depth_m), depth_m, 0.0) / depth_scale)
    return np.where(units <= np.iinfo(np.uint16).max, units, 0).astype(np.uint16)


# --- the models -------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SensorModel:
    """A named sensor: apply(frame, rng, scale) gives the frame as the sensor would see it.

    baseline_m: the second viewpoint (projector or second imager) along the camera's +x.
    depth_scale: metres per unit of the device's uint16 depth stream (see device_depth).
    """

    name: str
    baseline_m: float
    depth_scale: float

    def apply(self, frame, rng, scale=1.0):
        """A new Frame whose depth (float32 metres, 0 = no reading) is this sensor's view of `frame`."""
        if not isinstance(frame, Frame):
            raise ValueError(f"frame: expected a graspfind.sim.Frame, got {type(frame).__name__}")
        depth = np.asarray(frame.depth)
        if depth.shape != (frame.intrinsics.height, frame.intrinsics.width):
            raise ValueError(
                f"frame: depth of shape {depth.shape} does not match the intrinsics' "
                f"{frame.intrinsics.height} x {frame.intrinsics.width}"
            )
        scale = check_noise_scale(scale)
        if rng is None or isinstance(rng, bool) or not isinstance(rng, (int, np.integer, np.random.Generator)):
            raise ValueError(f"rng: expected an int seed or a numpy Generator (so the result repeats), got {rng!r}")
        degraded = self.degrade(frame, np.random.default_rng(rng), scale)
        return dataclasses.replace(frame, depth=np.where(_valid(degraded), degraded, 0.0).astype(np.float32))

    def degrade(self, frame, rng, scale):
        raise NotImplementedError(f"{type(self).__name__} must define degrade(frame, rng, scale)")


def check_noise_scale(scale):
    """scale as a float; ValueError unless it is finite and >= 0."""
    try:
        value = float(scale)
    except (TypeError, ValueError):
        raise ValueError(f"scale: expected a number, got {scale!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise ValueError(f"scale: the noise multiplier must be finite and >= 0, got {scale!r}")
    return value


@dataclasses.dataclass(frozen=True)
class StructuredLight(SensorModel):
    """Kinect v1 / PrimeSense / Xtion: an IR projector baseline_m beside the IR camera.

    - Disparity in 1/8 px (Konolige and Mihelich, "Technical description of Kinect calibration",
      ROS wiki: baseline about 7.5 cm, focal length about 580 px at 640 x 480; Khoshelham and
      Elberink 2012, "Accuracy and resolution of Kinect depth data for indoor mapping
      applications", Sensors 12(2), give the depth resolution this implies, growing with z^2).
      The focal length is the frame's fx: the disparity is counted in the frame's own pixels.
    - Axial noise, Nguyen, Izadi and Lovell 2012, "Modeling Kinect sensor noise for improved 3D
      reconstruction and tracking" (3DIMPVT): sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 m, plus
      0.0001 / sqrt(z) * theta^2 / (pi/2 - theta)^2 m at an incidence angle theta;
      lateral noise sigma_L = 0.8 px (their 0.8 + 0.035 theta / (pi/2 - theta) px, whose angle
      term stays below 0.1 px short of 60 degrees).
    - Holes where the projector cannot see (rendered from its pose), on surfaces seen at more
      than grazing_limit_rad from their normal, and on dark surfaces; flying pixels, a
      flying_fraction of the pixels beside a depth edge, between the edge's two sides.
    """

    name: str = "structured_light"
    baseline_m: float = 0.075
    depth_scale: float = 0.001  # OpenNI's and libfreenect's millimetres
    disparity_step_px: float = 1.0 / 8.0
    lateral_sigma_px: float = 0.8
    grazing_limit_rad: float = math.radians(75.0)
    flying_fraction: float = 0.3

    def axial_sigma_m(self, z, theta=0.0):
        """Nguyen et al.'s axial standard deviation (m) at depth z (m) and incidence angle theta (rad)."""
        z, theta = np.asarray(z, dtype=np.float64), np.asarray(theta, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            angle_term = 0.0001 / np.sqrt(z) * theta**2 / (np.pi / 2 - theta) ** 2
        return 0.0012 + 0.0019 * (z - 0.4) ** 2 + np.nan_to_num(angle_term, nan=0.0, posinf=0.0)

    def depth_step_m(self, z, focal_px):
        """The spacing of the depths the disparity can give at depth z: z^2 step / (f b)."""
        return np.asarray(z, dtype=np.float64) ** 2 * self.disparity_step_px / (focal_px * self.baseline_m)

    def holes(self, frame, theta, rng):
        """No reading: the projector's shadow, grazing surfaces, dark surfaces."""
        return (
            occluded_from_second_view(frame, self.baseline_m)
            | (np.nan_to_num(theta, nan=0.0) > self.grazing_limit_rad)
            | dark_surface_dropout(frame.rgb, rng)
        )

    def degrade(self, frame, rng, scale):
        clean = np.asarray(frame.depth, dtype=np.float64)
        theta = incidence_angle(clean, frame.intrinsics)
        holes = self.holes(frame, theta, rng)
        z = lateral_jitter(clean, rng, self.lateral_sigma_px * scale)
        z = flying_pixels(z, rng, self.flying_fraction)
        z = z + rng.normal(0.0, 1.0, z.shape) * self.axial_sigma_m(z, np.nan_to_num(theta, nan=0.0)) * scale
        z = quantise_disparity(z, frame.intrinsics.fx, self.baseline_m, self.disparity_step_px)
        return np.where(holes, 0.0, z)


@dataclasses.dataclass(frozen=True)
class ActiveStereo(SensorModel):
    """RealSense D415 / D435: two IR imagers baseline_m apart (D435 50 mm, D415 55 mm) and a pattern.

    - Depth RMS error = z^2 x subpixel / (f x baseline), subpixel 0.08 px, f the focal length in
      pixels (Intel RealSense D400 Series Product Family Datasheet, and Grunnet-Jepsen et al.,
      "Tuning depth cameras for best performance"; here f is the frame's fx).
    - Occlusion holes beside near edges: points the right imager cannot see (rendered from it),
      and the datasheet's invalid band at the image's left, which the right imager does not see.
    - Smoothing: the matcher's window rounds depth edges off (smooth_depth_edges).
    - With `spatial_filter` (the model "active_stereo_filtered"): the SDK's spatial
      edge-preserving filter, which a user or the RealSense Viewer turns on, smooths across a
      curved body's fall to its contour (spatial_edge_preserving_filter), as the real tabletop
      frames show. It runs on the depth before the noise is added, so that the noise on a flat
      surface stays the datasheet's RMS error.
    - depth_scale 0.001: the D415's and D435's default depth unit, 1 mm.
    """

    name: str = "active_stereo"
    baseline_m: float = 0.050
    depth_scale: float = 0.001
    subpixel_px: float = 0.08
    spatial_filter: bool = False

    def rms_error_m(self, z, focal_px):
        """The datasheet's depth RMS error (m) at depth z (m) for a focal length of focal_px."""
        return np.asarray(z, dtype=np.float64) ** 2 * self.subpixel_px / (focal_px * self.baseline_m)

    def degrade(self, frame, rng, scale):
        clean = np.asarray(frame.depth, dtype=np.float64)
        holes = occluded_from_second_view(frame, self.baseline_m)
        holes |= outside_second_view(clean, frame.intrinsics, self.baseline_m)
        z = smooth_depth_edges(clean)
        if self.spatial_filter:
            z = spatial_edge_preserving_filter(z)
        z = z + rng.normal(0.0, 1.0, z.shape) * self.rms_error_m(z, frame.intrinsics.fx) * scale
        return np.where(holes, 0.0, z)


@dataclasses.dataclass(frozen=True)
class IndustrialStructuredLight(SensorModel):
    """Photoneo PhoXi / Zivid: phase-shifted structured light with a long baseline.

    - Sub-millimetre noise: sigma = sigma_ref_m (z / z_ref_m)^2, a triangulating sensor's growth
      with z^2, through 0.1 mm at 0.65 m: the order of the "temporal noise" (Photoneo: the
      standard deviation on a diffuse plane of 80% albedo) of the PhoXi 3D Scanner M and of the
      "point precision" of Zivid 2 in their datasheets; the exact figure varies by model.
    - Large projector shadows: a long baseline, 0.25 m (of the order of these scanners'
      projector-to-camera distance; chosen, not a datasheet figure), rendered from the
      projector's pose; no reading on surfaces seen at more than grazing_limit_rad from their
      normal.
    - depth_scale 0.0001: 0.1 mm units, the finest a uint16 stream of a metre-range bin holds.
    """

    name: str = "industrial"
    baseline_m: float = 0.25
    depth_scale: float = 0.0001
    sigma_ref_m: float = 0.0001
    z_ref_m: float = 0.65
    grazing_limit_rad: float = math.radians(80.0)

    def sigma_m(self, z):
        """The axial standard deviation (m) at depth z (m)."""
        return self.sigma_ref_m * (np.asarray(z, dtype=np.float64) / self.z_ref_m) ** 2

    def degrade(self, frame, rng, scale):
        clean = np.asarray(frame.depth, dtype=np.float64)
        theta = np.nan_to_num(incidence_angle(clean, frame.intrinsics), nan=0.0)
        holes = occluded_from_second_view(frame, self.baseline_m) | (theta > self.grazing_limit_rad)
        z = clean + rng.normal(0.0, 1.0, clean.shape) * self.sigma_m(clean) * scale
        return np.where(holes, 0.0, z)


@dataclasses.dataclass(frozen=True)
class Inpainted(StructuredLight):
    """A structured-light (PrimeSense) frame with its holes filled as gqcnn's examples fill theirs
    (inpaint_depth, rescale factor 0.5): no holes, and edges smeared where the holes were."""

    name: str = "inpainted"
    inpaint_rescale_factor: float = 0.5

    def degrade(self, frame, rng, scale):
        return inpaint_depth(super().degrade(frame, rng, scale), self.inpaint_rescale_factor)


SENSORS = {
    m.name: m
    for m in (
        StructuredLight(),
        ActiveStereo(),
        ActiveStereo(name="active_stereo_filtered", spatial_filter=True),
        IndustrialStructuredLight(),
        Inpainted(),
    )
}
SENSOR_NAMES = tuple(SENSORS)


def sensor_model(name):
    """The model named `name` (one of SENSOR_NAMES); ValueError naming the choices otherwise."""
    if name not in SENSORS:
        raise ValueError(f"sensor: unknown sensor model {name!r}; give one of {list(SENSOR_NAMES)}")
    return SENSORS[name]


def sensor_transform(name, scale=1.0):
    """frame, rng -> the named sensor's frame at `scale`: the hook the trials call on each frame."""
    model, scale = sensor_model(name), check_noise_scale(scale)

    def transform(frame, rng):
        return model.apply(frame, rng, scale)

    return transform
