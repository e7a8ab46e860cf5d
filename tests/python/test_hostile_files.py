"""Hostile files (issue 17): every file of bench/hostile_files.py (bombs, truncated files, wrong
bit depths, corrupt headers, sizes inside the budget with almost no data) is under 1 MB and keeps
graspfind_cli under 200 MB of resident memory; each bad one gives exit status 2 and one stderr
line naming the file and what is wrong, each valid one exit status 0. The peak is GNU time's
ru_maxrss of the CLI's own process; the seconds are printed, never asserted (bench/hostile_files.py
prints the table, with the 2 s target).
"""

import importlib.util
import json
from pathlib import Path

import pytest

spec = importlib.util.spec_from_file_location("hostile_files", Path(__file__).parents[2] / "bench" / "hostile_files.py")
hostile = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hostile)

CLI = hostile.find_cli()
if CLI is None:
    pytest.skip("graspfind_cli not found: pip install . or set GRASPFIND_CLI", allow_module_level=True)

FILES = hostile.hostile_files()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hostile")
    hostile.write_hostile_files(folder)
    return folder


def test_every_bad_file_has_its_expected_message():
    bad = {name for name, (_, expect) in FILES.items() if expect == 2}
    assert bad == set(hostile.MESSAGES)


@pytest.mark.parametrize("name", sorted(FILES))
def test_a_hostile_file_under_1_mb_keeps_the_cli_under_200_mb_with_one_line(folder, name):
    path = folder / name
    expect = FILES[name][1]
    assert path.stat().st_size < 1_000_000
    result, peak_mb, seconds = hostile.run_measured(CLI, path)
    print(f"{name}: exit {result.returncode}, peak {peak_mb:.1f} MB, {seconds:.2f} s")
    assert peak_mb < 200, peak_mb
    assert result.returncode == expect, result.stderr
    if expect == 0:
        assert json.loads(result.stdout)["schema"], result.stdout
        return
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"graspfind_cli: {path}: "), lines[0]
    assert hostile.MESSAGES[name] in lines[0], lines[0]
    assert result.stdout == ""


def test_the_full_20000_x_20000_png_of_zeros_is_refused_before_decoding(tmp_path):
    # The 777 KB file itself (the table's version is its header alone).
    path = tmp_path / "bomb.png"
    path.write_bytes(hostile.zeros_png(20000, 20000))
    assert path.stat().st_size < 1_000_000
    result, peak_mb, _ = hostile.run_measured(CLI, path)
    assert (result.returncode, len(result.stderr.splitlines())) == (2, 1), result.stderr
    assert "over the pixel budget of 50000000" in result.stderr
    assert peak_mb < 200


def test_a_large_rgb_inside_the_bomb_rule_keeps_the_cli_under_200_mb(folder, tmp_path):
    # 19.2 megapixels of one colour, just inside the rule's 112 MiB (6 bytes a pixel: OpenCV's BGR
    # and the RGB copy), decoded before its size is found not to match the 120 x 160 depth.
    cv2 = pytest.importorskip("cv2")
    import numpy as np

    rgb = tmp_path / "rgb.jpg"
    cv2.imwrite(str(rgb), np.full((4000, 4800, 3), 128, np.uint8), [cv2.IMWRITE_JPEG_QUALITY, 50])
    assert rgb.stat().st_size < 1_000_000
    result, peak_mb, _ = hostile.run_measured(CLI, folder / "valid_box.tiff", rgb)
    assert result.returncode == 2 and "rgb shape (4000, 4800) does not match depth" in result.stderr, result.stderr
    assert peak_mb < 200, peak_mb
