"""Batch detection's scaling: find_grasp_batch in frames per second on 1 and 2 threads, and the
ratio (issue 16's target: at least 1.8x on two cores).

    python bench/batch_speed.py [--seeds 6] [--repeats 7] [--calls 20] [--threads 1 2]

Every named view (graspfind.sim.VIEWS) at each seed is rendered once (5 views x 6 seeds = 30
frames of 640 x 480, with RGB and the camera). The batch's results on every thread count are
first checked equal to find_grasp's, frame by frame. Then each thread count is timed two ways,
`repeats` times each, interleaved so that the machine's drift hits all of them alike, and the
median is reported:
- one call: the whole batch once (30 ms or so). The extra threads start, and the idle second
  core wakes, inside the timed run;
- `calls` calls back to back: the throughput of a long run (a folder of frames), where the
  second core stays busy.
The load average is printed beside it: other processes on the cores lower the ratio. So is the
process's CPU time a frame and the cores it got (CPU time over wall time): the same CPU time a
frame on 2 threads as on 1 means the threads add no work of their own (no contention on locks or
the allocator), and the wall-clock ratio then follows the cores the machine gave.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np


def main(argv=None) -> int:
    import graspfind_cpp as gf

    from graspfind.sim import VIEWS, Scene

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--calls", type=int, default=20, help="calls back to back in a long run")
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)

    depths, rgbs, cameras = [], [], []
    for seed in range(args.seeds):
        with Scene(seed=seed) as scene:
            for q in VIEWS:
                frame = scene.render(q)
                depths.append(frame.depth)
                rgbs.append(frame.rgb)
                cameras.append(frame.intrinsics.to_camera())
    n = len(depths)

    def batch(threads):
        return gf.find_grasp_batch(depths, rgbs, camera=cameras, threads=threads)

    want = [gf.grasps_to_array(gf.find_grasp(d, c, camera=k)) for d, c, k in zip(depths, rgbs, cameras)]
    for threads in args.threads:
        got = [gf.grasps_to_array(r) for r in batch(threads)]
        for i, (g, w) in enumerate(zip(got, want)):
            np.testing.assert_array_equal(g, w, err_msg=f"threads={threads}, frame {i}")
    grasps = sum(len(w) for w in want)

    runs = {"one call": 1, f"{args.calls} calls": args.calls}
    seconds = {(r, t): [] for r in runs for t in args.threads}
    cpu_seconds = {(r, t): [] for r in runs for t in args.threads}
    for _ in range(args.repeats):
        for run, calls in runs.items():
            for threads in args.threads:
                start, cpu_start = time.perf_counter(), time.process_time()
                for _ in range(calls):
                    batch(threads)
                seconds[run, threads].append((time.perf_counter() - start) / calls)
                cpu_seconds[run, threads].append((time.process_time() - cpu_start) / calls)

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg())
    size = f"{depths[0].shape[1]} x {depths[0].shape[0]}"
    print(f"{n} frames ({len(VIEWS)} views x {args.seeds} seeds, {size}), {grasps} grasps;")
    print("the batch's results equal find_grasp's on every thread count")
    print(f"machine: {platform.processor() or platform.machine()}, {cores} cores usable, load average {load}")
    print(
        f"{'run':>9} {'threads':>7} {'median s':>9} {'frames/s':>9} {'best frames/s':>13} "
        f"{'CPU ms/frame':>12} {'cores got':>9}"
    )
    for run in runs:
        rate = {}
        for threads in args.threads:
            median = statistics.median(seconds[run, threads])
            rate[threads] = n / median
            cpu = statistics.median(cpu_seconds[run, threads])
            print(
                f"{run:>9} {threads:>7} {median:>9.4f} {rate[threads]:>9.1f} {n / min(seconds[run, threads]):>13.1f} "
                f"{1000 * cpu / n:>12.2f} {cpu / median:>9.2f}"
            )
        base = args.threads[0]
        for threads in args.threads[1:]:
            print(f"{run:>9} ratio {threads} threads / {base}: {rate[threads] / rate[base]:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
