"""find_grasp_batch: many frames on several threads give exactly find_grasp's results, in order.

The frames are synthetic tables with boxes (noisy or clean, with dropouts, of different sizes and dtypes),
so every conditioning path runs; bad frames are refused by index before any work.
"""

import threading
import time

import graspfind_cpp as gf
import numpy as np
import pytest

from test_threads import frame  # a noisy table with 3-5 boxes and dropouts, a camera


@pytest.fixture(scope="module")
def frames():
    """Eight frames of three sizes, noisy and clean (depth rounded to centimetres), one float64
    and one a strided slice."""
    sizes = [(240, 320), (180, 200), (120, 160)]
    out = [frame(seed, *sizes[seed % 3]) for seed in range(8)]
    out = [(d if seed % 2 else np.round(d, 2), rgb, cam) for seed, (d, rgb, cam) in enumerate(out)]
    depth, rgb, camera = out[3]
    out[3] = (depth.astype(np.float64), rgb, camera)
    big_depth, big_rgb, _ = frame(99, 240, 320)
    sliced = big_depth[::2, ::2]  # (120, 160), strides twice the element size
    out[5] = (sliced, big_rgb[::2, ::2], gf.Camera(fx=300.0, fy=300.0, cx=79.5, cy=59.5))
    return out


def arrays(results):
    return [gf.grasps_to_array(r) for r in results]


def assert_same(got, want):
    assert len(got) == len(want)
    for i, (g, w) in enumerate(zip(got, want)):
        assert g.shape == w.shape, i
        np.testing.assert_array_equal(g, w, err_msg=f"frame {i}")  # NaN (no pose) equals NaN


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_results_equal_find_grasp_on_each_frame_in_input_order(frames, threads):
    want = [gf.find_grasp(d, rgb, camera=cam, n_best=6) for d, rgb, cam in frames]
    assert sum(len(w) for w in want) > 0, "the frames must have grasps"
    assert len({len(w) for w in want} | {w[0].support for w in want if w}) > 1, "the frames must differ"
    got = gf.find_grasp_batch(
        [f[0] for f in frames], [f[1] for f in frames], camera=[f[2] for f in frames], n_best=6, threads=threads
    )
    assert_same(arrays(got), arrays(want))


def test_one_thread_and_two_threads_give_identical_results(frames):
    depths = [f[0] for f in frames] * 3
    one = gf.find_grasp_batch(depths, threads=1)
    two = gf.find_grasp_batch(depths, threads=2)
    assert_same(arrays(two), arrays(one))
    assert_same(arrays(one[: len(frames)]), arrays(one[len(frames) : 2 * len(frames)]))


def test_a_three_dimensional_array_is_a_stack_of_frames(frames):
    depth, rgb, camera = frames[0]
    stack = np.stack([depth, np.flipud(depth), np.fliplr(depth)])
    rgbs = np.stack([rgb, np.flipud(rgb), np.fliplr(rgb)])
    got = gf.find_grasp_batch(stack, rgbs, camera=camera, threads=2)
    want = [gf.find_grasp(stack[i], rgbs[i], camera=camera) for i in range(3)]
    assert_same(arrays(got), arrays(want))


def test_keyword_arguments_are_find_grasps(frames):
    depth, rgb, camera = frames[0]
    mm = np.nan_to_num(np.round(depth * 10000.0), nan=0.0).astype(np.uint16)  # 0.1 mm units
    pose = np.eye(4)
    pose[:3, 3] = (0.1, -0.2, 1.0)
    config = gf.Config(edge_threshold=0.02, object_test=gf.ObjectTest.color)
    want = gf.find_grasp(mm, rgb, camera=camera, config=config, n_best=3, camera_pose=pose, depth_scale=0.0001)
    got = gf.find_grasp_batch(
        [mm, mm], [rgb, rgb], camera=camera, config=config, n_best=3, camera_pose=pose, depth_scale=0.0001, threads=2
    )
    assert 0 < len(want) <= 3
    assert_same(arrays(got), arrays([want, want]))
    for g, w in zip(got[1], want):
        np.testing.assert_array_equal(g.pose_world, w.pose_world)


def test_per_frame_cameras_and_poses_may_be_none(frames):
    depth, _, camera = frames[0]
    pose = np.eye(4)
    got = gf.find_grasp_batch([depth, depth], camera=[camera, None], camera_pose=[pose, None])
    assert got[0] and all(g.pose_world is not None for g in got[0])
    assert got[1] and all(g.pose is None and g.pose_world is None for g in got[1])


def test_an_empty_batch_gives_an_empty_list():
    assert gf.find_grasp_batch([], threads=2) == []


def test_an_all_hole_frame_gives_no_grasps_not_an_error(frames):
    holes = np.zeros((50, 60), np.float32)
    got = gf.find_grasp_batch([frames[0][0], holes], threads=2)
    assert got[0] and got[1] == []


def test_the_package_re_exports_it():
    import graspfind

    assert graspfind.find_grasp_batch is gf.find_grasp_batch


# ---- bad input: each names what is wrong, and a bad frame its index ----------------------------


@pytest.mark.parametrize("threads", [0, -1, 257])
def test_threads_out_of_range(threads):
    with pytest.raises(ValueError, match=rf"threads: must be between 1 and 256, got {threads}"):
        gf.find_grasp_batch([np.ones((8, 8), np.float32)], threads=threads)


def test_a_frame_of_the_wrong_dtype_is_named_by_its_index(frames):
    depths = [frames[0][0], frames[1][0], np.zeros((9, 9), np.int32)]
    with pytest.raises(ValueError, match=r"^frame 2: depth: dtype int32 is not supported"):
        gf.find_grasp_batch(depths)


def test_a_frame_in_millimetres_is_named_before_any_work(frames):
    depths = [frames[0][0]] * 50 + [frames[0][0] * 1000.0]
    with pytest.raises(ValueError, match=r"^frame 50: depth: the median valid depth is .* implausible for metres"):
        gf.find_grasp_batch(depths, threads=2)


def test_an_rgb_of_another_size_names_its_frame(frames):
    (d0, rgb0, _), (d1, _, _) = frames[0], frames[1]
    with pytest.raises(ValueError, match=r"^frame 1: rgb: shape \(240, 320\) does not match depth \(180, 200\)"):
        gf.find_grasp_batch([d0, d1], [rgb0, rgb0])


def test_a_frame_that_is_not_an_array(frames):
    with pytest.raises(ValueError, match=r"^frame 1: depth: expected a numpy array, got <class 'list'>"):
        gf.find_grasp_batch([frames[0][0], [[0.5, 0.5], [0.5, 0.5]]])


def test_a_two_dimensional_array_is_one_frame_not_a_batch(frames):
    with pytest.raises(ValueError, match=r"depths: expected a sequence of frames or a 3-D array"):
        gf.find_grasp_batch(frames[0][0])


def test_depths_that_are_not_a_sequence():
    with pytest.raises(ValueError, match=r"depths: expected a sequence of frames \(arrays\), got <class 'int'>"):
        gf.find_grasp_batch(3)


def test_rgbs_of_another_count(frames):
    with pytest.raises(ValueError, match=r"rgbs: 1 images for 2 depths"):
        gf.find_grasp_batch([frames[0][0], frames[0][0]], [frames[0][1]])


def test_cameras_of_another_count(frames):
    with pytest.raises(ValueError, match=r"camera: 3 items for 2 frames"):
        gf.find_grasp_batch([frames[0][0]] * 2, camera=[frames[0][2]] * 3)


def test_a_camera_that_is_not_a_camera(frames):
    with pytest.raises(ValueError, match=r"camera\[1\]: expected a Camera or None"):
        gf.find_grasp_batch([frames[0][0]] * 2, camera=[frames[0][2], "camera"])


def test_a_camera_pose_without_a_camera_names_its_frame(frames):
    depth, _, camera = frames[0]
    with pytest.raises(ValueError, match=r"^frame 1: camera_pose: needs a camera"):
        gf.find_grasp_batch([depth, depth], camera=[camera, None], camera_pose=np.eye(4))


def test_a_camera_pose_that_is_not_rigid_is_named(frames):
    depth, _, camera = frames[0]
    with pytest.raises(ValueError, match=r"camera_pose\[1\]"):
        gf.find_grasp_batch([depth, depth], camera=camera, camera_pose=[np.eye(4), 2.0 * np.eye(4)])


def test_n_best_zero(frames):
    with pytest.raises(ValueError, match=r"n_best: must be at least 1, got 0"):
        gf.find_grasp_batch([frames[0][0]], n_best=0)


# ---- the GIL -----------------------------------------------------------------------------------


def test_a_python_thread_runs_while_a_batch_runs(frames):
    """The batch releases the GIL: a Python thread keeps making progress all through the call.

    Held, the thread would stall for the whole C++ part (at least a second here); released, its
    longest pause is a scheduler's time slice. The batch is sized from a measured call, so the
    test does not depend on the machine's speed.
    """
    depth, rgb, camera = frames[0]
    # Sized from the fastest of three warm calls: on one CI run, sized from a single cold call, the
    # batch took 0.36 s, so that call had run about three times slower than the batch's calls.
    gf.find_grasp(depth, rgb, camera=camera)
    timings = []
    for _ in range(3):
        start = time.perf_counter()
        gf.find_grasp(depth, rgb, camera=camera)
        timings.append(time.perf_counter() - start)
    per_frame = max(min(timings), 1e-4)
    count = min(int(1.0 / per_frame) + 1, 5000)
    depths, rgbs = [depth] * count, [rgb] * count

    beats = []
    stop = threading.Event()

    def heartbeat():
        while not stop.is_set():
            beats.append(time.perf_counter())
            time.sleep(0.001)

    beater = threading.Thread(target=heartbeat)
    beater.start()
    try:
        while not beats:  # the heartbeat is running before the batch starts
            time.sleep(0.001)
        begin = time.perf_counter()
        gf.find_grasp_batch(depths, rgbs, camera=camera, threads=1)
        end = time.perf_counter()
    finally:
        stop.set()
        beater.join()
    inside = [begin] + [t for t in beats if begin <= t <= end] + [end]
    longest_pause = max(b - a for a, b in zip(inside, inside[1:]))
    assert end - begin > 0.5, "the batch must run long enough to tell"
    assert longest_pause < 0.5 * (end - begin), (longest_pause, end - begin, len(inside))
