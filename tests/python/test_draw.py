"""One overlay: graspfind.draw and graspfind_cli --overlay draw the same picture (cpp/io's
draw_grasps), the jaws show on objects of every colour, and the grasps are numbered by rank."""

import json
import shutil
import struct
import subprocess
import zlib

import numpy as np
import pytest

gf = pytest.importorskip("graspfind_cpp")
from graspfind.draw import depth_picture, draw_grasps, stages_picture  # noqa: E402

CAMERA = gf.Camera(fx=500.0, fy=500.0, cx=79.5, cy=59.5)


def block_scene(colour):
    depth = np.full((120, 160), 0.6, np.float32)
    rgb = np.full((120, 160, 3), 90, np.uint8)
    depth[40:80, 60:100] = 0.55
    rgb[40:80, 60:100] = colour
    return depth, rgb


def jaw_pixels(image, grasp):
    """The pixels within 2 px of the first jaw's segment (through p1, across the closing line)."""
    p1, p2 = np.asarray(grasp.p1, float), np.asarray(grasp.p2, float)
    close = (p2 - p1) / np.linalg.norm(p2 - p1)
    vv, uu = np.mgrid[: image.shape[0], : image.shape[1]]
    offset = np.stack([uu - p1[0], vv - p1[1]], axis=-1)
    along_jaw = np.abs(offset @ np.array([-close[1], close[0]]))
    across = np.abs(offset @ close)
    return image[(across <= 2) & (along_jaw <= 0.2 * grasp.width_px)]


@pytest.mark.parametrize(
    "colour",
    [(255, 0, 0), (200, 30, 30), (128, 0, 0), (255, 128, 0), (255, 255, 0), (0, 160, 0), (40, 40, 220),
     (255, 255, 255), (0, 0, 0), (128, 128, 128)],
)  # fmt: skip
def test_a_jaw_differs_from_its_block_whatever_the_colour(colour):
    depth, rgb = block_scene(colour)
    (g,) = gf.find_grasp(depth, rgb, camera=CAMERA, n_best=1, config=gf.Config(object_test=gf.ObjectTest.foreground))
    drawn = jaw_pixels(draw_grasps(rgb, [g]), g).astype(int)
    distance = np.abs(drawn - np.array(colour)).max(axis=1)
    assert (distance >= 128).sum() >= 10, f"the jaw hardly shows on {colour}"


def test_a_jaw_over_a_red_block_is_not_only_red():
    depth, rgb = block_scene((255, 0, 0))
    (g,) = gf.find_grasp(depth, rgb, camera=CAMERA, n_best=1)
    drawn = jaw_pixels(draw_grasps(rgb, [g]), g)
    assert len(drawn) > 20
    assert (drawn != np.array([255, 0, 0], np.uint8)).any(axis=1).mean() > 0.3


def test_the_grasps_are_numbered_by_rank():
    depth, rgb = block_scene((255, 128, 0))
    grasps = gf.find_grasp(depth, rgb, camera=CAMERA, n_best=2)
    plain, numbered = draw_grasps(rgb, grasps, numbered=False), draw_grasps(rgb, grasps)
    for g in grasps:  # each label sits 9 px outside the first contact, away from the second
        p1, p2 = np.asarray(g.p1, float), np.asarray(g.p2, float)
        u, v = np.rint(p1 - 9 * (p2 - p1) / np.linalg.norm(p2 - p1)).astype(int)
        box = (slice(v - 4, v + 5), slice(u - 4, u + 5))
        assert (numbered[box] != plain[box]).any()
    assert (plain == draw_grasps(rgb, grasps, numbered=False)).all()


def test_draw_takes_grey_and_rejects_other_images():
    depth, _ = block_scene((255, 0, 0))
    grasps = gf.find_grasp(depth, camera=CAMERA, n_best=1)
    assert draw_grasps(np.zeros((120, 160), np.uint8), grasps).shape == (120, 160, 3)
    with pytest.raises(ValueError, match=r"image: expected an \(H, W, 3\) or \(H, W\) uint8 array"):
        draw_grasps(np.zeros((120, 160, 3), np.float32), grasps)


def test_depth_picture_is_near_bright_far_dark_and_black_without_reading():
    depth = np.array([[0.55, 0.6, 0.0]], np.float64)
    picture = depth_picture(depth)
    assert picture.shape == (1, 3, 3) and picture.dtype == np.uint8
    assert picture[0, 0, 0] > picture[0, 1, 0] > 0 and picture[0, 2, 0] == 0


def explanation_strip(picture, explanation):
    """The bottom of a stages picture, and the text panel of the explanation it should show."""
    text = gf.text_panel(explanation.summary().splitlines(), picture.shape[1])
    return picture[picture.shape[0] - text.shape[0] :, : text.shape[1]], text


def test_stages_picture_shows_the_four_panels_and_the_frame_explanation():
    depth, rgb = block_scene((255, 128, 0))
    picture = stages_picture(depth, rgb, CAMERA)
    grasps, explanation = gf.find_grasp_explained(depth, rgb, camera=CAMERA)
    assert grasps and picture.dtype == np.uint8
    strip, text = explanation_strip(picture, explanation)
    np.testing.assert_array_equal(strip, text)
    panels = picture[: picture.shape[0] - text.shape[0] - 4]
    half = (panels.shape[0] - 4) // 2
    best = panels[half + 4 :, (panels.shape[1] - 4) // 2 + 4 :]  # the fourth panel: the n_best grasps, red jaws
    assert ((best[..., 0] == 255) & (best[..., 1] == 0)).sum() > 20


def test_stages_picture_of_an_empty_result_names_the_stage_that_emptied_it():
    depth = np.full((120, 160), 0.6, np.float32)  # a bare table: no edge
    picture = stages_picture(depth, None, CAMERA)
    grasps, explanation = gf.find_grasp_explained(depth, None, camera=CAMERA)
    assert not grasps and explanation.emptied_by == "edges"
    assert "emptied by the edges stage" in explanation.summary()
    strip, text = explanation_strip(picture, explanation)
    np.testing.assert_array_equal(strip, text)


def test_text_panel_wraps_to_its_width_and_names_a_bad_width():
    short = gf.text_panel(["noise: 1.2 mm"], 320)
    long = gf.text_panel(["search: 12 candidates; rejected: " + "antipodal 40; " * 12], 320)
    assert short.shape[1] == long.shape[1] == 320 and long.shape[0] > 2 * short.shape[0]
    inked = long.min(axis=2) < 128
    assert inked.any() and not inked[:, -4:].any()  # nothing runs past the right margin
    blank = gf.text_panel([], 320)
    assert blank.shape == short.shape and (blank == 255).all()  # one empty row
    with pytest.raises(ValueError, match="width"):
        gf.text_panel(["x"], 10)


def test_python_draws_exactly_what_the_cli_draws(tmp_path):
    cli = shutil.which("graspfind_cli")
    if cli is None:
        pytest.skip("graspfind_cli is not on PATH (pip install . puts it there)")
    depth, _ = block_scene((0, 0, 0))
    np.save(tmp_path / "depth.npy", depth)  # no RGB: the overlay is drawn over the depth picture
    flags = ["--fx", CAMERA.fx, "--fy", CAMERA.fy, "--cx", CAMERA.cx, "--cy", CAMERA.cy]
    args = [cli, tmp_path / "depth.npy", *flags, "--n-best", 3, "--overlay", tmp_path / "cli.png"]
    result = subprocess.run(list(map(str, args)), capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    grasps = gf.find_grasp(depth, camera=CAMERA, n_best=3)
    assert len(json.loads(result.stdout)["grasps"]) == len(grasps) >= 2
    expected = draw_grasps(depth_picture(depth), grasps)
    np.testing.assert_array_equal(read_rgb_png(tmp_path / "cli.png"), expected)


def read_rgb_png(path):
    """An 8-bit RGB PNG's pixels (the PNG specification's five row filters), to compare pictures
    written by OpenCV with numpy arrays."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    at, idat, header = 8, b"", None
    while at < len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        kind, body = data[at + 4 : at + 8], data[at + 8 : at + 8 + length]
        header = body if kind == b"IHDR" else header
        idat += body if kind == b"IDAT" else b""
        at += 12 + length
    width, height, bits, colour_type = struct.unpack(">IIBB", header[:10])
    assert (bits, colour_type) == (8, 2), "8-bit RGB only"
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + width * 3)
    out = np.zeros((height, width * 3), np.int32)
    for r in range(height):
        kind, row = raw[r, 0], raw[r, 1:].astype(np.int32)
        up = out[r - 1] if r else np.zeros(width * 3, np.int32)
        if kind in (0, 2):
            out[r] = (row + (up if kind == 2 else 0)) % 256
            continue
        for c in range(width * 3):
            left = out[r, c - 3] if c >= 3 else 0
            corner = up[c - 3] if c >= 3 else 0
            if kind == 1:
                pred = left
            elif kind == 3:
                pred = (left + up[c]) // 2
            else:  # Paeth
                p = left + up[c] - corner
                pa, pb, pc = abs(p - left), abs(p - up[c]), abs(p - corner)
                pred = left if pa <= pb and pa <= pc else (up[c] if pb <= pc else corner)
            out[r, c] = (row[c] + pred) % 256
    return out.reshape(height, width, 3).astype(np.uint8)
