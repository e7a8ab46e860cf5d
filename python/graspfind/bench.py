"""The Python benchmark: checks, then times, graspfind on rendered scenes.

    python -m graspfind.bench [--repeats N] [--json FILE] [--quick] [--bench-binary PATH]

For the qhigh frame and a cluttered frame (twelve blocks) it first checks that the spatial hash
gives exactly the brute-force scores on the scene's own candidates, then reports median and
worst of N calls from Python for each stage and the whole find_grasp. The frame is then saved as
.npy and handed to the C++ benchmark (``graspfind_bench``, from --bench-binary, $GRASPFIND_BENCH,
or built with cmake into a temporary directory), which times find_grasp without Python, one
cv::Sobel pass and one copy of the same frame: the Python-call overhead is the ratio of the two
find_grasp times less one. These are figures to read, not tests: nothing fails on speed.
"""

import argparse
import functools
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import graspfind_cpp as gf
import numpy as np

CLUTTERED = {"seed": 0, "n_blocks": 12, "area_half_extents_m": (0.25, 0.35), "min_gap_m": 0.01}
QUICK_SIZE = (160, 120)  # width, height of --quick's frames


def time_call(fn, repeats, warmup=5):
    """Median and worst wall time of `repeats` calls after `warmup` untimed ones, in ms."""
    for _ in range(warmup):
        fn()
    ms = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        ms.append(1000.0 * (time.perf_counter() - start))
    return {"median_ms": statistics.median(ms), "worst_ms": max(ms), "runs": repeats}


def median_seconds(repeats, call, *args, **kwargs):
    """The median wall time of `repeats` calls of call(*args, **kwargs), after one untimed call
    (which fills find_grasp's workspace), in seconds: bench/everyday_speed.py's timer, and
    bench/noisy_speed.py's for the Sobel pass."""
    return time_call(functools.partial(call, *args, **kwargs), repeats, warmup=1)["median_ms"] / 1e3


def interleaved_median_seconds(repeats, calls):
    """The median wall time in seconds of each of `calls` (a dict of name: no-argument callable),
    timed in rounds: each call once a round, in turn, after one untimed round (which fills
    find_grasp's workspace). A machine whose speed drifts from minute to minute then slows every
    call alike, so ratios between them hold where one call's median taken before another's
    did not: bench/noisy_speed.py's timer."""
    for fn in calls.values():
        fn()
    seconds = {name: [] for name in calls}
    for _ in range(repeats):
        for name, fn in calls.items():
            start = time.perf_counter()
            fn()
            seconds[name].append(time.perf_counter() - start)
    return {name: statistics.median(times) for name, times in seconds.items()}


def check_scores(candidates, camera=None, config=None):
    """Raises AssertionError unless the spatial hash's scores equal brute force's exactly."""
    fast = gf.score_candidates(candidates, camera, config)
    slow = gf.score_candidates_brute_force(candidates, camera, config)
    if len(fast) != len(slow):
        raise AssertionError(f"score_candidates gave {len(fast)} scores, brute force {len(slow)}")
    for i, (a, b) in enumerate(zip(fast, slow)):
        if (a.support, a.balance_px, a.score) != (b.support, b.balance_px, b.score):
            raise AssertionError(
                f"candidate {i}: hash (support {a.support}, score {a.score!r}) != "
                f"brute force (support {b.support}, score {b.score!r})"
            )
    return fast


def mean_neighbours(candidates, radius_px):
    """Mean number of other candidate centres within radius_px of a candidate (angle, width ignored)."""
    if not candidates:
        return 0.0
    c = np.array([cand.center for cand in candidates])
    d2 = ((c[:, None, :] - c[None, :, :]) ** 2).sum(axis=-1)
    return float(((d2 <= radius_px**2).sum() - len(c)) / len(c))


def render_scenes(quick):
    """[(name, frame)]: the qhigh view of the default scene and of a cluttered one."""
    from graspfind.sim import Scene

    size = dict(zip(("width", "height"), QUICK_SIZE)) if quick else {}
    frames = []
    with Scene(seed=0, **size) as scene:
        frames.append(("qhigh", scene.render("qhigh")))
    with Scene(**CLUTTERED, **size) as scene:
        frames.append((f"cluttered ({CLUTTERED['n_blocks']} blocks)", scene.render("qhigh")))
    return frames


def bench_frame(name, frame, repeats):
    depth, rgb, camera = frame.depth, frame.rgb, frame.intrinsics.to_camera()
    candidates = gf.find_candidates(depth, rgb, camera)
    scores = check_scores(candidates, camera)
    similarity = gf.similarity_for(candidates, camera)
    grasps = gf.find_grasp(depth, rgb, camera)
    stages = {
        "depth_gradient": lambda: gf.depth_gradient(depth),
        "find_candidates": lambda: gf.find_candidates(depth, rgb, camera),
        "score_candidates": lambda: gf.score_candidates(candidates, camera),
        "select_best": lambda: gf.select_best(candidates, scores, camera),
        "find_grasp": lambda: gf.find_grasp(depth, rgb, camera),
    }
    return {
        "scene": name,
        "rows": int(depth.shape[0]),
        "cols": int(depth.shape[1]),
        "candidates": len(candidates),
        "objects": len({c.object_id for c in candidates}),
        "grasps": len(grasps),
        "similarity_radius_px": similarity.radius_px,
        "mean_neighbours_in_radius": mean_neighbours(candidates, similarity.radius_px),
        "scores_equal": True,  # check_scores raised otherwise
        "stages": {stage: time_call(fn, repeats) for stage, fn in stages.items()},
    }


# ---------------------------------------------------------------- the C++ reference


def source_dir():
    """The source tree holding bench/, if this runs from a checkout (or $GRASPFIND_SOURCE_DIR)."""
    candidates = [os.environ.get("GRASPFIND_SOURCE_DIR"), Path(__file__).resolve().parents[2], Path.cwd()]
    for d in candidates:
        if d and (Path(d) / "bench" / "bench_core.cpp").is_file() and (Path(d) / "CMakeLists.txt").is_file():
            return Path(d)
    return None


def find_or_build_binary(explicit, build_dir):
    """(path, None) to graspfind_bench, or (None, why not)."""
    path = explicit or os.environ.get("GRASPFIND_BENCH")
    if path:
        if not os.access(path, os.X_OK):
            return None, f"{path} is not an executable"
        return path, None
    if shutil.which("cmake") is None:
        return None, "cmake is not on PATH, so graspfind_bench cannot be built (give --bench-binary)"
    src = source_dir()
    if src is None:
        return None, "no source tree with bench/ found (run from the checkout, or set GRASPFIND_SOURCE_DIR)"
    configure = ["cmake", "-S", str(src), "-B", str(build_dir), "-DCMAKE_BUILD_TYPE=Release"]
    configure += ["-DGRASPFIND_BUILD_BENCHMARKS=ON", "-DGRASPFIND_BUILD_TESTS=OFF", "-DGRASPFIND_BUILD_CLI=OFF"]
    if shutil.which("ninja"):
        configure += ["-G", "Ninja"]
    print(f"building graspfind_bench in {build_dir} ...", file=sys.stderr, flush=True)
    for cmd in (configure, ["cmake", "--build", str(build_dir), "--target", "graspfind_bench"]):
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            return None, f"building graspfind_bench failed: {' '.join(cmd)}\n{done.stdout[-2000:]}{done.stderr[-2000:]}"
    return str(Path(build_dir) / "bench" / "graspfind_bench"), None


def cpp_reference(binary, frame, repeats, tmp):
    """graspfind_bench's figures on the same frame: find_grasp, Sobel and copy times."""
    depth_path, rgb_path, out = Path(tmp) / "depth.npy", Path(tmp) / "rgb.npy", Path(tmp) / "cpp.json"
    np.save(depth_path, np.ascontiguousarray(frame.depth, dtype=np.float32))
    np.save(rgb_path, np.ascontiguousarray(frame.rgb, dtype=np.uint8))
    k = frame.intrinsics
    cmd = [binary, "--depth", str(depth_path), "--rgb", str(rgb_path), "--frame-only", "--repeats", str(repeats)]
    cmd += ["--opencv-threads", "-1"]  # as graspfind_cpp runs: OpenCV's default threads
    for flag, value in (("--fx", k.fx), ("--fy", k.fy), ("--cx", k.cx), ("--cy", k.cy)):
        cmd += [flag, repr(float(value))]
    done = subprocess.run([*cmd, "--json", str(out)], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({done.returncode}): {done.stderr.strip()}")
    report = json.loads(out.read_text())
    return {"machine": report["machine"], **report["frame"]}


# ---------------------------------------------------------------- report


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        cpu = platform.processor() or cpu
    return {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "graspfind_cpp": getattr(gf, "__file__", "?"),
    }


# find_grasp computes the gradient only near edges; the public depth_gradient, timed for
# those who call it, writes every plane of the image.
STAGE_LABELS = {"depth_gradient": "depth_gradient (all planes)"}


def print_report(report, out=None):
    out = out or sys.stdout
    m = report["machine"]
    print(
        f"graspfind.bench: {m['cpu']}, {m['logical_cores']} logical cores, load average {m['load_average_1min']:.2f}, "
        f"Python {m['python']}",
        file=out,
    )
    if report.get("cpp_skipped"):
        print(f"C++ reference skipped: {report['cpp_skipped']}", file=out)
    for s in report["scenes"]:
        print(
            f"\n{s['scene']}: {s['cols']}x{s['rows']}, {s['candidates']} candidates on {s['objects']} objects, "
            f"{s['mean_neighbours_in_radius']:.1f} neighbours in the {s['similarity_radius_px']:.1f} px radius, "
            f"hash == brute force: {'yes' if s['scores_equal'] else 'NO'}",
            file=out,
        )
        whole = s["stages"]["find_grasp"]["median_ms"]
        print(f"  {'from Python (ms)':<34} {'median':>10} {'worst':>10} {'of whole':>9}", file=out)
        for stage, t in s["stages"].items():
            share = 100.0 * t["median_ms"] / whole
            label = STAGE_LABELS.get(stage, stage)
            print(f"  {label:<34} {t['median_ms']:10.3f} {t['worst_ms']:10.3f} {share:8.1f}%", file=out)
        cpp = s.get("cpp")
        if cpp:
            print(f"  C++ reference: {cpp['machine']['build_type']} build, {cpp['machine']['threads']}", file=out)
            if s.get("warning"):
                print(f"  WARNING: {s['warning']}", file=out)
            rows = [
                ("C++ find_grasp (graspfind_bench)", cpp["find_grasp"]),
                ("C++ cv::Sobel x, CV_32F, 3x3", cpp["sobel_x_3x3"]),
                ("C++ copy of the depth image", cpp["copy"]),
            ]
            for label, t in rows:
                share = 100.0 * t["median_ms"] / whole
                print(f"  {label:<34} {t['median_ms']:10.3f} {t['worst_ms']:10.3f} {share:8.1f}%", file=out)
            print(
                f"  Python-call overhead {s['python_overhead_pct']:+.1f}% "
                f"(Python find_grasp / C++ find_grasp - 1, median of {s['overhead_rounds']} alternating rounds); "
                f"find_grasp / Sobel = {s['find_grasp_over_sobel']:.1f}, / copy = {s['find_grasp_over_copy']:.1f}",
                file=out,
            )


def compare_with_cpp(s, binary, repeats, rounds, tmp):
    """The Python-call overhead, robust to a machine whose load changes: `rounds` alternations of
    Python's find_grasp timing and graspfind_bench's on the same frame, the median of the ratios."""
    frame, camera = s["_frame"], s["_frame"].intrinsics.to_camera()
    ratios, cpp_runs = [], []
    for _ in range(rounds):
        py = time_call(lambda: gf.find_grasp(frame.depth, frame.rgb, camera), repeats)
        cpp = cpp_reference(binary, frame, repeats, tmp)
        ratios.append(py["median_ms"] / cpp["find_grasp"]["median_ms"])
        cpp_runs.append((ratios[-1], cpp))
    cpp_runs.sort(key=lambda rc: rc[0])
    s["cpp"] = cpp_runs[len(cpp_runs) // 2][1]  # the round whose ratio is the median
    s["overhead_rounds"] = rounds
    s["python_overhead_pct"] = 100.0 * (statistics.median(ratios) - 1.0)
    py_ms = s["stages"]["find_grasp"]["median_ms"]
    s["find_grasp_over_sobel"] = py_ms / s["cpp"]["sobel_x_3x3"]["median_ms"]
    s["find_grasp_over_copy"] = py_ms / s["cpp"]["copy"]["median_ms"]
    if s["cpp"]["candidates"] != s["candidates"]:
        s["warning"] = (
            f"graspfind_bench finds {s['cpp']['candidates']} candidates, graspfind_cpp {s['candidates']}: "
            "the binary and the installed module were built from different cores (pip install . again)"
        )


def run(repeats=21, quick=False, bench_binary=None, with_cpp=True, rounds=5):
    """Checks and times every scene; returns the report as a dict."""
    if quick:
        repeats, rounds = min(repeats, 3), 1
    report = {"machine": machine(), "repeats": repeats, "quick": quick, "scenes": []}
    for name, frame in render_scenes(quick):
        report["scenes"].append(bench_frame(name, frame, repeats))
        report["scenes"][-1]["_frame"] = frame
    if with_cpp:
        with tempfile.TemporaryDirectory(prefix="graspfind-bench-") as tmp:
            binary, why = find_or_build_binary(bench_binary, Path(tmp) / "build")
            if binary is None:
                report["cpp_skipped"] = why
            for s in report["scenes"]:
                if binary is None:
                    break
                compare_with_cpp(s, binary, repeats, rounds, tmp)
    else:
        report["cpp_skipped"] = "not asked for (--no-cpp)"
    for s in report["scenes"]:
        del s["_frame"]
    return report


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m graspfind.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=21, help="timed calls per figure (median and worst)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_SIZE[0]}x{QUICK_SIZE[1]} frames, 3 repeats")
    parser.add_argument("--bench-binary", metavar="PATH", help="graspfind_bench (default: $GRASPFIND_BENCH, or build)")
    parser.add_argument("--rounds", type=int, default=5, help="alternations of Python and C++ find_grasp timing")
    parser.add_argument("--no-cpp", action="store_true", help="skip the C++ reference")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats: must be at least 1, got {args.repeats}")
    if args.rounds < 1:
        parser.error(f"--rounds: must be at least 1, got {args.rounds}")
    report = run(args.repeats, args.quick, args.bench_binary, not args.no_cpp, args.rounds)
    print_report(report)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
