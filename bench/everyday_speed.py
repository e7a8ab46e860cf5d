"""Everyday scenes' speed (issue 13's targets): find_grasp against one OpenCV Sobel pass over the
same frame, at every wrist view and fixed camera, for piles and single-object kinds; and each
fixed camera against the top-down wrist view (qhigh) of the same objects.

    python bench/everyday_speed.py [--kinds pile,upright,mugs_toys] [--seeds 3] [--repeats 31]

Targets: a pile frame within 12 Sobel passes, qhigh within 6; a fixed camera 60-70 degrees off
vertical no slower than 2x the top-down frame of the same objects. Every scene is rendered at
every view (graspfind.sim.VIEWS and FIXED_VIEWS); each frame is timed on one thread, the median
of `repeats` calls after a warm-up, interleaved with the Sobel pass so that the machine's drift
hits both alike. Prints a row per frame, then the medians and the worst of the ratios.
"""

from __future__ import annotations

import argparse
import os
import statistics


def main(argv=None) -> int:
    import cv2
    import graspfind_cpp as gf

    from graspfind.bench import median_seconds
    from graspfind.sim import FIXED_VIEWS, VIEWS, EverydayScene

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kinds", default="pile,upright,mugs_toys")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=31)
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    views = list(VIEWS) + list(FIXED_VIEWS)

    print(f"load average before: {os.getloadavg()[0]:.1f}")
    print(f"{'kind':<10} {'seed':>4} {'view':<8} {'candidates':>10} {'ms':>7} {'/ Sobel':>8} {'/ qhigh':>8}")
    to_sobel = {}  # (kind, view) -> ratios
    to_top_down = {view: [] for view in FIXED_VIEWS}
    for kind in args.kinds.split(","):
        for seed in range(args.seeds):
            with EverydayScene(kind, seed=seed) as scene:
                frames = {view: scene.render(view) for view in views}
            seconds = {}
            for view, frame in frames.items():
                camera = frame.intrinsics.to_camera()
                candidates = len(gf.find_candidates(frame.depth, None, camera=camera))
                sobel = median_seconds(args.repeats, cv2.Sobel, frame.depth, cv2.CV_32F, 1, 0, ksize=3)
                seconds[view] = median_seconds(args.repeats, gf.find_grasp, frame.depth, None, camera=camera)
                to_sobel.setdefault((kind, view), []).append(seconds[view] / sobel)
                vs_top = seconds[view] / seconds["qhigh"] if "qhigh" in seconds else float("nan")
                if view in FIXED_VIEWS:
                    to_top_down[view].append(vs_top)
                print(
                    f"{kind:<10} {seed:>4} {view:<8} {candidates:>10} {seconds[view] * 1e3:7.3f} "
                    f"{seconds[view] / sobel:8.2f} {vs_top:8.2f}"
                )
    print()
    print("find_grasp / Sobel, median (worst) over the seeds:")
    kinds = args.kinds.split(",")
    print(f"{'view':<8} " + " ".join(f"{k:>16}" for k in kinds))
    for view in views:
        cells = [to_sobel[(k, view)] for k in kinds]
        print(f"{view:<8} " + " ".join(f"{statistics.median(c):8.2f} ({max(c):5.2f})" for c in cells))
    print()
    print("fixed camera / the same objects' qhigh frame, median (worst) over kinds and seeds:")
    for view, ratios in to_top_down.items():
        print(f"{view:<8} {statistics.median(ratios):6.2f} ({max(ratios):5.2f})")
    print(f"load average after: {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
