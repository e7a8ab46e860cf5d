"""Seeded random placement of boxes and upright cylinders on the table, a minimum gap apart.

A box's footprint is a rectangle rotated by its yaw, a cylinder's is a disc of its radius. A
placement is accepted when every footprint lies inside the area and every pair of footprints is
at least min_gap_m apart (exact distances between convex polygons and discs, so objects may sit
close but never touch or overlap).
"""

from typing import NamedTuple

import numpy as np


class Disc(NamedTuple):
    """An upright cylinder's footprint: its centre (x, y) and radius, metres."""

    center: np.ndarray
    radius: float


def footprint(center_xy, size_xy, yaw_rad):
    """(4, 2) corners of a rectangle of size (sx, sy) rotated by yaw about its centre."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[c, -s], [s, c]])
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * np.asarray(size_xy) / 2
    return np.asarray(center_xy) + half @ R.T


def _point_segment_distance(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return np.linalg.norm(p - (a + t * (b - a)))


def _separated(P, Q):
    """Separating-axis test on the edge normals of two convex polygons."""
    for poly in (P, Q):
        edges = np.roll(poly, -1, axis=0) - poly
        for n in np.stack([-edges[:, 1], edges[:, 0]], axis=1):
            if (P @ n).max() < (Q @ n).min() or (Q @ n).max() < (P @ n).min():
                return True
    return False


def polygon_distance(P, Q):
    """Distance between two convex polygons (0 when they touch or overlap)."""
    if not _separated(P, Q):
        return 0.0
    pairs = [(p, Q) for p in P] + [(q, P) for q in Q]
    return min(
        _point_segment_distance(p, poly[i], poly[(i + 1) % len(poly)]) for p, poly in pairs for i in range(len(poly))
    )


def _point_polygon_distance(point, P):
    """Distance from a point to a convex polygon with counter-clockwise corners (0 inside)."""
    edges = np.roll(P, -1, axis=0) - P
    to_point = point - P
    if np.all(edges[:, 0] * to_point[:, 1] - edges[:, 1] * to_point[:, 0] >= 0):
        return 0.0
    return min(_point_segment_distance(point, P[i], P[(i + 1) % len(P)]) for i in range(len(P)))


def footprint_distance(a, b):
    """Distance between two footprints, each a (N, 2) convex polygon (counter-clockwise) or a Disc.

    A disc is the set of points within its radius of its centre, so its distance to anything is
    the centre's distance less the radius (never below 0).
    """
    if isinstance(a, Disc) and isinstance(b, Disc):
        return max(0.0, float(np.linalg.norm(a.center - b.center)) - a.radius - b.radius)
    if isinstance(b, Disc):
        a, b = b, a
    if isinstance(a, Disc):
        return max(0.0, _point_polygon_distance(a.center, b) - a.radius)
    return polygon_distance(a, b)


def _shape_footprint(shape, center_xy, size_xy, yaw_rad):
    if shape == "cylinder":
        return Disc(np.asarray(center_xy, dtype=float), size_xy[0] / 2)
    return footprint(center_xy, size_xy, yaw_rad)


def _inside(fp, half_extents):
    if isinstance(fp, Disc):
        return bool(np.all(np.abs(fp.center) + fp.radius <= half_extents))
    return bool(np.all(np.abs(fp) <= half_extents))


def sample_placements(rng, sizes_xy, area_half_extents_m, min_gap_m, max_attempts=1000, shapes=None):
    """[(x, y, yaw)] for each size, uniform in the area, yaw uniform in [0, pi/2).

    shapes: "box" or "cylinder" per size (all boxes when None); a cylinder's size is (d, d), its
    diameter. Objects are placed one after another; one that cannot be placed restarts the whole
    set, so the result depends only on the generator's state. A cylinder draws a yaw too, so a set
    of boxes draws the same numbers whatever shapes it is given.
    """
    hx, hy = area_half_extents_m
    shapes = ["box"] * len(sizes_xy) if shapes is None else list(shapes)
    if len(shapes) != len(sizes_xy):
        raise ValueError(f"shapes: expected one shape per size ({len(sizes_xy)}), got {len(shapes)}")
    for _ in range(max_attempts):
        placed, footprints = [], []
        for size, shape in zip(sizes_xy, shapes):
            x, y, yaw = rng.uniform(-hx, hx), rng.uniform(-hy, hy), rng.uniform(0, np.pi / 2)
            fp = _shape_footprint(shape, (x, y), size, yaw)
            if not _inside(fp, (hx, hy)) or any(footprint_distance(fp, q) < min_gap_m for q in footprints):
                break
            placed.append((x, y, yaw))
            footprints.append(fp)
        else:
            return placed
    raise ValueError(
        f"sizes: could not place {len(sizes_xy)} objects {min_gap_m} m apart inside "
        f"+-{hx} x +-{hy} m in {max_attempts} attempts"
    )
