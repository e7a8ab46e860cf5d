"""Cameras from the forms users have (a matrix, ROS CameraInfo, Open3D, RealSense), the camera's
pose in the world, through Python and graspfind_cli, and the errors that name the field."""

import json
import shutil
import subprocess
from types import SimpleNamespace

import numpy as np
import pytest

gf = pytest.importorskip("graspfind_cpp")

FX, FY, CX, CY, W, H = 500.0, 510.0, 79.5, 59.5, 160, 120
K = [[FX, 0.0, CX], [0.0, FY, CY], [0.0, 0.0, 1.0]]
LOOKING_DOWN = [[1.0, 0, 0, 0.1], [0, -1, 0, 0.2], [0, 0, -1, 0.6], [0, 0, 0, 1]]


def fields(camera):
    return (camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height)


EXPECTED = (FX, FY, CX, CY, W, H)
CAMERA_INFO = {"height": H, "width": W, "distortion_model": "plumb_bob", "D": [0.0] * 5, "K": sum(K, [])}
OPEN3D_JSON = {"width": W, "height": H, "intrinsic_matrix": [FX, 0, 0, 0, FY, 0, CX, CY, 1]}  # column by column
REALSENSE = {"width": W, "height": H, "ppx": CX, "ppy": CY, "fx": FX, "fy": FY, "model": "distortion.none"}


def box_scene():
    depth = np.full((H, W), 0.6, np.float32)
    depth[40:80, 60:100] = 0.55
    return depth


# ---- the forms ----------------------------------------------------------------------------------


def test_from_matrix_reads_a_nested_list_and_an_array():
    assert fields(gf.Camera.from_matrix(K, width=W, height=H)) == EXPECTED
    assert fields(gf.Camera.from_matrix(np.array(K))) == (FX, FY, CX, CY, 0, 0)


def test_from_camera_info_reads_ros1_and_ros2_messages_and_dicts():
    ros1 = SimpleNamespace(K=tuple(sum(K, [])), D=(0.0,) * 5, width=W, height=H, distortion_model="plumb_bob")
    ros2 = SimpleNamespace(k=np.array(sum(K, [])), d=np.zeros(5), width=W, height=H, distortion_model="plumb_bob")
    ros2_dict = {"header": {"frame_id": "cam"}, "k": sum(K, []), "d": [], "width": W, "height": H}
    for info in (ros1, ros2, CAMERA_INFO, ros2_dict):
        assert fields(gf.Camera.from_camera_info(info)) == EXPECTED


def test_from_open3d_reads_the_object_and_its_column_major_json():
    intrinsic = SimpleNamespace(intrinsic_matrix=np.array(K), width=W, height=H)  # PinholeCameraIntrinsic
    assert fields(gf.Camera.from_open3d(intrinsic)) == EXPECTED
    assert fields(gf.Camera.from_open3d(OPEN3D_JSON)) == EXPECTED
    assert fields(gf.Camera.from_open3d(json.dumps(OPEN3D_JSON))) == EXPECTED


def test_from_realsense_reads_duck_typed_intrinsics_with_zero_distortion():
    class Distortion:  # pyrealsense2.distortion prints as "distortion.brown_conrady"
        def __str__(self):
            return "distortion.brown_conrady"

    intr = SimpleNamespace(fx=FX, fy=FY, ppx=CX, ppy=CY, width=W, height=H, model=Distortion(), coeffs=[0.0] * 5)
    assert fields(gf.Camera.from_realsense(intr)) == EXPECTED


def test_from_json_picks_the_form_by_its_keys():
    for form in (
        CAMERA_INFO,
        OPEN3D_JSON,
        REALSENSE,
        {"fx": FX, "fy": FY, "cx": CX, "cy": CY, "width": W, "height": H},
    ):
        assert fields(gf.Camera.from_json(json.dumps(form))) == EXPECTED
    assert fields(gf.Camera.from_json(gf.Camera.from_matrix(K, W, H).to_json())) == EXPECTED


# ---- bad cameras --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "info, message",
    [
        ({"width": W, "height": H, "D": []}, "camera: K is missing"),
        ({"K": [FX, 0, CX, 0, FY, CY]}, r"camera: K must be 3x3 \(9 numbers or 3 rows of 3\), got 6 numbers"),
        ({"K": [[FX, 0], [0, FY]]}, "camera: K must be 3x3"),
        ({"K": [-FX, 0, CX, 0, FY, CY, 0, 0, 1]}, r"camera: K\[0\]\[0\] \(fx\) must be positive"),
        ({"K": [FX, 0, CX, 0, 0.0, CY, 0, 0, 1]}, r"camera: K\[1\]\[1\] \(fy\) must be positive"),
        ({"K": [FX, 0.5, CX, 0, FY, CY, 0, 0, 1]}, r"camera: K\[0\]\[1\] \(skew\)"),
        ({"K": [FX, 0, CX, 0, FY, CY, 0, 0, 2]}, r"camera: K\[2\]\[2\] must be 1"),
        ({"K": sum(K, []), "D": [0.1, 0, 0, 0, 0], "distortion_model": "plumb_bob"}, "camera: D .* undistort"),
        ({"K": sum(K, []), "width": W}, "camera: height is missing"),
        ({"K": sum(K, []), "width": 0, "height": H}, "camera: width and height must be positive"),
        ({"K": sum(K, []), "lens": 1}, "camera: unknown key 'lens'"),
    ],
)
def test_bad_camera_info_is_a_value_error_naming_the_field(info, message):
    with pytest.raises(ValueError, match=message):
        gf.Camera.from_camera_info(info)


def test_from_matrix_names_a_matrix_that_is_not_3x3():
    with pytest.raises(ValueError, match="camera: K must be 3x3"):
        gf.Camera.from_matrix(np.eye(4))


def test_realsense_distortion_is_an_error_telling_to_undistort():
    intr = dict(REALSENSE, model="distortion.brown_conrady", coeffs=[0.1, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"camera: coeffs \(distortion model distortion.brown_conrady\).*undistort"):
        gf.Camera.from_realsense(intr)


def test_realsense_missing_ppx_is_named():
    with pytest.raises(ValueError, match="camera: ppx is missing"):
        gf.Camera.from_realsense(SimpleNamespace(fx=FX, fy=FY, ppy=CY))


def test_open3d_without_its_matrix_is_named():
    with pytest.raises(ValueError, match="camera: intrinsic_matrix is missing"):
        gf.Camera.from_open3d({"width": W, "height": H})


def test_a_camera_of_another_image_size_is_named():
    with pytest.raises(ValueError, match=r"camera: intrinsics of a 640 x 480 image, but depth has shape \(120, 160\)"):
        gf.find_grasp(box_scene(), camera=gf.Camera(FX, FY, CX, CY, width=640, height=480))


# ---- the camera's pose --------------------------------------------------------------------------


def test_camera_pose_gives_world_poses():
    camera = gf.Camera.from_matrix(K, W, H)
    grasps = gf.find_grasp(box_scene(), camera=camera, camera_pose=np.array(LOOKING_DOWN))
    assert grasps
    for g in grasps:
        np.testing.assert_allclose(g.pose_world, np.array(LOOKING_DOWN) @ np.asarray(g.pose), atol=1e-15)
        assert g.position_world[2] == pytest.approx(0.6 - 0.55, abs=1e-6)  # on the box's top, 5 cm over z = 0


@pytest.mark.parametrize(
    "pose, message",
    [
        (np.diag([1.0, 1.0, 1.0, 2.0]), r"camera_pose: not a rigid transform, the bottom row is \(0, 0, 0, 2\)"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), "camera_pose: not a rigid transform, its rotation is not orthonormal"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "camera_pose: not a rigid transform, its rotation is a reflection"),
        (np.eye(3), r"camera_pose: expected a 4x4 array, got shape \(3, 3\)"),
        (np.full((4, 4), np.nan), "camera_pose: the pose has non-finite entries"),
    ],
)
def test_a_camera_pose_that_is_not_rigid_is_named(pose, message):
    with pytest.raises(ValueError, match=message):
        gf.find_grasp(box_scene(), camera=gf.Camera(FX, FY, CX, CY), camera_pose=pose)


def test_camera_pose_needs_a_camera():
    with pytest.raises(ValueError, match="camera_pose: needs a camera"):
        gf.find_grasp(box_scene(), camera_pose=np.eye(4))


# ---- graspfind_cli ------------------------------------------------------------------------------


@pytest.fixture
def cli_files(tmp_path):
    cli = shutil.which("graspfind_cli")
    if cli is None:
        pytest.skip("graspfind_cli is not on PATH (pip install . puts it there)")
    np.save(tmp_path / "depth.npy", box_scene())
    return cli, tmp_path


def cli_run(cli, *args):
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("form", [CAMERA_INFO, OPEN3D_JSON, REALSENSE])
def test_cli_camera_reads_every_form(cli_files, form):
    cli, tmp = cli_files
    (tmp / "camera.json").write_text(json.dumps(form))
    result = cli_run(cli, tmp / "depth.npy", "--camera", tmp / "camera.json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["camera"] == {"fx": FX, "fy": FY, "cx": CX, "cy": CY, "width": W, "height": H}


def test_cli_camera_pose_as_a_matrix_and_as_position_and_quaternion_agree(cli_files):
    cli, tmp = cli_files
    (tmp / "camera.json").write_text(json.dumps(CAMERA_INFO))
    (tmp / "pose.json").write_text(json.dumps(LOOKING_DOWN))
    by_matrix = cli_run(cli, tmp / "depth.npy", "--camera", tmp / "camera.json", "--camera-pose", tmp / "pose.json")
    quaternion = json.dumps({"position": [0.1, 0.2, 0.6], "quaternion": [1.0, 0.0, 0.0, 0.0]})  # x half turn
    by_quaternion = cli_run(cli, tmp / "depth.npy", "--camera", tmp / "camera.json", "--camera-pose", quaternion)
    assert by_matrix.returncode == 0 and by_quaternion.returncode == 0, by_matrix.stderr + by_quaternion.stderr
    a, b = json.loads(by_matrix.stdout), json.loads(by_quaternion.stdout)
    np.testing.assert_allclose(a["camera_pose"], LOOKING_DOWN, atol=1e-15)
    assert a["grasps"]
    for ga, gb in zip(a["grasps"], b["grasps"]):
        np.testing.assert_allclose(ga["pose_world"], gb["pose_world"], atol=1e-12)
        assert ga["position_world"][2] == pytest.approx(0.05, abs=1e-6)


@pytest.mark.parametrize(
    "pose, message",
    [
        ("[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 2]]", "--camera-pose: not a rigid transform"),
        ('{"position": [0, 0, 0], "quaternion": [0, 0, 0, 2]}', "--camera-pose: expected a finite position and a unit"),
        ("[[1, 0, 0]]", "--camera-pose: a 4x4 pose needs 4 rows"),
        ("[[1, 0, 0", "--camera-pose: not valid JSON"),
    ],
)
def test_cli_bad_camera_pose_is_one_line_naming_it(cli_files, pose, message):
    cli, tmp = cli_files
    result = cli_run(cli, tmp / "depth.npy", "--fx", FX, "--fy", FY, "--cx", CX, "--cy", CY, "--camera-pose", pose)
    assert result.returncode == 2 and result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert message in line, line


def test_cli_bad_camera_info_is_one_line_naming_the_field(cli_files):
    cli, tmp = cli_files
    (tmp / "camera.json").write_text(json.dumps({"K": [FX, 0, CX, 0, FY, CY], "width": W, "height": H}))
    result = cli_run(cli, tmp / "depth.npy", "--camera", tmp / "camera.json")
    assert result.returncode == 2
    (line,) = result.stderr.splitlines()
    assert f"{tmp / 'camera.json'}: camera: K must be 3x3" in line, line


def test_resized_scales_the_intrinsics_about_pixel_corners():
    # A RealSense's 424 x 240 stream against its 848 x 480 one: half the focal length, and the
    # principal point's pixel centre moved by the half pixel the corners convention implies.
    camera = gf.Camera(fx=600.0, fy=601.0, cx=424.3, cy=238.9, width=848, height=480)
    half = camera.resized(424, 240)
    assert fields(half) == (300.0, 300.5, (424.3 + 0.5) / 2 - 0.5, (238.9 + 0.5) / 2 - 0.5, 424, 240)
    # The same ray through the same point of the image.
    u, v = 700.0, 100.0
    same_point = half.backproject((u + 0.5) / 2 - 0.5, (v + 0.5) / 2 - 0.5, 1.0)
    np.testing.assert_allclose(camera.backproject(u, v, 1.0), same_point)


def test_resized_names_what_it_needs():
    with pytest.raises(ValueError, match="give the camera width and height"):
        gf.Camera(fx=600.0, fy=600.0, cx=320.0, cy=240.0).resized(320, 240)
    with pytest.raises(ValueError, match="resized: width and height must be positive, got 0 x 240"):
        gf.Camera(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480).resized(0, 240)
