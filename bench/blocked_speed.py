"""A frame on which no grasp fits (select_fitting's worst case): find_grasp against one Sobel pass.

    python bench/blocked_speed.py [--repeats 21] [--n-best 6 50]

A grid of 3 cm boxes, 4 cm tall, 6 mm apart on a table 0.6 m below a 640x480 camera: every pair of
contacts has a neighbour closer than a 12 mm finger, so every candidate fails clearance and the
selection tests until its bound (eight set aside per place asked for). Prints the candidates,
how many grasps fit, and find_grasp's median time and ratio to a Sobel pass over the same frame.
"""

from __future__ import annotations

import argparse

import numpy as np

FX = 415.692  # the sim's 640x480 camera (60 degrees vertical field of view)
TABLE_M, TOP_M, SIDE_M, GAP_M = 0.6, 0.56, 0.03, 0.006


def blocked_frame():
    depth = np.full((480, 640), TABLE_M, np.float32)
    pitch_px, side_px = (SIDE_M + GAP_M) * FX / TOP_M, int(SIDE_M * FX / TOP_M)
    for i in range(-6, 7):
        for j in range(-5, 6):
            u0, v0 = int(320 + i * pitch_px), int(240 + j * pitch_px)
            depth[max(0, v0) : max(0, v0 + side_px), max(0, u0) : max(0, u0 + side_px)] = TOP_M
    return depth


def main(argv=None) -> int:
    import cv2
    import graspfind_cpp as gf

    from graspfind.bench import median_seconds

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=21)
    parser.add_argument("--n-best", type=int, nargs="+", default=[6, 50])
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    depth = blocked_frame()
    camera = gf.Camera(fx=FX, fy=FX, cx=319.5, cy=239.5)
    candidates = len(gf.find_candidates(depth, None, camera=camera))
    for n_best in args.n_best:
        grasps = gf.find_grasp(depth, None, camera=camera, n_best=n_best)
        sobel = median_seconds(args.repeats, cv2.Sobel, depth, cv2.CV_32F, 1, 0, ksize=3)
        seconds = median_seconds(args.repeats, gf.find_grasp, depth, None, camera=camera, n_best=n_best)
        fitting = sum(g.clearance_passed for g in grasps)
        print(
            f"n_best {n_best:3d}: {candidates} candidates, {len(grasps)} grasps, {fitting} fit; "
            f"find_grasp {seconds * 1e3:.2f} ms, {seconds / sobel:.1f} Sobel passes"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
