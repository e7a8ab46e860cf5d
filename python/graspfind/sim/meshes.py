"""The mesh files the everyday objects are drawn and collided with: pybullet_data's, and those
built here where what pybullet_data or pybullet gives is not the shape the physics has.

- **The mug's collision.** pybullet collides a mesh file as the convex hulls of its objects (`o`
  lines), each padded by its collision margin (1 mm). `objects/mug_col.obj` is the mug's body as
  one hull, so its top is closed: a ray from above hits it 92 mm over the floor of the cup the
  camera sees, and a grasp across the mug's wall, one pad inside the cup, met a lid that is not
  there ("approach blocked"). OPEN_MUG_COLLISION's hulls follow the visual mesh instead.
- **Spheres and capsules as drawn.** TinyRenderer draws pybullet's GEOM_SPHERE and GEOM_CAPSULE
  coarsely: seen from the side, a lying capsule's collision shape covers a quarter more pixels
  than its render, and from above an upright one's cap is drawn 8 mm below where it collides.
  UNIT_SPHERE, a finely divided sphere of radius 1 (0.1% of the radius inside it between its
  vertices), is what `objects` draws them with, scaled (a capsule: its cylinder and two spheres).

    mesh_path("objects/mug.obj")        # under pybullet_data
    mesh_path(OPEN_MUG_COLLISION)       # built on first use, in a cache folder of this user's
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile

import numpy as np
import pybullet_data

DATA = pybullet_data.getDataPath()
OPEN_MUG_COLLISION = "graspfind/mug_open_col.obj"
UNIT_SPHERE = "graspfind/unit_sphere.obj"


def read_obj_vertices(path):
    """{object name: (n, 3) vertices} of a Wavefront OBJ file, in file order."""
    objects, name, vertices = {}, None, []
    with open(path) as f:
        for line in f:
            if line.startswith("o "):
                name = line.split()[1]
                objects[name] = []
            elif line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
                objects.setdefault(name, []).append(len(vertices) - 1)
    points = np.array(vertices)
    return {name: points[i] for name, i in objects.items()}


def open_mug_pieces(sectors=24):
    """Convex pieces of pybullet_data's mug whose union is its visual mesh (`objects/mug.obj`) with
    the cup open: a piece of the wall for each of the mesh's own 15-degree sectors (the vertices of
    the wall's profile at both sector ends: between them the mesh's faces are planes, so the hull
    is the sector, exactly), the base (every vertex of the body at or below the cup's floor), and
    `mug_col.obj`'s five hulls of the handle, which follow the handle's visual vertices."""
    (body,) = read_obj_vertices(mesh_path("objects/mug.obj")).values()
    radius = np.hypot(body[:, 0], body[:, 1])
    angle = np.arctan2(body[:, 1], body[:, 0])
    on_body = radius <= 0.0415  # the body's outer radius is 0.041; the handle lies beyond 0.045
    on_axis = on_body & (radius < 1e-6)
    floor_z = body[on_axis, 2].max()  # the axis holds two vertices: the bottom, and the cup's floor 8.6 mm up
    wall = on_body & (radius > 0.02)  # the wall's profile: inner radius 0.0326, outer 0.041
    # The wall stands on the base: its vertices below the floor are lifted to it (the outer wall
    # is upright there), so upright on a table only the base touches it, one contact, not 25.
    lifted = body.copy()
    lifted[:, 2] = np.maximum(lifted[:, 2], floor_z)
    pieces = []
    for k in range(sectors):
        start = -np.pi + 2 * np.pi * k / sectors
        into = np.angle(np.exp(1j * (angle - start)))  # wrapped to (-pi, pi]
        pieces.append(lifted[wall & (into >= -1e-6) & (into <= 2 * np.pi / sectors + 1e-6)])
    below = on_body & (body[:, 2] <= floor_z + 1e-6)
    pieces.append(np.vstack([body[below], lifted[below]]))
    collision = read_obj_vertices(mesh_path("objects/mug_col.obj"))
    pieces += [points for name, points in collision.items() if name.startswith("handle")]
    return pieces


def hulls_obj_text(pieces):
    """A Wavefront OBJ of one object for each piece's vertices, for collision. The faces are a fan
    over them, only so that the loader reads every vertex: pybullet takes each object's convex hull."""
    lines, first = [], 1
    for i, points in enumerate(pieces):
        lines.append(f"o piece_{i}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points]
        lines += [f"f {first} {first + j} {first + j + 1}" for j in range(1, len(points) - 1)]
        first += len(points)
    return "\n".join(lines) + "\n"


def unit_sphere_obj_text(rings=32, segments=64):
    """A Wavefront OBJ of the sphere of radius 1 about the origin, for drawing: `rings` bands of
    latitude, `segments` of longitude, outward triangles. Between its vertices it lies at most
    1 - cos(pi / segments) inside the sphere (0.12%: 0.04 mm at 3 cm)."""
    lines = ["o unit_sphere", "v 0 0 1"]
    for i in range(1, rings):
        polar = np.pi * i / rings
        for j in range(segments):
            azimuth = 2 * np.pi * j / segments
            x, y, z = np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)
            lines.append(f"v {x:.7f} {y:.7f} {z:.7f}")
    lines.append("v 0 0 -1")
    bottom = 2 + (rings - 1) * segments  # the vertices' numbers: 1 the top, then the rings, then this

    def at(ring, j):  # ring 1 .. rings - 1
        return 2 + (ring - 1) * segments + j % segments

    for j in range(segments):
        lines.append(f"f 1 {at(1, j)} {at(1, j + 1)}")
        for ring in range(1, rings - 1):
            a, b, c, d = at(ring, j), at(ring + 1, j), at(ring + 1, j + 1), at(ring, j + 1)
            lines += [f"f {a} {b} {c}", f"f {a} {c} {d}"]
        lines.append(f"f {at(rings - 1, j)} {bottom} {at(rings - 1, j + 1)}")
    return "\n".join(lines) + "\n"


GENERATED = {OPEN_MUG_COLLISION: lambda: hulls_obj_text(open_mug_pieces()), UNIT_SPHERE: unit_sphere_obj_text}


@functools.cache
def _generated_path(name):
    """The file of a GENERATED mesh, written once per user and content (atomically: processes and
    Ray workers may build it at once), where every client of this process can read it."""
    text = GENERATED[name]()
    folder = os.path.join(tempfile.gettempdir(), f"graspfind-meshes-{os.getuid()}")
    os.makedirs(folder, exist_ok=True)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = os.path.join(folder, f"{digest}-{os.path.basename(name)}")
    if not os.path.exists(path):
        handle, scratch = tempfile.mkstemp(dir=folder, suffix=".obj")
        with os.fdopen(handle, "w") as f:
            f.write(text)
        os.replace(scratch, path)
    return path


def mesh_path(name):
    """The file a Part's mesh name stands for: a GENERATED mesh's, or pybullet_data's."""
    if name in GENERATED:
        return _generated_path(name)
    return os.path.join(DATA, name)
