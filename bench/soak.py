"""Soak (issue 17): many find_grasp calls from Python on varying frames leave the resident memory
flat. Target: growth under 5 MB after warm-up.

    nice python bench/soak.py --calls 100000      # the long form (about 3 minutes a 100,000)
    python bench/soak.py --calls 4000 --json      # what tests/python/test_soak.py runs

A pool of frames is made once: five sizes from 60 x 80 to 720 x 1280, clean or with noise and
holes, float32, float64 or uint16 with depth_scale, with or without RGB and a camera, and
invalid calls that must raise ValueError (rgb of another shape, depth_scale on float depth,
uint16 without it, millimetres passed as metres, empty depth, a frame over max_pixels, n_best 0,
int8 depth). The calls draw from the pool at random (seeded). Every pool entry is called twice
first (the warm-up: the thread's Workspace grows to the largest frame, the allocator settles),
then the resident memory (VmRSS) is read every 1% of the calls; the growth is the last reading
less the first, and the worst reading less the first.
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time

import numpy as np

SIZES = [(60, 80), (120, 160), (240, 320), (480, 640), (720, 1280)]


def rss_bytes():
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmRSS:"))


def table_frame(rows, cols, rng):
    """A table at 0.9 m with two boxes, and an RGB image whose boxes are orange."""
    depth = np.full((rows, cols), 0.9, np.float32)
    rgb = np.full((rows, cols, 3), 150, np.uint8)
    for _ in range(2):
        h, w = rng.integers(rows // 8, rows // 3), rng.integers(cols // 8, cols // 3)
        r0, c0 = rng.integers(0, rows - h), rng.integers(0, cols - w)
        depth[r0 : r0 + h, c0 : c0 + w] -= rng.uniform(0.03, 0.08)
        rgb[r0 : r0 + h, c0 : c0 + w] = (230, 120, 20)
    return depth, rgb


def pool(seed=0):
    """[(name, kwargs for find_grasp, raises ValueError)]: the frames the soak draws from."""
    import graspfind_cpp as gf

    rng = np.random.default_rng(seed)
    calls = []
    for rows, cols in SIZES:
        camera = gf.Camera(fx=cols * 0.9, fy=cols * 0.9, cx=(cols - 1) / 2, cy=(rows - 1) / 2)
        depth, rgb = table_frame(rows, cols, rng)
        noisy = (depth + rng.normal(0.0, 0.002, depth.shape)).astype(np.float32)
        holes = noisy.copy()
        holes[rng.random(depth.shape) < 0.05] = np.nan
        holes[rows // 3 : rows // 2, cols // 4 : cols // 3] = 0.0
        units = np.rint(np.nan_to_num(holes) * 1000).astype(np.uint16)
        name = f"{rows}x{cols}"
        calls += [
            (f"{name} clean", {"depth": depth, "rgb": None}, False),
            (f"{name} clean rgb camera", {"depth": depth, "rgb": rgb, "camera": camera}, False),
            (f"{name} noisy", {"depth": noisy, "rgb": None, "camera": camera}, False),
            (f"{name} holes rgb", {"depth": holes, "rgb": rgb}, False),
            (f"{name} float64 fortran", {"depth": np.asfortranarray(holes, np.float64), "rgb": None}, False),
            (f"{name} uint16 mm", {"depth": units, "rgb": None, "camera": camera, "depth_scale": 0.001}, False),
            (f"{name} rgb of another shape", {"depth": depth, "rgb": rgb[:-1]}, True),
            (f"{name} depth_scale on float", {"depth": depth, "rgb": None, "depth_scale": 0.001}, True),
            (f"{name} uint16 without depth_scale", {"depth": units, "rgb": None}, True),
            (f"{name} millimetres as metres", {"depth": depth * 1000, "rgb": None}, True),
            (
                f"{name} over max_pixels",
                {"depth": depth, "rgb": None, "config": gf.Config(max_pixels=rows * cols - 1)},
                True,
            ),
            (f"{name} n_best 0", {"depth": depth, "rgb": None, "n_best": 0}, True),
            (f"{name} int8", {"depth": depth.astype(np.int8), "rgb": None}, True),
        ]
    calls.append(("empty", {"depth": np.zeros((0, 4), np.float32), "rgb": None}, True))
    return calls


def call(gf, name, kwargs, raises):
    """One find_grasp call, checked: a valid frame gives a list, an invalid one a ValueError."""
    try:
        grasps = gf.find_grasp(**kwargs)
    except ValueError:
        if raises:
            return
        raise
    if raises:
        raise AssertionError(f"{name}: find_grasp did not raise ValueError")
    assert isinstance(grasps, list), name


def soak(calls, seed=0, samples=100):
    """{calls, seconds, warmup_calls, rss_start, rss_end, rss_worst, growth, worst_growth} in bytes."""
    import graspfind_cpp as gf

    frames = pool(seed)
    for entry in frames + frames:  # the warm-up
        call(gf, *entry)
    gc.collect()
    rng = np.random.default_rng(seed + 1)
    order = rng.integers(0, len(frames), calls)
    every = max(1, calls // samples)
    start_rss = worst = rss_bytes()
    start = time.perf_counter()
    for k, index in enumerate(order):
        call(gf, *frames[index])
        if (k + 1) % every == 0:
            worst = max(worst, rss_bytes())
    seconds = time.perf_counter() - start
    gc.collect()
    end_rss = rss_bytes()
    worst = max(worst, end_rss)
    return {
        "calls": calls,
        "seconds": seconds,
        "warmup_calls": 2 * len(frames),
        "rss_start": start_rss,
        "rss_end": end_rss,
        "rss_worst": worst,
        "growth": end_rss - start_rss,
        "worst_growth": worst - start_rss,
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="one JSON line instead of the text")
    args = parser.parse_args(argv)
    r = soak(args.calls, args.seed)
    if args.json:
        print(json.dumps(r))
        return 0
    mb = 1e6
    print(
        f"{r['calls']} calls in {r['seconds']:.1f} s ({r['seconds'] / r['calls'] * 1e3:.2f} ms a call) after "
        f"{r['warmup_calls']} warm-up calls\nVmRSS {r['rss_start'] / mb:.1f} MB -> {r['rss_end'] / mb:.1f} MB: "
        f"growth {r['growth'] / mb:+.2f} MB, worst {r['worst_growth'] / mb:+.2f} MB (target: under 5 MB)"
    )
    return 0 if r["growth"] < 5 * mb else 1


if __name__ == "__main__":
    sys.exit(main())
