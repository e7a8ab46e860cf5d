"""Everyday objects and the scenes that hold them: cylinders, capsules, cans, bottles, bowls,
pybullet_data's mug, duck, teddy and random meshes, piles, objects touching flush, and a bin.

Every object is a body of `Part`s (primitives, or meshes from pybullet_data) in a frame whose
origin is the centre of its bounding box, so one description builds it in any pybullet client:
the scene's, the settling world's and a trial's (`object_shapes`). A scene is built in three
seeded, bounded steps: choose the objects, place them (apart on the table, touching, or dropped
onto a heap), then let them settle under gravity on a physics client of its own for at most
SETTLE_MAX_STEPS steps; the settled poses are copied into the Scene, which is never stepped. A
scene whose objects cannot all be placed, or that do not come to rest on the table (or in the
bin), raises ValueError naming them.

Ground truth: each SceneObject has its true pose (pose_world, the bounding-box frame), size
(size_m, the box in that frame), shape and parts; the render's segmentation buffer holds its
body_id on every pixel it covers (`object_masks`).

    with everyday_scene("pile", seed=0) as scene:
        frame = scene.render("fixed60")
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

from .client import DirectClient
from .frame import SceneObject
from .meshes import OPEN_MUG_COLLISION, UNIT_SPHERE, mesh_path
from .placement import sample_placements
from .scene import BLOCK_MASS_KG, TABLE_SIZE_M, TABLE_TOP_Z_M, Scene, block_shapes

GRIPPER_OPENING_M = 0.10  # what the objects are sized to fit, with room for the fingers' margins

SETTLE_TIME_STEP_S = 1.0 / 240.0
SETTLE_MAX_STEPS = 1440  # 6 s of simulated time: a scene never takes longer than this to settle
SETTLE_SPEED_M_S = 0.002  # at rest: every body slower than this (and than SETTLE_SPIN_RAD_S) ...
SETTLE_SPIN_RAD_S = 0.02
SETTLE_QUIET_STEPS = 24  # ... for this many steps in a row
OBJECT_FRICTION = 0.6
ROLLING_FRICTION = 0.005  # rolling and spinning friction of the objects, wherever they are simulated

PALETTE = {
    "orange": (1.0, 0.5, 0.0),
    "red": (0.9, 0.05, 0.05),
    "yellow": (1.0, 0.9, 0.0),
    "blue": (0.1, 0.3, 0.9),
    "green": (0.1, 0.7, 0.2),
    "purple": (0.5, 0.1, 0.7),
}


@dataclass(frozen=True)
class Part:
    """One shape of a body, in the body's frame.

    geom "box": dims (sx, sy, sz); "cylinder" and "capsule": (radius, length) with the axis along
    the part's z (a capsule's length is its cylinder's, without the caps); "sphere": (radius,);
    "mesh": dims is the scale (sx, sy, sz) of `mesh`, a file under pybullet_data or one built by
    `meshes` (`meshes.mesh_path`), drawn with `mesh` and collided with `collision_mesh` (pybullet
    takes each of its objects' convex hull).
    """

    geom: str
    dims: tuple
    position: tuple = (0.0, 0.0, 0.0)
    orientation: tuple = (0.0, 0.0, 0.0, 1.0)  # quaternion (x, y, z, w), pybullet's order
    mesh: str | None = None
    collision_mesh: str | None = None


MAX_PARTS = 16  # pybullet's limit for one shape array (more crash the client)
_GEOMS = {"box": p.GEOM_BOX, "cylinder": p.GEOM_CYLINDER, "capsule": p.GEOM_CAPSULE, "sphere": p.GEOM_SPHERE}


def _shape_arrays(parts, collision):
    """The per-part lists createCollisionShapeArray and createVisualShapeArray both take."""
    arrays = dict(shapeTypes=[], halfExtents=[], radii=[], lengths=[], fileNames=[], meshScales=[])
    for part in parts:
        if part.geom != "mesh" and part.geom not in _GEOMS:
            raise ValueError(f"parts: unknown geom {part.geom!r}; give one of {sorted([*_GEOMS, 'mesh'])}")
        mesh = part.collision_mesh if collision and part.collision_mesh else part.mesh
        arrays["shapeTypes"].append(p.GEOM_MESH if part.geom == "mesh" else _GEOMS[part.geom])
        arrays["halfExtents"].append([d / 2 for d in part.dims] if part.geom == "box" else [0, 0, 0])
        round_part = part.geom in ("cylinder", "capsule", "sphere")
        arrays["radii"].append(part.dims[0] if round_part else 0.0)
        arrays["lengths"].append(part.dims[1] if round_part and len(part.dims) > 1 else 0.0)
        arrays["fileNames"].append(mesh_path(mesh) if part.geom == "mesh" else "")
        arrays["meshScales"].append(list(part.dims) if part.geom == "mesh" else [1, 1, 1])
    return arrays


def drawn_as(part):
    """The parts a part is drawn as: itself, but a sphere as the finely divided UNIT_SPHERE mesh
    scaled to it, and a capsule as its cylinder and two such spheres at its ends (meshes.py: the
    renderer draws pybullet's own spheres and capsules coarsely, well inside what collides)."""
    if part.geom == "sphere":
        return (Part("mesh", (part.dims[0],) * 3, part.position, part.orientation, UNIT_SPHERE),)
    if part.geom == "capsule":
        radius, length = part.dims
        axis = np.asarray(p.getMatrixFromQuaternion(part.orientation)).reshape(3, 3)[:, 2]
        ends = [tuple(np.asarray(part.position) + side * length / 2 * axis) for side in (-1, 1)]
        return (
            Part("cylinder", (radius, length), part.position, part.orientation),
            *(Part("mesh", (radius,) * 3, end, part.orientation, UNIT_SPHERE) for end in ends),
        )
    return (part,)


def part_shapes(client, parts, rgba):
    """(collision, visual) shape ids of a body made of `parts` (at most MAX_PARTS)."""
    if not 1 <= len(parts) <= MAX_PARTS:
        raise ValueError(f"parts: a body has 1 to {MAX_PARTS} parts, got {len(parts)}")
    collision = p.createCollisionShapeArray(
        **_shape_arrays(parts, True),
        collisionFramePositions=[list(part.position) for part in parts],
        collisionFrameOrientations=[list(part.orientation) for part in parts],
        physicsClientId=client,
    )
    drawn = [piece for part in parts for piece in drawn_as(part)]
    visual = p.createVisualShapeArray(
        **_shape_arrays(drawn, False),
        rgbaColors=[list(rgba)] * len(drawn),
        visualFramePositions=[list(piece.position) for piece in drawn],
        visualFrameOrientations=[list(piece.orientation) for piece in drawn],
        physicsClientId=client,
    )
    return collision, visual


def object_shapes(client, obj, rgba):
    """(collision, visual) shape ids that rebuild a SceneObject in `client`, whatever it is."""
    if obj.parts is None:
        return block_shapes(client, obj.shape, obj.size_m, rgba)
    return part_shapes(client, obj.parts, rgba)


def object_mass_kg(obj):
    """What a SceneObject weighs in a simulation: a block's mass, 0 (static) for a fixture."""
    return 0.0 if obj.fixed else BLOCK_MASS_KG


def quaternion_of(R):
    """(x, y, z, w) of a rotation matrix: the top eigenvector of Bar-Itzhack's symmetric K."""
    (a, b, c), (d, e, f), (g, h, i) = np.asarray(R, dtype=float)
    K = np.array(
        [
            [a - e - i, d + b, g + c, h - f],
            [d + b, e - a - i, h + f, c - g],
            [g + c, h + f, i - a - e, d - b],
            [h - f, c - g, d - b, a + e + i],
        ]
    )
    return np.linalg.eigh(K)[1][:, -1].tolist()


def build_body(client, obj, rgba, friction=OBJECT_FRICTION):
    """A SceneObject rebuilt in `client` at its pose, with the friction it settled with (what a
    trial world needs): its body id."""
    collision, visual = object_shapes(client, obj, rgba)
    body = p.createMultiBody(
        object_mass_kg(obj),
        collision,
        visual,
        basePosition=list(obj.pose_world[:3, 3]),
        baseOrientation=quaternion_of(obj.pose_world[:3, :3]),
        physicsClientId=client,
    )
    p.changeDynamics(
        body,
        -1,
        lateralFriction=friction,
        rollingFriction=ROLLING_FRICTION,
        spinningFriction=ROLLING_FRICTION,
        physicsClientId=client,
    )
    return body


# --- the objects --------------------------------------------------------------------------------


@dataclass(frozen=True)
class ObjectSpec:
    """An object before it is placed: its kind, its parts around the centre of its bounding box
    (size_m, at rest: z up), its colour; round is True when it stands on a disc (a footprint of
    radius size_m[0] / 2), so placement keeps discs apart rather than rectangles."""

    shape: str
    parts: tuple
    size_m: tuple
    color_name: str
    rgb: tuple
    round: bool = False


_TURN_ABOUT_Y = (0.0, float(np.sin(np.pi / 4)), 0.0, float(np.cos(np.pi / 4)))  # lays an axis along x


def _color(rng):
    name = list(PALETTE)[int(rng.integers(0, 3))]  # the report's hues: the colour test finds them too
    return name, PALETTE[name]


def cylinder(rng, radius_m=None, height_m=None, lying=False):
    """Upright: radius 1.5-4 cm, 4-9 cm tall. Lying: radius 1.5-3 cm, 6-10 cm long (longer than wide,
    so it stays on its side)."""
    r = float(rng.uniform(0.015, 0.03 if lying else 0.04)) if radius_m is None else radius_m
    h = float(rng.uniform(0.06, 0.10) if lying else rng.uniform(0.04, 0.09)) if height_m is None else height_m
    if lying:
        return ObjectSpec(
            "lying_cylinder", (Part("cylinder", (r, h), orientation=_TURN_ABOUT_Y),), (h, 2 * r, 2 * r), *_color(rng)
        )
    return ObjectSpec("cylinder", (Part("cylinder", (r, h)),), (2 * r, 2 * r, h), *_color(rng), round=True)


def capsule(rng, lying=False):
    r, length = float(rng.uniform(0.015, 0.03)), float(rng.uniform(0.03, 0.06))
    whole = length + 2 * r
    if lying:
        return ObjectSpec(
            "lying_capsule",
            (Part("capsule", (r, length), orientation=_TURN_ABOUT_Y),),
            (whole, 2 * r, 2 * r),
            *_color(rng),
        )
    return ObjectSpec("capsule", (Part("capsule", (r, length)),), (2 * r, 2 * r, whole), *_color(rng), round=True)


def can(rng):
    """A drink can: a body with a rim 2 mm in from its edge standing 3 mm proud of the lid."""
    r, h = float(rng.uniform(0.028, 0.034)), float(rng.uniform(0.08, 0.12))
    rim = 0.003
    parts = (
        Part("cylinder", (r, h - rim), position=(0, 0, -rim / 2)),
        Part("cylinder", (r - 0.002, rim), position=(0, 0, h / 2 - rim / 2)),
    )
    return ObjectSpec("can", parts, (2 * r, 2 * r, h), *_color(rng), round=True)


def bottle(rng, lying=False):
    """A bottle: body, shoulder, neck and cap, stacked cylinders."""
    r, body = float(rng.uniform(0.025, 0.035)), float(rng.uniform(0.06, 0.10))
    shoulder, neck, cap = 0.02, 0.03, 0.015
    h = body + shoulder + neck + cap
    stack = [(r, body), (0.7 * r, shoulder), (0.4 * r, neck), (0.45 * r, cap)]
    parts, z = [], -h / 2
    for radius, length in stack:
        parts.append((radius, length, z + length / 2))
        z += length
    if lying:
        # Lying, it rests on its body: the narrower parts, on its axis, stay clear of the table.
        made = tuple(Part("cylinder", (rr, ll), position=(zz, 0, 0), orientation=_TURN_ABOUT_Y) for rr, ll, zz in parts)
        return ObjectSpec("lying_bottle", made, (h, 2 * r, 2 * r), *_color(rng))
    return ObjectSpec(
        "bottle",
        tuple(Part("cylinder", (rr, ll), position=(0, 0, zz)) for rr, ll, zz in parts),
        (2 * r, 2 * r, h),
        *_color(rng),
        round=True,
    )


def bowl(rng):
    """A bowl from primitives: a disc of a base and a ring of 14 wall slabs leaning out 30 degrees."""
    r_base, wall_h, wall_t, n = float(rng.uniform(0.025, 0.032)), float(rng.uniform(0.035, 0.045)), 0.008, 14
    lean = np.radians(30.0)
    base_t = 0.006
    top_r = r_base + wall_h * np.sin(lean)
    h = base_t + wall_h * np.cos(lean)
    parts = [Part("cylinder", (r_base + wall_t / 2, base_t), position=(0, 0, -h / 2 + base_t / 2))]
    slab_w = 2 * np.pi * (r_base + top_r) / 2 / n * 1.15  # overlapping slabs leave no gaps
    for k in range(n):
        a = 2 * np.pi * k / n
        mid_r = r_base + wall_h / 2 * np.sin(lean)
        centre = (mid_r * np.cos(a), mid_r * np.sin(a), -h / 2 + base_t + wall_h / 2 * np.cos(lean))
        # Slab frame: x radial, y tangential, z along the wall; tilted outward about the tangent.
        orientation = p.getQuaternionFromEuler([0.0, float(lean), float(a)])
        parts.append(Part("box", (wall_t, slab_w, wall_h), centre, tuple(orientation)))
    d = 2 * (top_r + wall_t)
    return ObjectSpec("bowl", tuple(parts), (d, d, h), *_color(rng), round=True)


def _mesh_extent(mesh, scale):
    """The axis-aligned bounding box (lo, hi) of a mesh at a scale, from a throwaway client."""
    with DirectClient() as world:
        shape = p.createCollisionShape(
            p.GEOM_MESH, fileName=mesh_path(mesh), meshScale=[scale] * 3, physicsClientId=world.client
        )
        body = p.createMultiBody(0.0, shape, physicsClientId=world.client)
        lo, hi = p.getAABB(body, physicsClientId=world.client)
    return np.array(lo), np.array(hi)


def mesh_object(shape, mesh, collision_mesh, largest_m, rng, upright=(0.0, 0.0, 0.0, 1.0)):
    """A pybullet_data mesh scaled so its largest side is largest_m, centred on its bounding box."""
    lo, hi = _mesh_extent(collision_mesh, 1.0)
    scale = largest_m / float(np.max(hi - lo))
    lo, hi = lo * scale, hi * scale
    centre = (lo + hi) / 2
    part = Part("mesh", (scale,) * 3, tuple(-centre), upright, mesh, collision_mesh)
    return ObjectSpec(shape, (part,), tuple(float(s) for s in hi - lo), *_color(rng))


def mug(rng):
    """pybullet_data's objects/mug.obj (a body about 0.7 of its 12.6 cm length, handle included),
    collided as its open cup (meshes.OPEN_MUG_COLLISION), not as mug_col.obj's closed one."""
    return mesh_object("mug", "objects/mug.obj", OPEN_MUG_COLLISION, float(rng.uniform(0.085, 0.10)), rng)


def duck(rng):
    return mesh_object("duck", "duck.obj", "duck_vhacd.obj", float(rng.uniform(0.06, 0.08)), rng)


def teddy(rng):
    return mesh_object("teddy", "teddy2_VHACD_CHs.obj", "teddy2_VHACD_CHs.obj", float(rng.uniform(0.06, 0.08)), rng)


RANDOM_MESHES = 1000  # pybullet_data/random_urdfs/000 ... 999


def random_mesh(rng):
    """One of pybullet_data's random_urdfs blobs, rescaled to fit the gripper (largest side 5-8 cm)."""
    i = int(rng.integers(0, RANDOM_MESHES))
    name = f"random_urdfs/{i:03d}/{i:03d}.obj"
    return mesh_object(f"random_{i:03d}", name, name, float(rng.uniform(0.05, 0.08)), rng)


def box(rng):
    sx, sy, sz = (float(rng.uniform(a, b)) for a, b in ((0.03, 0.07), (0.03, 0.07), (0.03, 0.06)))
    return ObjectSpec("box", (Part("box", (sx, sy, sz)),), (sx, sy, sz), *_color(rng))


MIXED = (
    box,
    cylinder,
    lambda rng: cylinder(rng, lying=True),
    capsule,
    can,
    bottle,
    lambda rng: bottle(rng, lying=True),
    mug,
    duck,
    teddy,
    random_mesh,
    bowl,
)


# --- the scenes ---------------------------------------------------------------------------------

AREA_HALF_EXTENTS_M = (0.13, 0.18)  # where objects stand apart: a little more than the blocks' area
PILE_HALF_EXTENTS_M = (0.05, 0.07)  # where a pile is dropped
PILE_REST_HALF_EXTENTS_M = (0.25, 0.33)  # where its objects must come to rest: inside the qhigh view
PLACEMENT_ATTEMPTS = 8  # a scene draws its placement this many times before it reports failure
BIN_INNER_M = (0.24, 0.32, 0.08)  # the bin's inside (x, y, height), walls BIN_WALL_M thick
BIN_WALL_M = 0.01


def _specs_for(kind, rng):
    """The objects of one scene of `kind` (see SCENE_KINDS) and how they are placed."""
    if kind == "upright":  # a capsule stands on no flat end: upright, only cylinders
        return [cylinder(rng) for _ in range(3)], "apart"
    if kind == "lying":
        return [rng.choice([cylinder, capsule, bottle])(rng, lying=True) for _ in range(3)], "apart"
    if kind == "bottles_cans":
        return [can(rng), bottle(rng), bottle(rng, lying=True)], "apart"
    if kind == "mugs_toys":
        return [mug(rng), duck(rng), teddy(rng)], "apart"
    if kind == "meshes":
        return [random_mesh(rng) for _ in range(3)], "apart"
    if kind == "bowls":
        return [bowl(rng), bowl(rng)], "apart"
    if kind == "pile":
        return [MIXED[int(i)](rng) for i in rng.integers(0, len(MIXED), int(rng.integers(6, 13)))], "pile"
    if kind == "flush":
        return [rng.choice([box, cylinder, can])(rng) for _ in range(3)], "flush"
    if kind == "bin":
        return [MIXED[int(i)](rng) for i in rng.integers(0, len(MIXED), int(rng.integers(4, 8)))], "bin"
    raise ValueError(f"kind: unknown scene kind {kind!r}; give one of {list(SCENE_KINDS)}")


SCENE_KINDS = ("upright", "lying", "bottles_cans", "mugs_toys", "meshes", "bowls", "pile", "flush", "bin")
EVERYDAY_KINDS = SCENE_KINDS  # the name graspfind.trials knows them by, beside its own SCENE_KINDS


def _rest_poses_apart(rng, specs, half_extents, min_gap_m):
    """[(position, quaternion)] resting on the table, footprints min_gap_m apart."""
    shapes = ["cylinder" if s.round else "box" for s in specs]
    placements = sample_placements(rng, [s.size_m[:2] for s in specs], half_extents, min_gap_m, shapes=shapes)
    return [
        ((x, y, TABLE_TOP_Z_M + s.size_m[2] / 2 + 0.001), p.getQuaternionFromEuler([0, 0, yaw]))
        for s, (x, y, yaw) in zip(specs, placements)
    ]


def _rest_poses_flush(rng, specs):
    """In a row along a random direction, each touching the next (their bounding boxes flush)."""
    yaw = float(rng.uniform(0, np.pi))
    along = np.array([np.cos(yaw), np.sin(yaw)])
    total = sum(s.size_m[0] for s in specs)
    offset = -total / 2
    poses = []
    for s in specs:
        centre = along * (offset + s.size_m[0] / 2)
        offset += s.size_m[0]
        poses.append(
            (
                (float(centre[0]), float(centre[1]), TABLE_TOP_Z_M + s.size_m[2] / 2 + 0.001),
                p.getQuaternionFromEuler([0, 0, yaw]),
            )
        )
    return poses


def _drop_poses(rng, specs, half_extents):
    """Above the area, one over the other, each turned at random: they fall onto a heap."""
    poses, z = [], TABLE_TOP_Z_M
    for s in specs:
        z += max(s.size_m) / 2 + 0.01
        x, y = rng.uniform(-half_extents[0], half_extents[0]), rng.uniform(-half_extents[1], half_extents[1])
        q = p.getQuaternionFromEuler(list(rng.uniform(-np.pi, np.pi, 3)))
        poses.append(((float(x), float(y), float(z)), q))
        z += max(s.size_m) / 2
    return poses


def bin_parts():
    """A bin's floor and four walls around BIN_INNER_M, its frame at the floor's top centre."""
    (ix, iy, h), t = BIN_INNER_M, BIN_WALL_M
    return (
        Part("box", (ix + 2 * t, iy + 2 * t, t), (0, 0, -t / 2)),
        Part("box", (t, iy + 2 * t, h), ((ix + t) / 2, 0, h / 2)),
        Part("box", (t, iy + 2 * t, h), (-(ix + t) / 2, 0, h / 2)),
        Part("box", (ix, t, h), (0, (iy + t) / 2, h / 2)),
        Part("box", (ix, t, h), (0, -(iy + t) / 2, h / 2)),
    )


BIN_RGB = (0.35, 0.45, 0.55)


class _SettlingWorld(DirectClient):
    """The table (and a bin), objects at their start poses, gravity: step until all rest."""

    def __init__(self, specs, poses, with_bin):
        super().__init__()
        c = self.client
        p.setPhysicsEngineParameter(
            fixedTimeStep=SETTLE_TIME_STEP_S, deterministicOverlappingPairs=1, physicsClientId=c
        )
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        half = [s / 2 for s in TABLE_SIZE_M]
        table = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=c)
        p.createMultiBody(0, table, basePosition=[0, 0, TABLE_TOP_Z_M - half[2]], physicsClientId=c)
        if with_bin:
            collision, _ = part_shapes(c, bin_parts(), (*BIN_RGB, 1))
            p.createMultiBody(0, collision, basePosition=[0, 0, TABLE_TOP_Z_M + BIN_WALL_M], physicsClientId=c)
        self.bodies = []
        for spec, (position, orientation) in zip(specs, poses):
            collision, _ = part_shapes(c, spec.parts, (*spec.rgb, 1))
            body = p.createMultiBody(
                BLOCK_MASS_KG, collision, basePosition=position, baseOrientation=orientation, physicsClientId=c
            )
            # Rolling friction (and, here only, damping) brings round things to rest: an ideal
            # cylinder on an ideal table, once nudged, rolls for ever.
            p.changeDynamics(
                body,
                -1,
                lateralFriction=OBJECT_FRICTION,
                rollingFriction=ROLLING_FRICTION,
                spinningFriction=ROLLING_FRICTION,
                linearDamping=0.5,
                angularDamping=0.5,
                physicsClientId=c,
            )
            self.bodies.append(body)

    def settle(self, limits):
        """Steps until every body rests for SETTLE_QUIET_STEPS steps, at most SETTLE_MAX_STEPS, or
        until one leaves the area +-limits (x, y) or drops below the table (it will not come back);
        returns the poses and whether they all came to rest."""
        c, quiet = self.client, 0
        for _ in range(SETTLE_MAX_STEPS):
            p.stepSimulation(physicsClientId=c)
            moving = False
            for body in self.bodies:
                linear, angular = p.getBaseVelocity(body, physicsClientId=c)
                moving |= np.linalg.norm(linear) > SETTLE_SPEED_M_S or np.linalg.norm(angular) > SETTLE_SPIN_RAD_S
            quiet = 0 if moving else quiet + 1
            if quiet >= SETTLE_QUIET_STEPS or self._outside(limits):
                break
        poses = [p.getBasePositionAndOrientation(b, physicsClientId=c) for b in self.bodies]
        return poses, quiet >= SETTLE_QUIET_STEPS

    def _outside(self, limits):
        return bool(
            _outside(limits, [p.getBasePositionAndOrientation(b, physicsClientId=self.client) for b in self.bodies])
        )


def _outside(limits, poses):
    """The indices of the poses outside +-limits (x, y) or below the table top."""
    return [i for i, (xyz, _) in enumerate(poses) if np.any(np.abs(xyz[:2]) > limits) or xyz[2] < TABLE_TOP_Z_M - 0.005]


def _yaw(R):
    return float(np.arctan2(R[1, 0], R[0, 0]))


class EverydayScene(Scene):
    """A Scene (the UR5, its wrist camera, the table) holding everyday objects of one kind.

    kind: one of SCENE_KINDS; seed fixes everything. render() as Scene's, FIXED_VIEWS included.
    """

    def __init__(self, kind, seed=0, width=640, height=480, fov_deg=60.0, near_m=0.01, far_m=5.0, shadows=False):
        if kind not in SCENE_KINDS:
            raise ValueError(f"kind: unknown scene kind {kind!r}; give one of {list(SCENE_KINDS)}")
        self.kind = kind
        self.width, self.height, self.fov_deg = int(width), int(height), float(fov_deg)
        self.near_m, self.far_m, self.shadows = float(near_m), float(far_m), bool(shadows)
        rng = np.random.default_rng([seed, SCENE_KINDS.index(kind)])
        specs, placement = _specs_for(kind, rng)
        for attempt in range(PLACEMENT_ATTEMPTS):  # the same generator draws again: still seeded
            try:
                poses = settled_poses(rng, specs, placement)
                break
            except ValueError:
                if attempt == PLACEMENT_ATTEMPTS - 1:
                    raise
        DirectClient.__init__(self)
        try:
            self._build_robot_and_table()
            if placement == "bin":
                self._add_bin()
            self.objects = [self._add_object(i, s, pose) for i, (s, pose) in enumerate(zip(specs, poses))]
            self.set_joint_positions("qhigh")
        except Exception:
            self.close()
            raise

    def _add_bin(self):
        c = self.client
        parts = bin_parts()
        collision, visual = part_shapes(c, parts, (*BIN_RGB, 1))
        position = (0.0, 0.0, TABLE_TOP_Z_M + BIN_WALL_M)
        body = p.createMultiBody(0, collision, visual, basePosition=position, physicsClientId=c)
        pose = np.eye(4)
        pose[:3, 3] = position
        (ix, iy, h), t = BIN_INNER_M, BIN_WALL_M
        self.fixtures.append(
            SceneObject(
                body_id=body,
                name="bin",
                color_name="grey-blue",
                size_m=(ix + 2 * t, iy + 2 * t, h + t),
                position_m=position,
                yaw_rad=0.0,
                pose_world=pose,
                shape="bin",
                parts=parts,
                fixed=True,
            )
        )

    def _add_object(self, index, spec, pose):
        c = self.client
        position, orientation = pose
        collision, visual = part_shapes(c, spec.parts, (*spec.rgb, 1))
        body = p.createMultiBody(
            BLOCK_MASS_KG, collision, visual, basePosition=position, baseOrientation=orientation, physicsClientId=c
        )
        T = np.eye(4)
        T[:3, :3] = np.reshape(p.getMatrixFromQuaternion(orientation), (3, 3))
        T[:3, 3] = position
        return SceneObject(
            body_id=body,
            name=f"{spec.shape}_{index}",
            color_name=spec.color_name,
            size_m=tuple(float(s) for s in spec.size_m),
            position_m=tuple(float(x) for x in position),
            yaw_rad=_yaw(T),
            pose_world=T,
            shape=spec.shape,
            radius_m=spec.size_m[0] / 2 if spec.round else None,
            parts=spec.parts,
        )


def settled_poses(rng, specs, placement, area_half_extents_m=None):
    """Where `specs` come to rest when placed by `placement` ("apart", "flush", "pile", "bin"):
    [(position, quaternion)]. Raises ValueError when they cannot all be placed or do not all come
    to rest on the table inside the area (or inside the bin), or inside area_half_extents_m (x, y)
    when it is given."""
    if placement == "apart":
        start = _rest_poses_apart(rng, specs, AREA_HALF_EXTENTS_M, 0.02)
        limits = np.array(AREA_HALF_EXTENTS_M) + 0.02
    elif placement == "flush":
        start = _rest_poses_flush(rng, specs)
        limits = np.array(AREA_HALF_EXTENTS_M) + 0.05
    else:
        start = _drop_poses(rng, specs, PILE_HALF_EXTENTS_M)
        limits = np.array(BIN_INNER_M[:2]) / 2 if placement == "bin" else np.array(PILE_REST_HALF_EXTENTS_M)
    if area_half_extents_m is not None:
        limits = np.asarray(area_half_extents_m, dtype=float)
    with _SettlingWorld(specs, start, placement == "bin") as world:
        poses, at_rest = world.settle(limits)
    outside = [f"{specs[i].shape} {i}" for i in _outside(limits, poses)]
    if outside or not at_rest:
        where = f"+-{limits[0]:.2f} x +-{limits[1]:.2f} m"
        why = (
            f"{', '.join(outside)} came to rest outside {where}"
            if outside
            else f"still moving after {SETTLE_MAX_STEPS} steps"
        )
        raise ValueError(f"specs: could not place all {len(specs)} objects ({placement}): {why}")
    return poses


def everyday_scene(kind, seed=0, **kwargs):
    """EverydayScene(kind, seed, ...): use as a context manager."""
    return EverydayScene(kind, seed, **kwargs)


def object_masks(frame):
    """{body_id: (H, W) bool} of every object in the frame, from the render's segmentation buffer."""
    return {obj.body_id: frame.segmentation == obj.body_id for obj in frame.objects}
