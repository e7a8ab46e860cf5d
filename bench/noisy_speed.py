"""What real sensors cost: find_grasp on noisy frames against the same clean frames, and both
against one OpenCV Sobel pass over the frame (issue 12's speed targets: a noisy frame at most 2x
its clean frame; the clean ratios to Sobel unchanged).

    python bench/noisy_speed.py [--seeds 3] [--repeats 51] [--sensors structured_light active_stereo ...]

Every named view (graspfind.sim.VIEWS) at each seed is rendered once, degraded by each sensor
model at its typical noise (scale 1), and timed on one thread: the median of `repeats` calls
after warm-up, in rounds of one clean call and one call on each noisy frame
(graspfind.bench.interleaved_median_seconds), so that the machine's drift hits all alike; the
Sobel pass back to back. Prints a row per frame and the medians of the ratios.
"""

from __future__ import annotations

import argparse
import statistics
from functools import partial


def main(argv=None) -> int:
    import cv2
    import graspfind_cpp as gf

    from graspfind.bench import interleaved_median_seconds, median_seconds
    from graspfind.sim import VIEWS, Scene
    from graspfind.sim.sensors import SENSOR_NAMES, sensor_model

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=51)
    parser.add_argument("--sensors", nargs="+", default=list(SENSOR_NAMES), choices=list(SENSOR_NAMES))
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)

    print(f"{'frame':<18} {'sensor':<17} {'clean ms':>8} {'noisy ms':>8} {'noisy/clean':>11} {'clean/Sobel':>11}")
    ratios = {name: [] for name in args.sensors}
    sobel_ratios = []
    for seed in range(args.seeds):
        with Scene(seed=seed) as scene:
            frames = {q: scene.render(q) for q in VIEWS}
        for q, frame in frames.items():
            camera = frame.intrinsics.to_camera()
            clean = frame.depth
            noisy = {name: sensor_model(name).apply(frame, seed).depth for name in args.sensors}
            # The Sobel pass on its own, back to back, as every session measured it (a pass
            # between two find_grasp calls reads the frame from a cold cache, and takes twice as long).
            sobel = median_seconds(args.repeats, cv2.Sobel, clean, cv2.CV_32F, 1, 0, ksize=3)
            calls = {"clean": partial(gf.find_grasp, clean, None, camera=camera)}
            for name, depth in noisy.items():
                calls[name] = partial(gf.find_grasp, depth, None, camera=camera)
            seconds = interleaved_median_seconds(args.repeats, calls)
            clean_s = seconds["clean"]
            sobel_ratios.append(clean_s / sobel)
            for name in args.sensors:
                noisy_s = seconds[name]
                ratios[name].append(noisy_s / clean_s)
                print(
                    f"{q + ' seed ' + str(seed):<18} {name:<17} {clean_s * 1e3:8.3f} {noisy_s * 1e3:8.3f} "
                    f"{noisy_s / clean_s:11.2f} {clean_s / sobel:11.2f}"
                )
    print()
    print(f"clean find_grasp / Sobel: median {statistics.median(sobel_ratios):.2f} over {len(sobel_ratios)} frames")
    for name, r in ratios.items():
        print(f"{name:<17} noisy / clean: median {statistics.median(r):.2f}, worst {max(r):.2f} (target 2)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
