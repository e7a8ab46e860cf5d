"""Overlay pictures like the report's figures, drawn by the core's io library (graspfind_cli
--overlay draws the same): red jaws through the contacts over a white halo, so they show on
objects of any colour, a green centre and each grasp's rank; and a PNG writer (zlib), so the
pure-Python side needs no imaging library."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import graspfind_cpp as gf
import numpy as np


def depth_picture(depth: np.ndarray) -> np.ndarray:
    """A grey picture of a depth image (near bright, no reading black), for overlays without RGB."""
    return gf.depth_picture(depth)


def draw_grasps(image: np.ndarray, grasps, numbered: bool = True) -> np.ndarray:
    """A copy of `image` ((H, W, 3) or (H, W) uint8) with each grasp's (or candidate's) jaws
    through its contacts, perpendicular to the closing direction, a thin line between them, its
    centre, and with `numbered` its rank (1 for the first)."""
    return gf.draw_grasps(image, list(grasps), numbered)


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
    and the n_best grasps; cropped to the part of the frame with candidates. Below them, the
    frame's explanation (find_grasp_explained's summary): the readings, the estimated noise and
    the thresholds it gave, the search's rejections by test, and on an empty result the stage
    that emptied it."""
    config = config or gf.Config()
    _, explanation = gf.find_grasp_explained(depth, rgb, camera=camera, config=config, n_best=n_best)
    magnitude = gf.depth_gradient(depth).magnitude
    grey = (np.clip(magnitude / config.edge_threshold, 0, 1) * 255).astype(np.uint8)
    candidates = gf.find_candidates(depth, rgb, camera=camera, config=config)
    scores = gf.score_candidates(candidates, camera=camera, config=config)
    ranked = gf.select_best(candidates, scores, camera=camera, config=config, n_best=20)
    best = gf.select_best(candidates, scores, camera=camera, config=config, n_best=n_best)
    base = rgb if rgb is not None else depth_picture(depth)
    panels = [
        np.repeat(grey[:, :, None], 3, axis=2),
        draw_grasps(base, candidates, numbered=False),  # some 200: numbers would hide them
        draw_grasps(base, ranked),
    ]
    panels.append(draw_grasps(base, best))
    if candidates:
        us = np.array([c.center[0] for c in candidates])
        vs = np.array([c.center[1] for c in candidates])
        margin = 60
        u0, u1 = max(int(us.min()) - margin, 0), min(int(us.max()) + margin, depth.shape[1])
        v0, v1 = max(int(vs.min()) - margin, 0), min(int(vs.max()) + margin, depth.shape[0])
        panels = [p[v0:v1, u0:u1] for p in panels]
    tiled = _tile(panels)
    text = gf.text_panel(explanation.summary().splitlines(), max(tiled.shape[1], 320))
    out = np.full((tiled.shape[0] + 4 + text.shape[0], max(tiled.shape[1], text.shape[1]), 3), 255, np.uint8)
    out[: tiled.shape[0], : tiled.shape[1]] = tiled
    out[tiled.shape[0] + 4 :, : text.shape[1]] = text
    return out
