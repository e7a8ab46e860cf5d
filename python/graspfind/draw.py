"""Overlay pictures like the report's figures, in numpy alone: the jaws as red lines, the
centre as a green dot, and a PNG writer (zlib), so the pure-Python side needs no imaging library."""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

import numpy as np

RED = (255, 0, 0)
GREEN = (0, 200, 0)
JAW_LENGTH = 0.4  # of the grasp's width


def _line(img: np.ndarray, a, b, color, thickness: int = 1) -> None:
    n = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) + 1
    us = np.rint(np.linspace(a[0], b[0], n)).astype(int)
    vs = np.rint(np.linspace(a[1], b[1], n)).astype(int)
    r = thickness // 2
    for du in range(-r, r + 1):
        for dv in range(-r, r + 1):
            u, v = us + du, vs + dv
            keep = (u >= 0) & (v >= 0) & (u < img.shape[1]) & (v < img.shape[0])
            img[v[keep], u[keep]] = color


def _dot(img: np.ndarray, center, radius: int, color) -> None:
    vv, uu = np.ogrid[: img.shape[0], : img.shape[1]]
    img[(uu - center[0]) ** 2 + (vv - center[1]) ** 2 <= radius**2] = color


def depth_picture(depth: np.ndarray) -> np.ndarray:
    """A grey picture of a depth image (near bright), for overlays without RGB."""
    d = np.asarray(depth, dtype=np.float64)
    valid = np.isfinite(d) & (d > 0)
    out = np.zeros(d.shape + (3,), np.uint8)
    if valid.any():
        lo, hi = np.percentile(d[valid], [1, 99])
        grey = np.clip((hi - d) / max(hi - lo, 1e-9), 0, 1) * 200 + 30
        out[valid] = grey[valid, None].astype(np.uint8)
    return out


def draw_grasps(image: np.ndarray, grasps) -> np.ndarray:
    """A copy of `image` (H, W, 3 uint8) with each grasp's jaws (red) through its contacts,
    perpendicular to the closing direction, a thin line between them and its centre (green)."""
    img = np.array(image, dtype=np.uint8, copy=True)
    for g in grasps:
        close = np.array([math.sin(g.angle), -math.cos(g.angle)])  # pixels, v down
        jaw = np.array([close[1], -close[0]]) * JAW_LENGTH * g.width_px / 2
        for p in (np.asarray(g.p1, float), np.asarray(g.p2, float)):
            _line(img, p - jaw, p + jaw, RED, thickness=2)
        _line(img, g.p1, g.p2, RED, thickness=1)
        _dot(img, g.center, 3, GREEN)
    return img


def write_png(path, image: np.ndarray) -> Path:
    """Write (H, W, 3) uint8 RGB, or (H, W) uint8 or uint16 grey (16-bit: depth in mm), as a PNG."""
    image = np.asarray(image)
    if not (
        (image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8)
        or (image.ndim == 2 and image.dtype in (np.uint8, np.uint16))
    ):
        raise ValueError(f"image: expected (H, W, 3) uint8 or (H, W) uint8/uint16, got {image.shape} {image.dtype}")
    colour_type = 2 if image.ndim == 3 else 0
    bits = 16 if image.dtype == np.uint16 else 8
    rows = image.astype(">u2" if bits == 16 else np.uint8).reshape(image.shape[0], -1).view(np.uint8)
    raw = b"".join(b"\x00" + row.tobytes() for row in rows)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", image.shape[1], image.shape[0], bits, colour_type, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
    path = Path(path)
    path.write_bytes(png)
    return path


def _tile(panels, cols: int = 2) -> np.ndarray:
    h, w, _ = panels[0].shape
    rows = (len(panels) + cols - 1) // cols
    out = np.full((rows * h + (rows - 1) * 4, cols * w + (cols - 1) * 4, 3), 255, np.uint8)
    for i, panel in enumerate(panels):
        r, c = divmod(i, cols)
        out[r * (h + 4) : r * (h + 4) + h, c * (w + 4) : c * (w + 4) + w] = panel
    return out


def stages_picture(depth: np.ndarray, rgb: np.ndarray, camera=None, config=None, n_best: int = 6) -> np.ndarray:
    """The four stages side by side, as the report showed them while debugging: the gradient
    magnitude (white at the edge threshold and above), every candidate of the search, the
    candidates that survive suppression ranked by score (up to 20, the report's "score list"),
    and the n_best grasps; cropped to the part of the frame with candidates."""
    import graspfind_cpp as gf

    config = config or gf.Config()
    magnitude = gf.depth_gradient(depth).magnitude
    grey = (np.clip(magnitude / config.edge_threshold, 0, 1) * 255).astype(np.uint8)
    candidates = gf.find_candidates(depth, rgb, camera=camera, config=config)
    scores = gf.score_candidates(candidates, camera=camera, config=config)
    ranked = gf.select_best(candidates, scores, camera=camera, config=config, n_best=20)
    best = gf.select_best(candidates, scores, camera=camera, config=config, n_best=n_best)
    base = rgb if rgb is not None else depth_picture(depth)
    panels = [np.repeat(grey[:, :, None], 3, axis=2), draw_grasps(base, candidates), draw_grasps(base, ranked)]
    panels.append(draw_grasps(base, best))
    if candidates:
        us = np.array([c.center[0] for c in candidates])
        vs = np.array([c.center[1] for c in candidates])
        margin = 60
        u0, u1 = max(int(us.min()) - margin, 0), min(int(us.max()) + margin, depth.shape[1])
        v0, v1 = max(int(vs.min()) - margin, 0), min(int(vs.max()) + margin, depth.shape[0])
        panels = [p[v0:v1, u0:u1] for p in panels]
    return _tile(panels)
