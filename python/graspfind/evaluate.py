"""Compare detected grasps with the true grasps of a simulated scene.

A detected grasp is correct for a block (issue 3's definition) when its centre lies within 20%
of the block's side of the top face's centre, its jaw axis within 10 degrees of one of the top
face's two axes (any axis, for a cylinder), and its opening within 15% of the block's size along
that axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CENTER_TOLERANCE = 0.20  # of the block's side, in pixels
ANGLE_TOLERANCE_RAD = math.radians(10.0)
WIDTH_TOLERANCE = 0.15  # of the block's size along the closing axis


def angle_difference_mod_pi(a: float, b: float) -> float:
    """The distance between two grasp angles, which are defined mod pi."""
    d = abs(a - b) % math.pi
    return min(d, math.pi - d)


def matches(grasp, true_grasp) -> bool:
    """Whether `grasp` (a graspfind_cpp.Grasp) is a correct grasp along `true_grasp`'s axis."""
    u, v = grasp.center
    off_px = math.hypot(u - true_grasp.u, v - true_grasp.v)
    return (
        off_px <= CENTER_TOLERANCE * true_grasp.width_px
        and (
            getattr(true_grasp, "any_angle", False)  # a cylinder: every diameter is a true axis
            or angle_difference_mod_pi(grasp.angle, true_grasp.angle) <= ANGLE_TOLERANCE_RAD
        )
        and abs(grasp.width_px - true_grasp.width_px) <= WIDTH_TOLERANCE * true_grasp.width_px
    )


@dataclass(frozen=True)
class ObjectResult:
    name: str
    correct: int  # how many of the grasps are correct for this object
    grasps: int  # how many were given


def correct_per_object(grasps, truth) -> list[ObjectResult]:
    """For each object of `truth` (from graspfind.sim.true_grasps), how many grasps are correct."""
    return [
        ObjectResult(obj.name, sum(any(matches(g, t) for t in obj.grasps) for g in grasps), len(grasps))
        for obj in truth
    ]


def world_pose(grasp, camera_pose_world: np.ndarray) -> np.ndarray:
    """The grasp's pose in the world, from its camera-frame pose and the camera's world pose."""
    from .sim import grasp_pose_to_world

    if grasp.pose is None:
        raise ValueError("grasp: has no pose; call find_grasp with a camera")
    return grasp_pose_to_world(camera_pose_world, np.asarray(grasp.pose))
