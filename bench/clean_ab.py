"""Clean frames against an earlier build: find_grasp's time, and its ratio to one Sobel pass, for
two graspfind_bench binaries run alternately on the same frames (issue 12's "the clean-frame
ratios to one Sobel pass do not regress", against the build where it began).

    git worktree add /tmp/base b20db7f && cmake -S /tmp/base -B /tmp/base/build -G Ninja \\
        -DCMAKE_BUILD_TYPE=Release -DGRASPFIND_BUILD_BENCHMARKS=ON -DGRASPFIND_BUILD_TESTS=OFF \\
        && ninja -C /tmp/base/build graspfind_bench
    python bench/clean_ab.py --baseline /tmp/base/build/bench/graspfind_bench \\
        --candidate build/bench/bench/graspfind_bench [--seeds 3] [--rounds 3] [--repeats 51]

Every named view (graspfind.sim.VIEWS) at each seed is rendered once, clean, and written as a
float32 .npy; each binary then times it (`--frame-only`, the median of `repeats` calls) in
`rounds` rounds, one call of each binary a round, so that the machine's drift hits both alike.
Prints each frame's medians and the candidate / baseline ratio, and their median over the frames.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import tempfile
from pathlib import Path


def frame_figures(binary: str, depth: Path, repeats: int, out: Path) -> tuple[float, float]:
    """find_grasp's median in ms and its ratio to one Sobel pass, from one graspfind_bench run."""
    subprocess.run(
        [binary, "--depth", str(depth), "--frame-only", "--repeats", str(repeats), "--json", str(out)],
        check=True,
        capture_output=True,
    )
    frame = json.loads(out.read_text())["frame"]
    return frame["find_grasp"]["median_ms"], frame["find_grasp_over_sobel"]


def main(argv=None) -> int:
    import numpy as np

    from graspfind.sim import VIEWS, Scene

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="the earlier build's graspfind_bench")
    parser.add_argument("--candidate", required=True, help="this build's graspfind_bench")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=51)
    args = parser.parse_args(argv)
    binaries = {"baseline": args.baseline, "candidate": args.candidate}
    ratios = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        out = folder / "figures.json"
        print(f"{'frame':<18} {'baseline ms':>11} {'(Sobel)':>7} {'candidate ms':>12} {'(Sobel)':>7} {'ratio':>6}")
        for seed in range(args.seeds):
            with Scene(seed=seed) as scene:
                frames = {q: scene.render(q) for q in VIEWS}
            for q, frame in frames.items():
                depth = folder / f"{q}_{seed}.npy"
                np.save(depth, np.asarray(frame.depth, dtype=np.float32))
                got = {name: [] for name in binaries}
                for _ in range(args.rounds):
                    for name, binary in binaries.items():
                        got[name].append(frame_figures(binary, depth, args.repeats, out))
                ms = {name: statistics.median(f[0] for f in v) for name, v in got.items()}
                sobel = {name: statistics.median(f[1] for f in v) for name, v in got.items()}
                ratios.append(ms["candidate"] / ms["baseline"])
                print(
                    f"{q + ' seed ' + str(seed):<18} {ms['baseline']:11.3f} {sobel['baseline']:7.1f} "
                    f"{ms['candidate']:12.3f} {sobel['candidate']:7.1f} {ratios[-1]:6.2f}"
                )
    print(
        f"\ncandidate / baseline: median {statistics.median(ratios):.2f}, "
        f"range {min(ratios):.2f}-{max(ratios):.2f} over {len(ratios)} frames"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
