"""graspfind.bench runs: its hash == brute-force check and one quick timing round print the figures.

Smoke tests only: they check that the benchmark works and reports, never how fast anything is.
"""

import json
import os

import graspfind_cpp as gf
import pytest

from graspfind import bench
from graspfind.sim import Scene


@pytest.fixture(scope="module")
def small_frame():
    with Scene(seed=0, width=160, height=120) as scene:
        return scene.render("qhigh")


def test_check_scores_accepts_the_hash_scores_of_a_rendered_frame(small_frame):
    camera = small_frame.intrinsics.to_camera()
    candidates = gf.find_candidates(small_frame.depth, small_frame.rgb, camera)
    assert candidates, "the small qhigh frame should give candidates"
    scores = bench.check_scores(candidates, camera)
    assert len(scores) == len(candidates)


def test_time_call_reports_median_and_worst():
    t = bench.time_call(lambda: None, repeats=3)
    assert set(t) == {"median_ms", "worst_ms", "runs"}
    assert 0.0 <= t["median_ms"] <= t["worst_ms"]
    assert t["runs"] == 3


def test_interleaved_median_seconds_times_each_call_once_a_round_in_turn():
    order = []
    calls = {name: (lambda name=name: order.append(name)) for name in ("clean", "noisy", "other")}
    seconds = bench.interleaved_median_seconds(4, calls)
    assert order == ["clean", "noisy", "other"] * 5  # one untimed round, then four timed
    assert set(seconds) == set(calls)
    assert all(s >= 0.0 for s in seconds.values())


def test_quick_run_prints_every_stage_and_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--no-cpp", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    for figure in ("depth_gradient", "find_candidates", "score_candidates", "select_best", "find_grasp"):
        assert figure in printed
    assert "hash == brute force: yes" in printed
    report = json.loads(out.read_text())
    assert [s["scene"] for s in report["scenes"]] == ["qhigh", "cluttered (12 blocks)"]
    for scene in report["scenes"]:
        assert scene["scores_equal"] and scene["candidates"] > 0
        assert scene["stages"]["find_grasp"]["median_ms"] > 0.0


@pytest.mark.skipif(not os.environ.get("GRASPFIND_BENCH"), reason="GRASPFIND_BENCH names no graspfind_bench binary")
def test_quick_run_with_the_cpp_binary_prints_the_overhead(capsys):
    assert bench.main(["--quick", "--bench-binary", os.environ["GRASPFIND_BENCH"]]) == 0
    printed = capsys.readouterr().out
    assert "Python-call overhead" in printed and "cv::Sobel" in printed
