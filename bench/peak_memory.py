"""Peak memory of one find_grasp call and of one graspfind_cli run (issue 17), against the bound
README "Peak memory" states: find_grasp grows the process by at most 40 bytes a pixel (44 for
uint16 depth) plus 16 MiB; graspfind_cli by at most 52 bytes a pixel plus 16 MiB over its rest.

    python bench/peak_memory.py [--cli PATH]

The frames: a table and three boxes, 640 x 480 or 3840 x 2160, with or without RGB, clean or
through a sensor model of graspfind.sim.sensors (made once, saved as .npy). find_grasp: each case
in a fresh Python process that loads the frame, resets its peak resident memory (VmHWM, by
/proc/self/clear_refs), calls find_grasp once (the first call allocates the thread's Workspace)
and reports VmHWM - VmRSS before the call. graspfind_cli: GNU time's peak of the CLI on a file of
the frame, less its peak on an 8 x 8 frame. tests/python/test_memory.py asserts the bound on the
same cases.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # bench/ is no package
from hostile_files import find_cli, run_measured  # noqa: E402

MIB = 1 << 20
FIND_GRASP_BYTES_PER_PIXEL = {"float32": 40, "uint16": 44}
CLI_BYTES_PER_PIXEL = 52
CONSTANT_BYTES = 16 * MIB
SIZES = {"640x480": (480, 640), "4K": (2160, 3840)}
NOISY = "structured_light"  # holes and noise: every plane the bound counts


def intrinsics(size):
    from graspfind.sim.camera import Intrinsics

    rows, cols = SIZES[size]
    f = 600.0 * cols / 640
    return Intrinsics(fx=f, fy=f, cx=(cols - 1) / 2, cy=(rows - 1) / 2, width=cols, height=rows)


def write_frame(folder, size, sensor):
    """A table at 0.9 m and three boxes (orange in the RGB), clean or as `sensor` (a model of
    graspfind.sim.sensors) sees it, saved once in `folder`: (depth .npy, rgb .npy)."""
    import numpy as np

    from graspfind.sim.frame import Frame
    from graspfind.sim.sensors import sensor_model

    depth_path, rgb_path = Path(folder) / f"{size}_{sensor}_depth.npy", Path(folder) / f"{size}_rgb.npy"
    if depth_path.exists():
        return depth_path, rgb_path
    rows, cols = SIZES[size]
    depth = np.full((rows, cols), 0.9, np.float32)
    rgb = np.full((rows, cols, 3), 160, np.uint8)
    s = rows / 480
    for r0, c0, h, w, dz in [(100, 120, 40, 60, 0.05), (260, 300, 50, 35, 0.07), (150, 450, 30, 30, 0.04)]:
        box = np.s_[int(r0 * s) : int((r0 + h) * s), int(c0 * s) : int((c0 + w) * s)]
        depth[box] -= dz
        rgb[box] = (230, 120, 20)
    if sensor != "clean":
        frame = Frame(
            rgb=rgb,
            depth=depth,
            segmentation=np.zeros((rows, cols), np.int32),
            intrinsics=intrinsics(size),
            camera_pose_world=np.eye(4),
            objects=[],
            joint_positions_rad=np.zeros(6),
        )
        depth = sensor_model(sensor).apply(frame, 1).depth
    np.save(depth_path, depth)
    np.save(rgb_path, rgb)
    return depth_path, rgb_path


# The child: argv = depth.npy, rgb.npy or "", dtype (float32, or uint16 in mm), fx fy cx cy.
# Prints one JSON line.
CHILD = r"""
import gc, json, sys
import numpy as np
import graspfind_cpp as gf

depth, rgb = np.load(sys.argv[1]), np.load(sys.argv[2]) if sys.argv[2] else None
depth_scale = None
if sys.argv[3] == "uint16":
    from graspfind.sim.sensors import device_depth
    depth, depth_scale = device_depth(depth, 0.001), 0.001
fx, fy, cx, cy = map(float, sys.argv[4:8])
camera = gf.Camera(fx=fx, fy=fy, cx=cx, cy=cy)

def status_kib(key):
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith(key + ":"))

gc.collect()
try:
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # VmHWM := VmRSS (Linux 4.0 on)
    method = "VmHWM reset by clear_refs"
except OSError:
    method = "VmHWM not reset: the growth is overstated by the import's peak"
before = status_kib("VmRSS")
grasps = gf.find_grasp(depth, rgb, camera=camera, depth_scale=depth_scale)
growth = (status_kib("VmHWM") - before) * 1024
print(json.dumps({"growth_bytes": growth, "pixels": depth.size, "depth_bytes": depth.nbytes,
                  "input_bytes": depth.nbytes + (rgb.nbytes if rgb is not None else 0), "grasps": len(grasps),
                  "method": method}))
"""


def find_grasp_cases():
    """(size, dtype, with_rgb, sensor) for every case the test measures."""
    cases = [(size, "float32", rgb, sensor) for size in SIZES for rgb in (False, True) for sensor in ("clean", NOISY)]
    return cases + [("4K", "uint16", False, NOISY)]


def measure_find_grasp(folder, size, dtype, with_rgb, sensor):
    """The child's report for one case (growth_bytes, pixels, depth_bytes, input_bytes, grasps)."""
    depth_path, rgb_path = write_frame(folder, size, sensor)
    k = intrinsics(size)
    args = [sys.executable, "-c", CHILD, str(depth_path), str(rgb_path) if with_rgb else "", dtype]
    out = subprocess.run([*args, *map(str, (k.fx, k.fy, k.cx, k.cy))], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def find_grasp_bound(report, dtype):
    return FIND_GRASP_BYTES_PER_PIXEL[dtype] * report["pixels"] + CONSTANT_BYTES


def cli_cases():
    """(size, dtype, sensor) of the files the CLI reads: float32 .npy, clean and noisy, and a
    sensor's 16-bit PNG (a clean rendered 4K PNG compresses too far: the bomb rule refuses it)."""
    return [(size, "float32", sensor) for size in SIZES for sensor in ("clean", NOISY)] + [
        (size, "uint16", NOISY) for size in SIZES
    ]


def write_cli_file(folder, size, dtype, sensor):
    """The frame as the CLI reads it: the .npy itself, or a 16-bit PNG in millimetres."""
    depth_path, _ = write_frame(folder, size, sensor)
    if dtype == "float32":
        return depth_path
    import cv2
    import numpy as np

    from graspfind.sim.sensors import device_depth

    png = depth_path.with_suffix(".png")
    cv2.imwrite(str(png), device_depth(np.load(depth_path), 0.001))
    return png


def cli_rest_mib(cli, folder):
    """The CLI's peak on an 8 x 8 frame: what it holds at rest (its libraries)."""
    import numpy as np

    tiny = Path(folder) / "tiny.npy"
    np.save(tiny, np.full((8, 8), 0.9, np.float32))
    result, peak_mb, _ = run_measured(cli, tiny)
    assert result.returncode == 0, result.stderr
    return peak_mb * 1e6 / MIB


def measure_cli(cli, folder, size, dtype, sensor, rest_mib):
    """(the file, the CLI's growth over its rest in bytes, exit status, stderr)."""
    path = write_cli_file(folder, size, dtype, sensor)
    k = intrinsics(size)
    result, peak_mb, _ = run_measured(cli, path, "--fx", k.fx, "--fy", k.fy, "--cx", k.cx, "--cy", k.cy)
    return path, peak_mb * 1e6 - rest_mib * MIB, result.returncode, result.stderr


def cli_bound(size):
    rows, cols = SIZES[size]
    return CLI_BYTES_PER_PIXEL * rows * cols + CONSTANT_BYTES


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cli", default=find_cli(), help="graspfind_cli (default: $GRASPFIND_CLI or PATH)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        print("find_grasp: growth of the process's peak over its resident memory before the call")
        print(f"{'case':<40} {'input MiB':>9} {'growth MiB':>10} {'B/pixel':>7} {'x input':>7} {'bound MiB':>9}")
        for size, dtype, rgb, sensor in [*find_grasp_cases(), ("4K", "float32", False, "active_stereo")]:
            r = measure_find_grasp(folder, size, dtype, rgb, sensor)
            name = f"{size} {dtype}{' + rgb' if rgb else ''} {sensor}"
            print(
                f"{name:<40} {r['input_bytes'] / MIB:9.1f} {r['growth_bytes'] / MIB:10.1f} "
                f"{r['growth_bytes'] / r['pixels']:7.1f} {r['growth_bytes'] / r['input_bytes']:7.2f} "
                f"{find_grasp_bound(r, dtype) / MIB:9.1f}"
            )
        if not args.cli:
            print("graspfind_cli not found: skipped the CLI")
            return 0
        rest = cli_rest_mib(args.cli, folder)
        print(f"\ngraspfind_cli: peak over its peak on an 8 x 8 frame ({rest:.1f} MiB)")
        print(f"{'file':<40} {'file MiB':>9} {'growth MiB':>10} {'B/pixel':>7} {'bound MiB':>9} {'exit':>4}")
        for size, dtype, sensor in cli_cases():
            path, growth, status, _ = measure_cli(args.cli, folder, size, dtype, sensor, rest)
            pixels = SIZES[size][0] * SIZES[size][1]
            print(
                f"{path.name:<40} {path.stat().st_size / MIB:9.1f} {growth / MIB:10.1f} {growth / pixels:7.1f} "
                f"{cli_bound(size) / MIB:9.1f} {status:4d}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
