"""find_grasp runs with the GIL released: eight threads at once must give exactly the serial results.

A data race in the core (shared scratch state, a static cache, OpenCV's thread pool) would show
here as a result that differs from the serial one, or under the sanitizers in .ci/reliability.
"""

import threading

import graspfind_cpp as gf
import numpy as np
import pytest

N_THREADS = 8
ROUNDS = 4
COLOURS = [(220, 30, 30), (240, 140, 20), (230, 220, 40)]


def frame(seed, h=240, w=320):
    """A noisy table at 0.9 m with 3-5 coloured boxes, each thread a different one."""
    rng = np.random.default_rng(seed)
    depth = (0.9 + rng.normal(0.0, 0.0005, (h, w))).astype(np.float32)
    rgb = np.full((h, w, 3), 110, np.uint8)
    for i in range(int(rng.integers(3, 6))):
        bh, bw = (int(x) for x in rng.integers(18, 50, 2))
        r0, c0 = int(rng.integers(0, h - bh)), int(rng.integers(0, w - bw))
        depth[r0 : r0 + bh, c0 : c0 + bw] -= rng.uniform(0.03, 0.08)
        rgb[r0 : r0 + bh, c0 : c0 + bw] = COLOURS[i % 3]
    depth[rng.random((h, w)) < 0.002] = np.nan  # sensor dropouts
    camera = gf.Camera(fx=600.0, fy=600.0, cx=(w - 1) / 2, cy=(h - 1) / 2)
    return depth, rgb, camera


def run(depth, rgb, camera):
    """Everything a caller could ask for on one frame, as arrays for exact comparison."""
    with_all = gf.find_grasp(depth, rgb, camera=camera, n_best=6)
    depth_only = gf.find_grasp(depth, None, n_best=6)
    candidates = gf.find_candidates(depth, rgb, camera=camera)
    scores = gf.score_candidates(candidates, camera=camera)
    return (
        gf.grasps_to_array(with_all),
        gf.grasps_to_array(depth_only),
        np.array([(c.center[0], c.center[1], c.angle, c.width_px) for c in candidates]),
        np.array([s.score for s in scores]),
    )


@pytest.fixture(scope="module")
def frames_and_serial():
    frames = [frame(seed) for seed in range(N_THREADS)]
    serial = [run(*f) for f in frames]
    assert sum(len(s[0]) for s in serial) > 0, "the frames must have grasps"
    return frames, serial


def assert_identical(got, want):
    for g, w in zip(got, want):
        assert g.shape == w.shape
        np.testing.assert_array_equal(g, w)


def in_threads(jobs):
    """Runs each job on its own thread, all released at once; returns their results in order."""
    results = [None] * len(jobs)
    errors = []
    start = threading.Barrier(len(jobs))

    def work(i):
        try:
            start.wait()
            results[i] = jobs[i]()
        except BaseException as e:  # noqa: B036 - re-raised by the calling thread
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not any(t.is_alive() for t in threads), "a thread hung"
    if errors:
        raise errors[0]
    return results


def test_eight_threads_at_once_give_exactly_the_serial_results(frames_and_serial):
    frames, serial = frames_and_serial
    for _ in range(ROUNDS):
        results = in_threads([lambda f=f: run(*f) for f in frames])
        for got, want in zip(results, serial):
            assert_identical(got, want)


def test_eight_threads_on_one_shared_frame_give_the_serial_result(frames_and_serial):
    frames, serial = frames_and_serial
    for _ in range(ROUNDS):
        for got in in_threads([lambda: run(*frames[0])] * N_THREADS):
            assert_identical(got, serial[0])
