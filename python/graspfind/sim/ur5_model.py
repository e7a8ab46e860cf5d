"""The UR5 model: published DH parameters, how it is mounted, the gripper and the camera.

Everything geometric lives here once; the URDF generator, the inverse kinematics and the tests
all read it. DH parameters: Universal Robots, "Parameters for calculations of kinematics and
dynamics" (UR5, standard DH: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)).
"""

import numpy as np

JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")

# (d_m, a_m, alpha_rad) per joint, in the published table's signs (a2, a3 negative).
DH_PARAMETERS = (
    (0.089159, 0.0, np.pi / 2),
    (0.0, -0.425, 0.0),
    (0.0, -0.39225, 0.0),
    (0.10915, 0.0, np.pi / 2),
    (0.09465, 0.0, -np.pi / 2),
    (0.0823, 0.0, 0.0),
)

# Published link masses in kg (base, then one per joint).
BASE_MASS_KG = 4.0
LINK_MASSES_KG = (3.7, 8.393, 2.275, 1.219, 1.219, 0.1879)

# Mounted upside down over the table: from a ceiling every view between 0.35 m and 0.9 m above
# the table is reachable, and the arm stays above (behind) the downward-looking camera.
BASE_HEIGHT_M = 1.30  # base flange above the table top
BASE_X_M = -0.30  # base sits behind the block area, whose centre is the world origin

# Parallel-jaw gripper on the flange: a palm, then two fingers with 0.02 x 0.02 m pads.
PALM_SIZE_M = (0.04, 0.14, 0.04)  # (x, y, z); fingers close along the flange's y axis
FINGER_LENGTH_M = 0.06
PAD_SIZE_M = 0.02
MAX_OPENING_M = 0.10  # between the pad faces; each finger travels half of it
FINGER_TIP_Z_M = PALM_SIZE_M[2] + FINGER_LENGTH_M  # from the flange along the tool axis

# The camera sits beside the tool axis and just past the finger tips, looking along the tool
# axis, so neither the fingers nor the palm can ever be in its view.
CAMERA_OFFSET_IN_FLANGE_M = (-0.05, 0.0, FINGER_TIP_Z_M + 0.005)


def dh_transform(theta_rad, d_m, a_m, alpha_rad):
    """Rz(theta) Tz(d) Tx(a) Rx(alpha), the standard DH link transform."""
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    return np.array(
        [
            [ct, -st * ca, st * sa, a_m * ct],
            [st, ct * ca, -ct * sa, a_m * st],
            [0.0, sa, ca, d_m],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_forward_kinematics(q_rad):
    """The flange's pose in the base frame (4x4) for six joint angles."""
    q_rad = np.asarray(q_rad, dtype=float)
    if q_rad.shape != (6,):
        raise ValueError(f"q_rad: expected 6 joint angles, got shape {q_rad.shape}")
    T = np.eye(4)
    for theta, (d, a, alpha) in zip(q_rad, DH_PARAMETERS):
        T = T @ dh_transform(theta, d, a, alpha)
    return T


def base_pose_world():
    """The base frame in the world: at (BASE_X_M, 0, BASE_HEIGHT_M), z pointing down."""
    T = np.diag([1.0, -1.0, -1.0, 1.0])  # rotation by pi about world x
    T[:3, 3] = (BASE_X_M, 0.0, BASE_HEIGHT_M)
    return T


def camera_in_flange():
    """The camera's pose in the flange frame, OpenCV axes: z along the tool axis."""
    T = np.eye(4)
    T[:3, 3] = CAMERA_OFFSET_IN_FLANGE_M
    return T


def flange_pose_world(q_rad):
    return base_pose_world() @ dh_forward_kinematics(q_rad)


def camera_pose_world(q_rad):
    """The camera's pose in the world (OpenCV axes) from the DH model, no pybullet."""
    return flange_pose_world(q_rad) @ camera_in_flange()
