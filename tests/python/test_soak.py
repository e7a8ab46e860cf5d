"""The soak's short form (issue 17): 4,000 find_grasp calls on bench/soak.py's varying frames
(five sizes, noise, holes, float64, uint16 with depth_scale, RGB and cameras, and invalid calls
that must raise ValueError) in a fresh process leave its resident memory within 5 MB of where it
was after the warm-up. The long form: `nice python bench/soak.py --calls 100000` (README, Reliability).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

SOAK = Path(__file__).resolve().parents[2] / "bench" / "soak.py"


def test_4000_calls_on_varying_frames_leave_the_resident_memory_flat():
    # glibc's malloc raises its mmap threshold to the largest block freed, so after the warm-up the
    # buffers of frames of varying sizes come from the heap, and what is freed stays in it: a
    # plateau, not a leak (measured: 5.5 MB over 4,000 calls, 5.1 MB over 12,000). A fixed
    # threshold returns large blocks to the system, so the resident memory follows what the
    # library holds, and a leak still shows.
    env = {**os.environ, "MALLOC_MMAP_THRESHOLD_": "131072"}
    out = subprocess.run(
        [sys.executable, str(SOAK), "--calls", "4000", "--json"], capture_output=True, text=True, timeout=600, env=env
    )
    assert out.returncode == 0, out.stderr  # a valid call that raised, or an invalid one that did not
    report = json.loads(out.stdout.splitlines()[-1])
    print(report)
    assert report["calls"] == 4000
    assert report["growth"] < 5_000_000, report
