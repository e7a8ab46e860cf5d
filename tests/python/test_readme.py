"""The README's Python and CLI examples, read out of README.md and run as written."""

import re
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def blocks(language):
    found = re.findall(rf"```{language}\n(.*?)```", README.read_text(), re.S)
    assert found, f"README.md has no {language} example"
    return found


def test_python_example_finds_six_grasps():
    pytest.importorskip("graspfind_cpp")
    namespace = {}
    exec(compile(blocks("python")[0], "README.md", "exec"), namespace)
    grasps = namespace["grasps"]
    assert len(grasps) == 6
    assert all(g.pose is not None for g in grasps)


def test_cli_example_writes_the_json_and_the_overlay(tmp_path):
    cli = shutil.which("graspfind_cli")
    if cli is None:
        pytest.skip("graspfind_cli is not on PATH (pip install . puts it there)")
    from graspfind.draw import write_png
    from graspfind.sim import Scene

    with Scene(seed=0) as scene:
        frame = scene.render("qhigh")
    write_png(tmp_path / "depth.png", np.round(frame.depth * 1000).astype(np.uint16))
    write_png(tmp_path / "rgb.png", frame.rgb)
    (line,) = [ln for b in blocks("sh") for ln in b.splitlines() if ln.startswith("graspfind_cli")]
    subprocess.run(shlex.split(line), cwd=tmp_path, check=True, capture_output=True, timeout=60)
    assert (tmp_path / "grasps.json").stat().st_size > 0
    assert (tmp_path / "overlay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
