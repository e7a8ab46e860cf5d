"""Seeded random placement of boxes on the table, a minimum gap apart.

Each box's footprint is a rectangle rotated by its yaw; a placement is accepted when every
footprint lies inside the area and every pair of footprints is at least min_gap_m apart
(exact convex-polygon distance, so cubes may sit close but never touch or overlap).
"""

import numpy as np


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


def sample_placements(rng, sizes_xy, area_half_extents_m, min_gap_m, max_attempts=1000):
    """[(x, y, yaw)] for each size, uniform in the area, yaw uniform in [0, pi/2).

    Boxes are placed one after another; a box that cannot be placed restarts the whole set, so
    the result depends only on the generator's state.
    """
    hx, hy = area_half_extents_m
    for _ in range(max_attempts):
        placed, polygons = [], []
        for size in sizes_xy:
            x, y, yaw = rng.uniform(-hx, hx), rng.uniform(-hy, hy), rng.uniform(0, np.pi / 2)
            poly = footprint((x, y), size, yaw)
            inside = np.all(np.abs(poly) <= (hx, hy))
            if not inside or any(polygon_distance(poly, q) < min_gap_m for q in polygons):
                break
            placed.append((x, y, yaw))
            polygons.append(poly)
        else:
            return placed
    raise ValueError(
        f"sizes: could not place {len(sizes_xy)} boxes {min_gap_m} m apart inside "
        f"+-{hx} x +-{hy} m in {max_attempts} attempts"
    )
