"""Writes the project's UR5 URDF from the DH parameters in ur5_model.

Each link's frame is its DH frame: joint i rotates about its own z axis, and the next joint's
origin is the fixed part of the DH transform, Tz(d) Tx(a) Rx(alpha) = xyz (a, 0, d), rpy (alpha,
0, 0). Shapes are simple cylinders and boxes for rendering only; the arm is never simulated
dynamically, but the masses are the published ones so a user can step it.
"""

import numpy as np

from . import ur5_model as m

ARM_GREY = "0.7 0.7 0.72 1"
JOINT_BLUE = "0.2 0.35 0.6 1"
GRIPPER_BLACK = "0.15 0.15 0.15 1"
PAD_GREY = "0.35 0.35 0.35 1"

LINK_NAMES = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)


def _origin(xyz=(0, 0, 0), rpy=(0, 0, 0)):
    xyz_text = " ".join(f"{v:.9g}" for v in xyz)
    rpy_text = " ".join(f"{v:.9g}" for v in rpy)
    return f'<origin xyz="{xyz_text}" rpy="{rpy_text}"/>'


def _cylinder(radius_m, length_m, xyz, rpy, rgba):
    return (
        f'<visual>{_origin(xyz, rpy)}<geometry><cylinder radius="{radius_m}" '
        f'length="{length_m:.9g}"/></geometry><material name="c{rgba}"><color '
        f'rgba="{rgba}"/></material></visual>'
    )


def _box(size_m, xyz, rgba):
    size = " ".join(f"{v:.9g}" for v in size_m)
    return (
        f'<visual>{_origin(xyz)}<geometry><box size="{size}"/></geometry>'
        f'<material name="c{rgba}"><color rgba="{rgba}"/></material></visual>'
    )


def _inertial(mass_kg, radius_m=0.05):
    # A solid sphere's inertia is plausible enough for links that are never dynamics-tested.
    i = 0.4 * mass_kg * radius_m**2
    return (
        f'<inertial>{_origin()}<mass value="{mass_kg}"/><inertia ixx="{i:.9g}" '
        f'ixy="0" ixz="0" iyy="{i:.9g}" iyz="0" izz="{i:.9g}"/></inertial>'
    )


def _link(name, mass_kg, visuals=()):
    return f'<link name="{name}">{_inertial(mass_kg)}{"".join(visuals)}</link>'


def _joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=(0, 0, 1), limits=None):
    limit = ""
    if limits is not None:
        lo, hi, effort, velocity = limits
        limit = f'<limit lower="{lo}" upper="{hi}" effort="{effort}" velocity="{velocity}"/>'
    axis_xml = f'<axis xyz="{" ".join(str(a) for a in axis)}"/>' if kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f"{_origin(xyz, rpy)}{axis_xml}{limit}</joint>"
    )


def _arm_link_visuals(i, d_m, a_m):
    """A joint housing along the link's z axis, then the link along its d (z) and a (x) offsets."""
    radius = (0.06, 0.06, 0.05, 0.045, 0.045, 0.0375)[i]
    visuals = [_cylinder(radius, 0.12 if i < 3 else 0.09, (0, 0, 0), (0, 0, 0), JOINT_BLUE)]
    if d_m:
        visuals.append(_cylinder(radius * 0.8, abs(d_m), (0, 0, d_m / 2), (0, 0, 0), ARM_GREY))
    if a_m:
        visuals.append(_cylinder(radius * 0.8, abs(a_m), (a_m / 2, 0, 0), (0, np.pi / 2, 0), ARM_GREY))
    return visuals


def _gripper_and_camera():
    pz = m.PALM_SIZE_M[2]
    half_open = m.MAX_OPENING_M / 2
    pad_thickness, stem_thickness = 0.004, 0.008
    parts = [
        _link("gripper_base", 0.5, [_box(m.PALM_SIZE_M, (0, 0, pz / 2), GRIPPER_BLACK)]),
        _joint("flange_gripper", "fixed", "flange", "gripper_base"),
    ]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        # The finger frame sits on its pad face (joint value = half the opening): a stem, and
        # at its tip a PAD_SIZE_M square pad facing the other finger.
        stem = _box(
            (m.PAD_SIZE_M, stem_thickness, m.FINGER_LENGTH_M),
            (0, sign * (pad_thickness + stem_thickness / 2), m.FINGER_LENGTH_M / 2),
            GRIPPER_BLACK,
        )
        pad = _box(
            (m.PAD_SIZE_M, pad_thickness, m.PAD_SIZE_M),
            (0, sign * pad_thickness / 2, m.FINGER_LENGTH_M - m.PAD_SIZE_M / 2),
            PAD_GREY,
        )
        parts.append(_link(f"{side}_finger", 0.05, [stem, pad]))
        parts.append(
            _joint(
                f"{side}_finger_joint",
                "prismatic",
                "gripper_base",
                f"{side}_finger",
                xyz=(0, 0, pz),
                axis=(0, sign, 0),
                limits=(0.0, half_open, 40, 0.1),
            )
        )
    # The camera body lies entirely behind its optical centre (z < 0 in camera axes), held by
    # an L-shaped bracket from the palm's side, clear of the space between the jaws.
    body = _box((0.025, 0.09, 0.02), (0, 0, -0.015), GRIPPER_BLACK)
    palm_z = -m.CAMERA_OFFSET_IN_FLANGE_M[2] + pz / 2  # palm centre height in camera axes
    reach = -m.CAMERA_OFFSET_IN_FLANGE_M[0] - m.PALM_SIZE_M[0] / 2  # camera to palm side
    upright = _box((0.01, 0.02, -0.025 - palm_z), (0, 0, (palm_z - 0.025) / 2), GRIPPER_BLACK)
    arm = _box((reach, 0.02, 0.01), (reach / 2, 0, palm_z), GRIPPER_BLACK)
    parts.append(_link("camera_link", 0.07, [body, upright, arm]))
    parts.append(_joint("camera_joint", "fixed", "flange", "camera_link", xyz=m.CAMERA_OFFSET_IN_FLANGE_M))
    return parts


def ur5_urdf():
    """The URDF text: base_link, six revolute joints, flange, gripper, camera_link."""
    parts = [
        '<?xml version="1.0"?>',
        '<robot name="graspfind_ur5">',
        _link("base_link", m.BASE_MASS_KG, [_cylinder(0.075, 0.04, (0, 0, 0.02), (0, 0, 0), ARM_GREY)]),
    ]
    parent = "base_link"
    prev_d, prev_a, prev_alpha = 0.0, 0.0, 0.0
    for i, (name, link, (d, a, alpha)) in enumerate(zip(m.JOINT_NAMES, LINK_NAMES, m.DH_PARAMETERS)):
        parts.append(_link(link, m.LINK_MASSES_KG[i], _arm_link_visuals(i, d, a)))
        parts.append(
            _joint(
                name,
                "revolute",
                parent,
                link,
                xyz=(prev_a, 0, prev_d),
                rpy=(prev_alpha, 0, 0),
                limits=(-2 * np.pi, 2 * np.pi, 150 if i < 3 else 28, 3.15),
            )
        )
        parent, prev_d, prev_a, prev_alpha = link, d, a, alpha
    parts.append(_link("flange", 0.0))
    parts.append(
        _joint(
            "wrist_3_flange",
            "fixed",
            parent,
            "flange",
            xyz=(prev_a, 0, prev_d),
            rpy=(prev_alpha, 0, 0),
        )
    )
    parts += _gripper_and_camera()
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_ur5_urdf(path):
    with open(path, "w", encoding="utf-8") as f:
        f.write(ur5_urdf())
    return path
