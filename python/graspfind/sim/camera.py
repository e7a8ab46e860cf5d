"""Pinhole camera maths in OpenCV axes (x right, y down, z forward), pure numpy.

Pixel (row v, column u) has its centre at the integer coordinates (u, v). Poses are 4x4 with
p_world = T_world_cam @ [p_cam, 1]. Grasp angles follow graspfind's convention: the jaws close
along the pixel direction (sin(angle), -cos(angle)) in (u right, v down), angle in [0, pi).
"""

from dataclasses import dataclass

import numpy as np

from .ur5_model import MAX_OPENING_M


@dataclass(frozen=True)
class Intrinsics:
    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    @classmethod
    def from_vertical_fov(cls, width, height, fov_deg):
        """pybullet's symmetric frustum: the fov is vertical and square pixels (fx = fy)."""
        fy = height / (2.0 * np.tan(np.radians(fov_deg) / 2.0))
        return cls(fx=fy, fy=fy, cx=(width - 1) / 2.0, cy=(height - 1) / 2.0, width=width, height=height)

    def matrix(self):
        """K, the 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_camera(self):
        """The same camera as graspfind_cpp.Camera (imported here so sim works without it)."""
        import graspfind_cpp

        return graspfind_cpp.Camera(fx=self.fx, fy=self.fy, cx=self.cx, cy=self.cy)


def _camera_matrix(K):
    return K.matrix() if isinstance(K, Intrinsics) else np.asarray(K, dtype=float)


def _check_pose(name, T):
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4x4 pose, got shape {T.shape}")
    return T


def world_to_camera(T_world_cam, p_world):
    """Points (..., 3) from world to camera coordinates."""
    T_cam_world = np.linalg.inv(_check_pose("T_world_cam", T_world_cam))
    p_world = np.asarray(p_world, dtype=float)
    return p_world @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]


def project(K, T_world_cam, p_world):
    """Pixel coordinates (u, v) of world points (3,) or (N, 3); K is Intrinsics or 3x3."""
    K = _camera_matrix(K)
    p_cam = world_to_camera(T_world_cam, p_world)
    z = p_cam[..., 2]
    if np.any(z <= 0):
        raise ValueError("p_world: a point lies behind the camera")
    u = K[0, 0] * p_cam[..., 0] / z + K[0, 2]
    v = K[1, 1] * p_cam[..., 1] / z + K[1, 2]
    return u, v


def backproject(intrinsics, u, v, depth):
    """Camera-frame points (..., 3) at pixels (u, v) with z-depth `depth` in metres."""
    u, v, depth = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (u, v, depth)))
    x = (u - intrinsics.cx) / intrinsics.fx * depth
    y = (v - intrinsics.cy) / intrinsics.fy * depth
    return np.stack([x, y, depth], axis=-1)


def grasp_pose_to_world(T_world_cam, pose_cam):
    """A camera-frame grasp pose (4x4) as a world pose: what a motion planner needs."""
    return _check_pose("T_world_cam", T_world_cam) @ _check_pose("pose_cam", pose_cam)


def pixel_angle(p1_uv, p2_uv):
    """The grasp angle in [0, pi) for jaws closing from pixel p1 towards p2."""
    du, dv = p2_uv[0] - p1_uv[0], p2_uv[1] - p1_uv[1]
    return float(np.arctan2(du, -dv) % np.pi)  # (du, dv) ~ (sin a, -cos a)


@dataclass(frozen=True)
class TrueGrasp:
    """One true grasp in the image: jaws on two opposite side faces of a block's top.

    On a cylinder the jaws close across a diameter, and any diameter will do: any_angle is True
    and angle is one of them, so a grasp matches on its centre and width alone.
    """

    u: float
    v: float
    angle: float  # rad, in [0, pi)
    width_px: float  # block size along the closing axis, projected
    width_m: float
    fits_gripper: bool  # width_m <= the gripper's maximum opening
    p1: tuple  # (u, v) of the two top-face edge midpoints the jaws close on
    p2: tuple
    any_angle: bool = False  # a cylinder: every closing direction through the centre is true


@dataclass(frozen=True)
class ObjectGrasps:
    body_id: int
    name: str
    center: tuple  # (u, v) of the top face's centre
    grasps: tuple  # one TrueGrasp per top-face axis


def true_grasps(objects, intrinsics, T_world_cam, max_opening_m=MAX_OPENING_M):
    """For each object, its top-face centre in pixels and a true grasp along each top-face axis.

    width_px is the pixel distance between the projected midpoints of the two top-face edges the
    jaws close on, so it includes perspective and tilt. A cylinder's two grasps are across two
    perpendicular diameters, with any_angle set.
    """
    result = []
    for obj in objects:
        center_world = obj.top_center_world()
        u, v = project(intrinsics, T_world_cam, center_world)
        grasps = []
        for axis, width_m in zip(obj.top_axes_world(), obj.size_m[:2]):
            edges = np.array([center_world - axis * width_m / 2, center_world + axis * width_m / 2])
            eu, ev = project(intrinsics, T_world_cam, edges)
            p1, p2 = (float(eu[0]), float(ev[0])), (float(eu[1]), float(ev[1]))
            grasps.append(
                TrueGrasp(
                    u=float(u),
                    v=float(v),
                    angle=pixel_angle(p1, p2),
                    width_px=float(np.hypot(p2[0] - p1[0], p2[1] - p1[1])),
                    width_m=float(width_m),
                    fits_gripper=bool(width_m <= max_opening_m),
                    p1=p1,
                    p2=p2,
                    any_angle=obj.shape == "cylinder",
                )
            )
        result.append(
            ObjectGrasps(
                body_id=obj.body_id,
                name=obj.name,
                center=(float(u), float(v)),
                grasps=tuple(grasps),
            )
        )
    return result
