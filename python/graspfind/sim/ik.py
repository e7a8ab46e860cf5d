"""Inverse kinematics for the camera pose, by damped Gauss-Newton on the DH model.

Our own solver rather than p.calculateInverseKinematics: it is deterministic, needs no pybullet
world, converges to 1e-10 m instead of pybullet's ~1e-4, and runs at import in milliseconds.
"""

import numpy as np

from .ur5_model import camera_pose_world


def rotation_error(R_target, R):
    """Axis-angle vector (world frame) of the rotation taking R to R_target."""
    R_err = R_target @ R.T
    axis = np.array(
        [R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0], R_err[1, 0] - R_err[0, 1]]
    )  # 2 sin(angle) * unit axis
    sin_twice = np.linalg.norm(axis)
    # atan2 stays exact for tiny angles, where arccos of the trace loses every digit.
    angle = np.arctan2(sin_twice / 2, (np.trace(R_err) - 1) / 2)
    if sin_twice < 1e-12:
        return axis / 2
    return axis * (angle / sin_twice)


def pose_error(T_target, T):
    return np.concatenate([T_target[:3, 3] - T[:3, 3], rotation_error(T_target[:3, :3], T[:3, :3])])


def solve_camera_ik(T_world_camera_target, q_seed_rad, tolerance=1e-10, max_iterations=200, max_step_rad=0.2):
    """Joint angles (6,) putting the camera at the target pose; raises if it does not converge."""
    q = np.array(q_seed_rad, dtype=float)
    step_rad = 1e-7  # forward differences; the error is smooth
    for _ in range(max_iterations):
        err = pose_error(T_world_camera_target, camera_pose_world(q))
        if np.linalg.norm(err) < tolerance:
            return (q + np.pi) % (2 * np.pi) - np.pi
        J = np.empty((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = step_rad
            J[:, j] = pose_error(camera_pose_world(q + dq), camera_pose_world(q)) / step_rad
        step = np.linalg.solve(J.T @ J + 1e-6 * np.eye(6), J.T @ err)
        # Clamped steps keep the solver on the seed's branch instead of jumping across.
        q += step * min(1.0, max_step_rad / np.abs(step).max())
    raise RuntimeError(f"camera IK did not converge: residual {np.linalg.norm(err):.3g}")
