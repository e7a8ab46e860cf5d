"""The simulated gripper world: execute a grasp in pybullet with a parallel-jaw gripper and see if it holds.

The gripper is a free-floating body (a palm and two prismatic fingers) driven through a fixed
constraint (p.createConstraint JOINT_FIXED, moved with p.changeConstraint): the UR5's kinematics
are not what a trial tests, only whether the grasp pose, executed by a realistic gripper, lifts
the object. Its geometry is the UR5 model's (graspfind.sim.ur5_model): 0.10 m maximum opening
between the pad faces and 0.02 x 0.02 m finger pads at the tips of 0.06 m fingers; the fingers are
position-controlled with a force limit (CLOSING_FORCE_N each), so the grip force is bounded.

Sequence of one trial, for a grasp pose in the world (x the closing direction, z the approach,
origin at the contacts' 3-D midpoint on the top face, as graspfind.evaluate.world_pose gives it):

1. open to the trial's opening (the grasp's pre-grasp opening, Grasp.pre_grasp_opening_m, when
   graspfind.trials runs it; the maximum when the grasp has none) and place the gripper PRE_GRASP_M
   above the grasp along its approach axis;
2. move down along the approach axis until the fingertips are INSERTION_DEPTH_M past the grasp's
   origin, or stop where the gripper first touches anything (as deep as fits);
3. close with the bounded force, lift by LIFT_M straight up, hold for HOLD_S.

Success: an object rose by more than SUCCESS_LIFT_FRACTION of the lift and both fingers still
touch it. Every trial rebuilds the world from the scene's objects on its own pybullet client
(p.resetSimulation) with a fixed time step and fixed solver iterations, so a scene and a grasp
always give the same outcome, and trials never disturb the Scene that rendered the frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from . import ur5_model
from .client import DirectClient
from .objects import build_body
from .scene import BLOCK_MASS_KG, TABLE_SIZE_M, TABLE_TOP_Z_M, block_shapes

TIME_STEP_S = 1.0 / 240.0
SOLVER_ITERATIONS = 50
GRAVITY_M_S2 = 9.81

MAX_OPENING_M = ur5_model.MAX_OPENING_M  # between the pad faces
PAD_SIZE_M = ur5_model.PAD_SIZE_M  # pads are PAD_SIZE_M x PAD_SIZE_M (width x height)
PAD_THICKNESS_M = 0.006
FINGER_LENGTH_M = ur5_model.FINGER_LENGTH_M
FINGER_THICKNESS_M = 0.006  # the stem behind the pad, set back so only the pad touches
PALM_SIZE_M = (MAX_OPENING_M + 2 * (PAD_THICKNESS_M + FINGER_THICKNESS_M), PAD_SIZE_M, 0.02)  # (x, y, z)
PALM_MASS_KG = 0.3
FINGER_MASS_KG = 0.05

CLOSING_FORCE_N = 30.0  # force limit of each finger's position controller
FINGER_SPEED_M_S = 0.1
PAD_FRICTION = 1.0  # pybullet multiplies the two bodies' coefficients
BLOCK_FRICTION = 0.6
TABLE_FRICTION = 0.5
CONSTRAINT_FORCE_N = 200.0  # how hard the constraint may push the gripper towards its target

PRE_GRASP_M = 0.10
INSERTION_DEPTH_M = 0.015  # fingertips this far past the grasp's origin (the top face)
APPROACH_SPEED_M_S = 0.1
LIFT_M = 0.15
LIFT_SPEED_M_S = 0.1
SETTLE_S = 0.1
CLOSE_S = 0.6
HOLD_S = 1.0
SUCCESS_LIFT_FRACTION = 0.8
BLOCKED_INSERTION_M = 0.005  # fingertips stopped less than this past the grasp's origin: blocked
TRIAL_REASONS = {
    "held": "success: the object rose and both fingers hold it",
    "approach blocked": "nothing rose, and the fingers stopped on something before reaching the grasp",
    "nothing lifted": "nothing rose (the fingers closed on air or could not hold)",
    "dropped": "an object rose but the fingers lost it by the end of the hold",
    "slipped": "the fingers hold an object that rose less than SUCCESS_LIFT_FRACTION of the lift",
}
CONTACT_DISTANCE_M = 0.0005  # pybullet also reports points a little apart; closer than this is a touch


@dataclass(frozen=True)
class TrialResult:
    """What one trial did. `lifted_body_id` is the scene's body id (SceneObject.body_id) of the
    object that rose most, None when none rose by 5 mm."""

    success: bool
    lifted_body_id: int | None
    lifted_m: float  # how far that object rose, metres
    held: bool  # both fingers touch it at the end
    insertion_m: float  # how far past the grasp's origin the fingertips got, metres
    opening_m: float  # between the pad faces at the end of the hold
    pre_grasp_opening_m: float = MAX_OPENING_M  # between the pad faces before the descent, as measured

    @property
    def reason(self) -> str:
        """Why the trial ended as it did, one of TRIAL_REASONS."""
        if self.success:
            return "held"
        if self.lifted_body_id is None:
            # The pads stopped where the top face is: they landed on something instead of passing it.
            return "approach blocked" if self.insertion_m < BLOCKED_INSERTION_M else "nothing lifted"
        return "slipped" if self.held else "dropped"


def _quaternion(R):
    """(x, y, z, w) of a rotation matrix, pybullet's order: graspfind_cpp's quaternion_xyzw, which
    stays exact at half turns (imported here so the rest of sim works without it)."""
    import graspfind_cpp

    return graspfind_cpp.quaternion_xyzw(np.asarray(R, dtype=float)).tolist()


def _orthonormal(R):
    """The nearest rotation to R (poses from the core are orthonormal to rounding)."""
    U, _, Vt = np.linalg.svd(np.asarray(R, dtype=float))
    R = U @ Vt
    if np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


class TrialWorld(DirectClient):
    """A pybullet client of its own on which grasps are tried against a scene's objects.

    objects: the SceneObjects of a Frame (or Scene.objects); only their shapes, poses and sizes
    are used (boxes and upright cylinders, as the scene built them).
    """

    def __init__(self, objects, table_top_z_m=TABLE_TOP_Z_M, closing_force_n=CLOSING_FORCE_N):
        self.objects = list(objects)
        self.table_top_z_m = float(table_top_z_m)
        self.closing_force_n = float(closing_force_n)
        super().__init__()

    # --- building -------------------------------------------------------------------------

    def _body(self, shape, size_m, mass, position, orientation, friction, rgba):
        """A box of size_m, or an upright cylinder of diameter size_m[0] and height size_m[2]."""
        c = self.client
        collision, visual = block_shapes(c, shape, size_m, rgba)
        body = p.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=collision,
            baseVisualShapeIndex=visual,
            basePosition=position,
            baseOrientation=orientation,
            physicsClientId=c,
        )
        p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=c)
        return body

    def _build(self):
        """The table, the objects at their scene poses, gravity and fixed stepping."""
        c = self.client
        p.resetSimulation(physicsClientId=c)
        p.setPhysicsEngineParameter(
            fixedTimeStep=TIME_STEP_S,
            numSolverIterations=SOLVER_ITERATIONS,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        p.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=c)
        table_z = self.table_top_z_m - TABLE_SIZE_M[2] / 2
        self.table_id = self._body(
            "box", TABLE_SIZE_M, 0.0, [0, 0, table_z], [0, 0, 0, 1], TABLE_FRICTION, [0.5, 0.5, 0.5, 1]
        )
        self.body_ids = {}
        for obj in self.objects:
            if obj.parts is not None:  # an everyday object or fixture (graspfind.sim.objects)
                self.body_ids[build_body(c, obj, [1, 0.5, 0, 1], BLOCK_FRICTION)] = obj
                continue
            body = self._body(
                obj.shape,
                obj.size_m,
                BLOCK_MASS_KG,
                list(obj.pose_world[:3, 3]),
                _quaternion(obj.pose_world[:3, :3]),
                BLOCK_FRICTION,
                [1, 0.5, 0, 1],
            )
            self.body_ids[body] = obj

    def _build_gripper(self, position, orientation):
        """The gripper with its frame at the fingertips' midpoint: x closing, z approach.

        Each finger link's frame slides along its own x (the parent's +x and -x); its pad's inner
        face lies at the link's x = 0, so the joint position is half the opening.
        """
        c = self.client
        palm_half = [s / 2 for s in PALM_SIZE_M]
        palm_z = -(FINGER_LENGTH_M + palm_half[2])
        palm = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=palm_half, collisionFramePosition=[0, 0, palm_z], physicsClientId=c
        )
        pad_half = [PAD_THICKNESS_M / 2, PAD_SIZE_M / 2, PAD_SIZE_M / 2]
        stem_half = [FINGER_THICKNESS_M / 2, PAD_SIZE_M / 2, FINGER_LENGTH_M / 2]
        finger_shapes = dict(
            shapeTypes=[p.GEOM_BOX, p.GEOM_BOX],
            halfExtents=[pad_half, stem_half],
            collisionFramePositions=[
                [pad_half[0], 0, -pad_half[2]],
                [PAD_THICKNESS_M + stem_half[0], 0, -stem_half[2]],
            ],
        )
        finger = p.createCollisionShapeArray(**finger_shapes, physicsClientId=c)
        finger_visual = p.createVisualShapeArray(
            shapeTypes=finger_shapes["shapeTypes"],
            halfExtents=finger_shapes["halfExtents"],
            visualFramePositions=finger_shapes["collisionFramePositions"],
            physicsClientId=c,
        )
        turned = p.getQuaternionFromEuler([0, 0, np.pi])
        self.gripper_id = p.createMultiBody(
            baseMass=PALM_MASS_KG,
            baseCollisionShapeIndex=palm,
            basePosition=position,
            baseOrientation=orientation,
            linkMasses=[FINGER_MASS_KG] * 2,
            linkCollisionShapeIndices=[finger] * 2,
            linkVisualShapeIndices=[finger_visual] * 2,
            linkPositions=[[0, 0, 0]] * 2,
            linkOrientations=[[0, 0, 0, 1], turned],
            linkInertialFramePositions=[[0, 0, 0]] * 2,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * 2,
            linkParentIndices=[0, 0],
            linkJointTypes=[p.JOINT_PRISMATIC] * 2,
            linkJointAxis=[[1, 0, 0]] * 2,
            physicsClientId=c,
        )
        for link in (-1, 0, 1):
            p.changeDynamics(self.gripper_id, link, lateralFriction=PAD_FRICTION, physicsClientId=c)
        for finger_link in (0, 1):
            p.resetJointState(self.gripper_id, finger_link, MAX_OPENING_M / 2, physicsClientId=c)
        self.constraint_id = p.createConstraint(
            self.gripper_id,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            [0, 0, 0],
            childFramePosition=position,
            childFrameOrientation=orientation,
            physicsClientId=c,
        )
        self._set_fingers(MAX_OPENING_M / 2)

    # --- acting ---------------------------------------------------------------------------

    def _set_fingers(self, half_opening_m):
        for finger_link in (0, 1):
            p.setJointMotorControl2(
                self.gripper_id,
                finger_link,
                p.POSITION_CONTROL,
                targetPosition=half_opening_m,
                force=self.closing_force_n,
                maxVelocity=FINGER_SPEED_M_S,
                physicsClientId=self.client,
            )

    def _move_to(self, position, orientation):
        p.changeConstraint(
            self.constraint_id,
            jointChildPivot=list(position),
            jointChildFrameOrientation=orientation,
            maxForce=CONSTRAINT_FORCE_N,
            physicsClientId=self.client,
        )

    def _step(self, seconds):
        for _ in range(int(round(seconds / TIME_STEP_S))):
            p.stepSimulation(physicsClientId=self.client)

    def _touching(self):
        """Whether the gripper touches anything (the table or an object)."""
        contacts = p.getContactPoints(bodyA=self.gripper_id, physicsClientId=self.client)
        return any(contact[8] < CONTACT_DISTANCE_M for contact in contacts)

    def _object_z(self):
        return {
            body: p.getBasePositionAndOrientation(body, physicsClientId=self.client)[0][2] for body in self.body_ids
        }

    def _fingers_touch(self, body):
        return all(
            p.getContactPoints(bodyA=self.gripper_id, bodyB=body, linkIndexA=link, physicsClientId=self.client)
            for link in (0, 1)
        )

    def _opening_m(self):
        return sum(p.getJointState(self.gripper_id, link, physicsClientId=self.client)[0] for link in (0, 1))

    def run(self, grasp_pose_world, insertion_depth_m=INSERTION_DEPTH_M, opening_m=MAX_OPENING_M):
        """Executes the grasp (a 4x4 world pose) from a fresh copy of the scene; see the module doc.

        opening_m: between the pad faces before the descent, in (0, MAX_OPENING_M] (a grasp's
        pre_grasp_opening_m, as a user's gripper opens; the default opens fully).
        """
        T = np.asarray(grasp_pose_world, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"grasp_pose_world: expected a finite 4x4 pose, got shape {T.shape}")
        if not 0.0 < opening_m <= MAX_OPENING_M:
            raise ValueError(f"opening_m: expected a value in (0, {MAX_OPENING_M}] m, got {opening_m}")
        half_opening_m = opening_m / 2
        R = _orthonormal(T[:3, :3])
        approach, origin = R[:, 2], T[:3, 3]
        orientation = _quaternion(R)
        self._build()
        start = origin - approach * PRE_GRASP_M
        self._build_gripper(start.tolist(), orientation)
        self._set_fingers(half_opening_m)
        for finger_link in (0, 1):
            p.resetJointState(self.gripper_id, finger_link, half_opening_m, physicsClientId=self.client)
        self._step(SETTLE_S)
        z0 = self._object_z()
        pre_grasp_opening_m = self._opening_m()

        # Down along the approach axis in small steps; stop at the first touch.
        travel = PRE_GRASP_M + insertion_depth_m
        steps = max(1, int(round(travel / (APPROACH_SPEED_M_S * TIME_STEP_S))))
        reached = 0.0
        for i in range(1, steps + 1):
            target = start + approach * travel * i / steps
            self._move_to(target, orientation)
            p.stepSimulation(physicsClientId=self.client)
            if self._touching():
                break
            reached = travel * i / steps
        self._move_to(start + approach * reached, orientation)
        self._step(0.05)
        insertion_m = reached - PRE_GRASP_M

        self._set_fingers(0.0)
        self._step(CLOSE_S)

        here = start + approach * reached
        steps = max(1, int(round(LIFT_M / (LIFT_SPEED_M_S * TIME_STEP_S))))
        for i in range(1, steps + 1):
            self._move_to(here + np.array([0.0, 0.0, LIFT_M * i / steps]), orientation)
            p.stepSimulation(physicsClientId=self.client)
        self._step(HOLD_S)

        z1 = self._object_z()
        rise = {body: z1[body] - z0[body] for body in z0}
        lifted = max(rise, key=rise.get) if rise else None
        lifted_m = rise[lifted] if lifted is not None else 0.0
        if lifted is not None and lifted_m < 0.005:
            lifted = None
        held = lifted is not None and self._fingers_touch(lifted)
        success = bool(held and lifted_m > SUCCESS_LIFT_FRACTION * LIFT_M)
        return TrialResult(
            success=success,
            lifted_body_id=None if lifted is None else self.body_ids[lifted].body_id,
            lifted_m=float(lifted_m),
            held=bool(held),
            insertion_m=float(insertion_m),
            opening_m=float(self._opening_m()),
            pre_grasp_opening_m=float(pre_grasp_opening_m),
        )


def run_trial(objects, grasp_pose_world, **kwargs) -> TrialResult:
    """One trial on a world of its own: `TrialWorld(objects).run(grasp_pose_world)`."""
    with TrialWorld(objects) as world:
        return world.run(grasp_pose_world, **kwargs)


def block_grasp_pose(obj, axis=0, offset_m=(0.0, 0.0), yaw_offset_rad=0.0):
    """A top-down world grasp pose on a block: closing along its top face's axis `axis` (0: x, 1: y),
    origin at the top face's centre shifted by offset_m (world x, y), turned by yaw_offset_rad.
    On a cylinder every yaw_offset_rad closes across a diameter.
    """
    a = obj.yaw_rad + (0.0 if axis == 0 else np.pi / 2) + yaw_offset_rad
    x = np.array([np.cos(a), np.sin(a), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = obj.top_center_world() + np.array([offset_m[0], offset_m[1], 0.0])
    return T
