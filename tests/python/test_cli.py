"""graspfind_cli through subprocess: JSON output, the overlay file and exit status 2 on bad input.

The scene is made here: a grey table 0.6 m away and two orange boxes 0.05 m tall and 40 px wide on
a 200 x 160 image. Files are written with numpy alone (PNG and TIFF by hand), so no imaging
package is needed.
"""

import json
import os
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from graspfind.draw import write_png


def _find_cli():
    path = os.environ.get("GRASPFIND_CLI") or shutil.which("graspfind_cli")
    if path and os.path.isfile(path) and os.access(path, os.X_OK):
        return path
    return None


CLI = _find_cli()
if CLI is None:
    pytest.skip(
        "graspfind_cli not found: put it on PATH (pip install .) or set GRASPFIND_CLI to the built binary",
        allow_module_level=True,
    )

ROWS, COLS = 160, 200
TABLE_M, BOX_HEIGHT_M = 0.6, 0.05
BOXES = [(40, 60, 40, 40), (120, 60, 40, 40)]  # u0, v0, width, height in pixels
ORANGE, GREY = (255, 128, 0), (128, 128, 128)
CAMERA = {"fx": 500.0, "fy": 500.0, "cx": (COLS - 1) / 2, "cy": (ROWS - 1) / 2}
CAMERA_FLAGS = [f"--{k}={v}" for k, v in CAMERA.items()]


def scene():
    """Depth in millimetres (uint16) and RGB (uint8) of the table with two boxes."""
    mm = np.full((ROWS, COLS), round(TABLE_M * 1000), np.uint16)
    rgb = np.empty((ROWS, COLS, 3), np.uint8)
    rgb[:] = GREY
    for u0, v0, w, h in BOXES:
        mm[v0 : v0 + h, u0 : u0 + w] = round((TABLE_M - BOX_HEIGHT_M) * 1000)
        rgb[v0 : v0 + h, u0 : u0 + w] = ORANGE
    return mm, rgb


def on_a_box(u, v, margin=1.0):
    return any(
        u0 - margin <= u <= u0 + w - 1 + margin and v0 - margin <= v <= v0 + h - 1 + margin for u0, v0, w, h in BOXES
    )


# ---- files written by hand -------------------------------------------------------------------


def png_size(path):
    """(width, height) from a PNG's IHDR."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def write_float_tiff(path, depth_m):
    """(H, W) float32 metres as a baseline little-endian TIFF, one uncompressed strip."""
    data = np.ascontiguousarray(depth_m, "<f4").tobytes()
    h, w = depth_m.shape
    entries = [  # tag, type (3 SHORT, 4 LONG), value
        (256, 4, w),
        (257, 4, h),
        (258, 3, 32),  # bits per sample
        (259, 3, 1),  # no compression
        (262, 3, 1),  # black is zero
        (273, 4, 0),  # strip offset, set below
        (277, 3, 1),  # samples per pixel
        (278, 4, h),  # rows per strip
        (279, 4, len(data)),
        (339, 3, 3),  # sample format: IEEE float
    ]
    ifd_size = 2 + 12 * len(entries) + 4
    offset = 8 + ifd_size
    ifd = struct.pack("<H", len(entries))
    for tag, kind, value in entries:
        value = offset if tag == 273 else value
        packed = struct.pack("<HI", value, 0)[:4] if kind == 3 else struct.pack("<I", value)
        ifd += struct.pack("<HHI", tag, kind, 1) + packed
    ifd += struct.pack("<I", 0)
    path.write_bytes(b"II*\x00" + struct.pack("<I", 8) + ifd + data)
    return path


# ---- running the CLI -------------------------------------------------------------------------


def run(*args):
    return subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, timeout=60)


def grasps_of(*args):
    result = run(*args)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    return json.loads(result.stdout)


def expect_bad_input(*args, names):
    result = run(*args)
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert names in lines[0], lines[0]
    assert result.stdout == ""
    return lines[0]


@pytest.fixture
def files(tmp_path):
    mm, rgb = scene()
    return {
        "png": write_png(tmp_path / "depth.png", mm),
        "rgb": write_png(tmp_path / "rgb.png", rgb),
        "npy": tmp_path / "depth.npy",
        "dir": tmp_path,
        "mm": mm,
        "rgb_array": rgb,
    }


def check_grasps(out, n_best, metric):
    grasps = out["grasps"]
    assert 1 <= len(grasps) <= n_best
    for g in grasps:
        u, v = g["center"]
        assert on_a_box(u, v), g
        assert on_a_box(*g["p1"]) and on_a_box(*g["p2"]), g
        assert 0.0 <= g["angle"] < np.pi
        assert g["depth"] == pytest.approx(TABLE_M - BOX_HEIGHT_M)
        assert g["width_px"] == pytest.approx(np.hypot(*np.subtract(g["p2"], g["p1"])))
        assert ("pose" in g) == metric and ("width_m" in g) == metric
        if metric:
            assert np.asarray(g["pose"]).shape == (4, 4)
            assert 0.0 < g["width_m"] < 0.1
    if n_best >= 2:  # both boxes are found
        assert {g["object_id"] for g in grasps} == {1, 2}
    return grasps


# ---- output ----------------------------------------------------------------------------------


def test_help_exits_zero():
    result = run("--help")
    assert result.returncode == 0
    assert "Usage" in result.stdout and "--n-best" in result.stdout


def test_sixteen_bit_png_with_rgb_gives_grasps_on_the_boxes(files):
    out = grasps_of(files["png"], files["rgb"], *CAMERA_FLAGS, "--n-best", 4)
    assert (out["rows"], out["cols"]) == (ROWS, COLS)
    assert out["camera"] == CAMERA
    assert len(check_grasps(out, 4, metric=True)) == 4


def test_default_n_best_is_six(files):
    out = grasps_of(files["png"], files["rgb"])
    assert out["source"]["n_best"] == 6
    check_grasps(out, 6, metric=False)


@pytest.mark.parametrize("dtype", ["float32", "float64", "uint16"])
@pytest.mark.parametrize("order", ["C", "F"])
def test_npy_depth_without_rgb_uses_the_foreground(files, dtype, order):
    depth = files["mm"] if dtype == "uint16" else (files["mm"] / 1000.0).astype(dtype)
    np.save(files["npy"], np.asarray(depth, order=order))
    check_grasps(grasps_of(files["npy"], "--n-best", 2), 2, metric=False)


def test_float_tiff_depth_is_metres(files):
    tiff = write_float_tiff(files["dir"] / "depth.tiff", files["mm"] / 1000.0)
    from_tiff = grasps_of(tiff, files["rgb"], "--n-best", 3)["grasps"]
    from_png = grasps_of(files["png"], files["rgb"], "--n-best", 3)["grasps"]
    assert [g["center"] for g in from_tiff] == [g["center"] for g in from_png]
    check_grasps({"grasps": from_tiff}, 3, metric=False)


def test_camera_file_equals_camera_flags(files):
    camera = files["dir"] / "camera.json"
    camera.write_text(json.dumps(CAMERA))
    assert grasps_of(files["png"], files["rgb"], "--camera", camera) == grasps_of(
        files["png"], files["rgb"], *CAMERA_FLAGS
    )


def test_config_file_is_applied(files):
    config = files["dir"] / "config.json"
    config.write_text(json.dumps({"grasps_per_object": 1}))
    grasps = grasps_of(files["png"], files["rgb"], "--config", config, "--n-best", 2)["grasps"]
    assert sorted(g["object_id"] for g in grasps) == [1, 2]


def test_json_option_writes_the_file(files):
    out = files["dir"] / "grasps.json"
    result = run(files["png"], files["rgb"], "--json", out)
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout and len(result.stdout.splitlines()) == 1
    check_grasps(json.loads(out.read_text()), 6, metric=False)


@pytest.mark.parametrize("with_rgb", [True, False])
def test_overlay_is_a_png_of_the_image_size(files, with_rgb):
    overlay = files["dir"] / "overlay.png"
    args = [files["png"], files["rgb"]] if with_rgb else [files["png"]]
    grasps_of(*args, "--overlay", overlay)
    assert png_size(overlay) == (COLS, ROWS)


def same_grasps(got, expected):
    """The CLI's JSON grasps equal the module's Grasp objects."""
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert g["center"] == pytest.approx(list(e.center), rel=1e-12)
        assert g["angle"] == pytest.approx(e.angle, rel=1e-12)
        assert g["width_px"] == pytest.approx(e.width_px, rel=1e-12)
        assert g["score"] == pytest.approx(e.score, rel=1e-12)
        assert g["support"] == e.support and g["object_id"] == e.object_id
        assert g["width_m"] == pytest.approx(e.width_m, rel=1e-12)
        np.testing.assert_allclose(np.asarray(g["pose"]), np.asarray(e.pose), rtol=1e-12, atol=1e-15)


def test_matches_the_python_module(files):
    gf = pytest.importorskip("graspfind_cpp")
    camera = gf.Camera(fx=CAMERA["fx"], fy=CAMERA["fy"], cx=CAMERA["cx"], cy=CAMERA["cy"])
    expected = gf.find_grasp(files["mm"], files["rgb_array"], camera=camera, n_best=6, depth_scale=0.001)
    got = grasps_of(files["png"], files["rgb"], *CAMERA_FLAGS, "--n-best", 6)["grasps"]
    same_grasps(got, expected)


# ---- units: --depth-scale -------------------------------------------------------------------


def test_depth_scale_reads_tenths_of_a_millimetre(files):
    tenths = write_png(files["dir"] / "tenths.png", files["mm"] * 10)
    from_tenths = grasps_of(tenths, files["rgb"], *CAMERA_FLAGS, "--depth-scale", 0.0001)
    from_mm = grasps_of(files["png"], files["rgb"], *CAMERA_FLAGS)
    assert [g["center"] for g in from_tenths["grasps"]] == [g["center"] for g in from_mm["grasps"]]
    check_grasps(from_tenths, 6, metric=True)


def test_depth_scale_applies_to_uint16_npy(files):
    np.save(files["npy"], files["mm"] * 10)
    check_grasps(grasps_of(files["npy"], "--depth-scale", 0.0001, "--n-best", 2), 2, metric=False)


REAL_FRAMES = Path(__file__).resolve().parents[2] / "third_party" / "real_frames" / "arc-parallel-jaw"


def test_a_real_arc_frame_in_tenths_of_a_millimetre_matches_the_python_module():
    gf = pytest.importorskip("graspfind_cpp")
    depth_png = REAL_FRAMES / "input-0.depth.png"
    k = np.loadtxt(REAL_FRAMES / "camera-0.intrinsics.txt")
    flags = [f"--fx={k[0, 0]}", f"--fy={k[1, 1]}", f"--cx={k[0, 2]}", f"--cy={k[1, 2]}"]
    out = grasps_of(depth_png, *flags, "--depth-scale", 0.0001)
    units = np.asarray(pytest.importorskip("PIL.Image").open(depth_png))
    camera = gf.Camera(fx=k[0, 0], fy=k[1, 1], cx=k[0, 2], cy=k[1, 2])
    same_grasps(out["grasps"], gf.find_grasp(units, camera=camera, depth_scale=0.0001))
    assert all(0.3 < g["depth"] < 1.5 for g in out["grasps"])  # metres, as a bin 0.7 m away is


# ---- bad input: exit status 2 and one line naming the file or option ------------------------


def test_missing_depth_file(files):
    missing = files["dir"] / "nothere.png"
    assert expect_bad_input(missing, names=str(missing)).endswith("no such file")


def test_missing_rgb_file(files):
    missing = files["dir"] / "nothere.png"
    expect_bad_input(files["png"], missing, names=str(missing))


def test_npy_of_the_wrong_dtype(files):
    np.save(files["npy"], files["mm"].astype(np.int64))
    line = expect_bad_input(files["npy"], names=str(files["npy"]))
    assert "unsupported dtype '<i8'" in line


def test_truncated_npy(files):
    np.save(files["npy"], files["mm"] / 1000.0)
    files["npy"].write_bytes(files["npy"].read_bytes()[:-10])
    assert "needs" in expect_bad_input(files["npy"], names=str(files["npy"]))


def test_three_dimensional_npy(files):
    np.save(files["npy"], np.zeros((4, 5, 3), np.float32))
    assert "not 2-D" in expect_bad_input(files["npy"], names=str(files["npy"]))


def test_eight_bit_png_depth(files):
    grey = write_png(files["dir"] / "grey.png", np.full((ROWS, COLS), 100, np.uint8))
    assert "8-bit" in expect_bad_input(grey, names=str(grey))


def test_truncated_png(files):
    data = files["png"].read_bytes()
    files["png"].write_bytes(data[: len(data) // 2])
    expect_bad_input(files["png"], names=str(files["png"]))  # libpng's own message stays quiet


def test_not_an_image(files):
    junk = files["dir"] / "junk.png"
    junk.write_text("not a png")
    expect_bad_input(junk, names=str(junk))


def test_rgb_of_another_size(files):
    small = write_png(files["dir"] / "small.png", files["rgb_array"][:80, :100])
    line = expect_bad_input(files["png"], small, names=str(small))
    assert "(80, 100)" in line and f"({ROWS}, {COLS})" in line


@pytest.mark.parametrize("scale", ["0", "-0.001", "nan"])
def test_bad_depth_scale(files, scale):
    assert "must be positive and finite" in expect_bad_input(files["png"], "--depth-scale", scale, names="depth_scale")


def test_depth_scale_for_float_depth(files):
    tiff = write_float_tiff(files["dir"] / "depth.tiff", files["mm"] / 1000.0)
    line = expect_bad_input(tiff, "--depth-scale", 0.001, names=str(tiff))
    assert "depth_scale applies only to 16-bit integer depth" in line


def test_float_depth_in_millimetres(files):
    np.save(files["npy"], files["mm"].astype(np.float32))
    line = expect_bad_input(files["npy"], names="depth")
    assert "implausible for metres" in line and "depth_scale" in line


def test_n_best_zero(files):
    expect_bad_input(files["png"], "--n-best", 0, names="--n-best")


def test_only_some_camera_flags(files):
    assert "--cy" in expect_bad_input(files["png"], "--fx", 500, "--fy", 500, "--cx", 99.5, names="camera")


def test_bad_camera_values(files):
    expect_bad_input(files["png"], "--fx", -1, "--fy", 500, "--cx", 99.5, "--cy", 79.5, names="fx")


def test_bad_camera_file(files):
    camera = files["dir"] / "camera.json"
    camera.write_text(json.dumps({"fx": 500, "fy": 500, "cx": 99.5}))
    assert "cy is missing" in expect_bad_input(files["png"], "--camera", camera, names=str(camera))


def test_unknown_config_key(files):
    config = files["dir"] / "config.json"
    config.write_text(json.dumps({"edge_treshold": 0.02}))
    assert "edge_treshold" in expect_bad_input(files["png"], "--config", config, names=str(config))


def test_camera_file_and_flags_together(files):
    expect_bad_input(files["png"], "--camera", "c.json", "--fx", 500, names="--camera")


def test_command_line_parse_errors():
    expect_bad_input(names="depth")
    expect_bad_input("a.png", "--n-best", "many", names="--n-best")
    expect_bad_input("a.png", "--no-such-option", names="--no-such-option")


# ---- the pixel budget and out of memory (issue 17; the hostile files: test_hostile_files.py) -----


def png_declaring(width, height, body=b""):
    """A 16-bit grey PNG signature and IHDR declaring width x height, then `body` (CRCs left 0)."""
    ihdr = struct.pack(">II", width, height) + bytes([16, 0, 0, 0, 0])
    return b"\x89PNG\r\n\x1a\n" + struct.pack(">I", 13) + b"IHDR" + ihdr + b"\0\0\0\0" + body


def test_a_file_over_the_pixel_budget_names_its_size_and_the_budget(tmp_path):
    bomb = tmp_path / "bomb.png"
    bomb.write_bytes(png_declaring(20000, 20000, bytes(100)))
    line = expect_bad_input(bomb, names=str(bomb))
    assert "declares 20000 x 20000 = 400000000 pixels, over the pixel budget of 50000000" in line


def test_max_pixels_sets_the_budget(files):
    assert grasps_of(files["png"], "--max-pixels", ROWS * COLS)["rows"] == ROWS
    line = expect_bad_input(files["png"], "--max-pixels", ROWS * COLS - 1, names=str(files["png"]))
    assert f"over the pixel budget of {ROWS * COLS - 1}" in line
    expect_bad_input(files["png"], "--max-pixels", 0, names="--max-pixels")


def run_with_address_space(limit_mib, *args):
    """The CLI under RLIMIT_AS = limit_mib, set in a Python wrapper that then execs it. One malloc
    arena, so that the address space the CLI reserves does not depend on its threads' timing."""
    code = (
        "import os, resource, sys; limit = int(sys.argv[1]) << 20; "
        "resource.setrlimit(resource.RLIMIT_AS, (limit, limit)); os.execv(sys.argv[2], sys.argv[2:])"
    )
    env = {**os.environ, "MALLOC_ARENA_MAX": "1"}
    command = [sys.executable, "-c", code, str(limit_mib), CLI, *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=60, env=env)


def test_running_out_of_memory_is_exit_status_3_with_one_line(tmp_path):
    # The least address space (to 4 MiB) in which the CLI loads and runs a tiny frame, found by
    # bisection, then a legal 3000 x 3000 frame (36 MB, about 300 MB of working planes) with 64 MiB
    # more: it cannot fit, whatever the libraries' own size on this machine.
    tiny, big = tmp_path / "tiny.npy", tmp_path / "big.npy"
    np.save(tiny, np.full((8, 8), 0.6, np.float32))
    np.save(big, np.full((3000, 3000), 0.6, np.float32))
    low, high = 16, 4096  # MiB: fails, runs
    if run_with_address_space(high, tiny).returncode != 0:
        pytest.skip("graspfind_cli does not run in 4 GiB of address space (a sanitizer's shadow memory?)")
    while high - low > 4:
        mid = (low + high) // 2
        low, high = (low, mid) if run_with_address_space(mid, tiny).returncode == 0 else (mid, high)
    result = run_with_address_space(high + 64, big)
    assert result.returncode == 3, (high, result.returncode, result.stderr)
    assert result.stderr.startswith("graspfind_cli: out of memory"), result.stderr
    assert len(result.stderr.splitlines()) == 1, result.stderr


# ---- many frames: a folder or a glob, one JSON line a frame (JSONL) -----------------------------


def shifted(files, k):
    """The scene moved k pixels right: depth in mm and RGB, so each frame's grasps differ."""
    return np.roll(files["mm"], k, axis=1), np.roll(files["rgb_array"], k, axis=1)


@pytest.fixture
def folders(files):
    """frames/depth/f0..f3.png and frames/rgb/f0..f3.png (the same stems), and the same four
    frames beside each other as frames/mixed/fK.depth.png with fK.color.png."""
    root = files["dir"] / "frames"
    for sub in ("depth", "rgb", "mixed"):
        (root / sub).mkdir(parents=True)
    for k in range(4):
        mm, rgb = shifted(files, 3 * k)
        write_png(root / "depth" / f"f{k}.png", mm)
        write_png(root / "rgb" / f"f{k}.png", rgb)
        write_png(root / "mixed" / f"f{k}.depth.png", mm)
        write_png(root / "mixed" / f"f{k}.color.png", rgb)
    return root


def json_lines(*args, status=0):
    result = run(*args)
    assert result.returncode == status, result.stderr
    return [json.loads(line) for line in result.stdout.splitlines()], result.stderr


def test_a_folder_gives_one_line_a_frame_in_name_order_each_as_for_one_frame(folders):
    lines, stderr = json_lines(folders / "depth", folders / "rgb", *CAMERA_FLAGS)
    assert stderr == ""
    assert [line["source"]["depth"] for line in lines] == [str(folders / "depth" / f"f{k}.png") for k in range(4)]
    for k, line in enumerate(lines):
        alone = grasps_of(folders / "depth" / f"f{k}.png", folders / "rgb" / f"f{k}.png", *CAMERA_FLAGS)
        assert line == alone
    assert len({json.dumps(line["grasps"]) for line in lines}) == 4, "the frames must differ"


def test_two_threads_write_the_same_lines_as_one(folders):
    one = run(folders / "depth", folders / "rgb", "--threads", 1)
    two = run(folders / "depth", folders / "rgb", "--threads", 2)
    assert one.returncode == two.returncode == 0
    assert one.stdout == two.stdout and len(one.stdout.splitlines()) == 4


def test_an_rgb_glob_pairs_by_the_texts_under_the_stars(folders):
    mixed = folders / "mixed"
    lines, _ = json_lines(mixed / "*.depth.png", mixed / "*.color.png", "--threads", 2)
    assert [(line["source"]["depth"], line["source"]["rgb"]) for line in lines] == [
        (str(mixed / f"f{k}.depth.png"), str(mixed / f"f{k}.color.png")) for k in range(4)
    ]
    by_folder, _ = json_lines(folders / "depth", folders / "rgb")
    assert [line["grasps"] for line in lines] == [line["grasps"] for line in by_folder]


def test_a_depth_glob_without_rgb_reads_depth_alone(folders):
    lines, _ = json_lines(folders / "mixed" / "f[02].depth.png")
    assert [line["source"] for line in lines] == [
        {"depth": str(folders / "mixed" / f"f{k}.depth.png"), "rgb": None, "n_best": 6} for k in (0, 2)
    ]
    assert all(line["grasps"] for line in lines)


def test_a_bad_file_in_a_folder_is_one_stderr_line_an_error_line_and_exit_2(folders):
    (folders / "depth" / "f1.png").write_bytes(b"\x89PNG\r\n\x1a\n")  # truncated
    (folders / "depth" / "notes.txt").write_text("not a frame")  # not listed: no depth extension
    lines, stderr = json_lines(folders / "depth", "--threads", 2, status=2)
    assert len(lines) == 4
    bad = str(folders / "depth" / "f1.png")
    assert stderr.count("\n") == 1 and stderr.startswith(f"graspfind_cli: {bad}: "), stderr
    assert lines[1]["source"]["depth"] == bad and lines[1]["error"] == stderr.strip()[len("graspfind_cli: ") :]
    assert "grasps" not in lines[1]
    assert all(lines[k]["grasps"] and "error" not in lines[k] for k in (0, 2, 3))


def test_a_frame_without_an_rgb_partner_is_an_error_line(folders):
    (folders / "rgb" / "f2.png").unlink()
    lines, stderr = json_lines(folders / "depth", folders / "rgb", status=2)
    partnerless = str(folders / "depth" / "f2.png")
    assert lines[2]["error"] == f"{partnerless}: no RGB partner in {folders / 'rgb'}"
    assert stderr.splitlines() == [f"graspfind_cli: {lines[2]['error']}"]
    assert [bool(line.get("grasps")) for line in lines] == [True, True, False, True]


def test_json_option_writes_the_lines_to_a_file(folders):
    out = folders / "grasps.jsonl"
    result = run(folders / "depth", folders / "rgb", "--json", out, "--threads", 2)
    assert result.returncode == 0, result.stderr
    assert result.stdout == f"4 frames written to {out} (0 with errors)\n"
    assert out.read_text() == run(folders / "depth", folders / "rgb").stdout


def test_an_empty_folder(tmp_path):
    expect_bad_input(tmp_path, names=f"{tmp_path}: no depth files in the folder")


def test_a_glob_that_matches_nothing(tmp_path):
    expect_bad_input(tmp_path / "*.png", names=f"{tmp_path / '*.png'}: no depth files match")


@pytest.mark.parametrize("threads", [0, 257])
def test_threads_out_of_range(folders, threads):
    expect_bad_input(
        folders / "depth", "--threads", threads, names=f"--threads: must be between 1 and 256, got {threads}"
    )


def test_overlay_with_a_folder(folders):
    expect_bad_input(folders / "depth", "--overlay", folders / "o.png", names="--overlay: draws one frame")


def test_an_rgb_file_with_a_folder_of_depth(folders):
    expect_bad_input(folders / "depth", folders / "rgb" / "f0.png", names="rgb: ")


def test_an_rgb_glob_with_other_wildcards_than_stars(folders):
    mixed = folders / "mixed"
    expect_bad_input(mixed / "f?.depth.png", mixed / "f?.color.png", names="'*' wildcards only")


# ---- --explain --------------------------------------------------------------------------------


def test_explain_adds_the_explanation_and_prints_its_summary(files):
    gf = pytest.importorskip("graspfind_cpp")
    result = run(files["png"], files["rgb"], *CAMERA_FLAGS, "--explain")
    assert result.returncode == 0, result.stderr
    explanation = json.loads(result.stdout)["explanation"]
    camera = gf.Camera(fx=CAMERA["fx"], fy=CAMERA["fy"], cx=CAMERA["cx"], cy=CAMERA["cy"])
    grasps, expected = gf.find_grasp_explained(files["mm"] / 1000.0, files["rgb_array"], camera=camera)
    assert explanation["search"] == expected.search and explanation["search"]["candidates"] > 0
    assert explanation["grasps"] == len(grasps) == expected.grasps > 0
    assert explanation["objects"] == expected.objects == 2
    assert explanation["pixels"] == explanation["valid_pixels"] == ROWS * COLS
    assert explanation["thresholds"] == {
        "edge_threshold": expected.edge_threshold,
        "flatness_tolerance_m": expected.flatness_tolerance_m,
        "foreground_min_height_m": expected.foreground_min_height_m,
    }
    assert explanation["noise"]["sigma_1m"] == expected.noise.sigma_1m
    assert explanation["emptied_by"] is None
    assert explanation["summary"] == expected.summary()
    assert result.stderr == expected.summary() + "\n"


def test_without_explain_there_is_no_explanation(files):
    assert "explanation" not in grasps_of(files["png"])


def test_explain_names_the_stage_that_emptied_a_frame_of_holes(files):
    holes = write_png(files["dir"] / "holes.png", np.zeros((ROWS, COLS), np.uint16))
    result = run(holes, "--explain")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["grasps"] == [] and out["explanation"]["emptied_by"] == "depth"
    assert out["explanation"]["valid_pixels"] == 0
    assert "(emptied by the depth stage)" in result.stderr


def test_explain_in_a_folder_run_is_in_every_line(folders):
    lines, stderr = json_lines(folders / "depth", "--explain", "--threads", 2)
    assert stderr == ""
    assert all(line["explanation"]["grasps"] == len(line["grasps"]) > 0 for line in lines)
