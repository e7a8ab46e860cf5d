"""Peak memory (issue 17): one find_grasp call, and one graspfind_cli run on a file, stay inside
the bound README "Peak memory" states and the Workspace's planes justify (bench/peak_memory.py
measures the cases, each in a fresh process, and prints the figures).
"""

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"


def bench_module(name):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


peak = bench_module("peak_memory")


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """The frames, made once (a sensor model takes seconds at 4K) and read by every child."""
    return tmp_path_factory.mktemp("frames")


@pytest.mark.parametrize("size, dtype, with_rgb, sensor", peak.find_grasp_cases())
def test_a_find_grasp_call_grows_the_process_by_at_most_the_stated_bytes_a_pixel(frames, size, dtype, with_rgb, sensor):
    report = peak.measure_find_grasp(frames, size, dtype, with_rgb, sensor)
    growth, bound = report["growth_bytes"], peak.find_grasp_bound(report, dtype)
    print(f"{size} {dtype} rgb={with_rgb} {sensor}: {growth / report['pixels']:.1f} bytes a pixel, {report['method']}")
    assert report["grasps"] > 0, report  # the frame was searched, not refused
    assert growth <= bound, (growth / peak.MIB, bound / peak.MIB)
    if size == "4K" and sensor == peak.NOISY:
        # Holes and noise: the frame needs the conditioned copy, the smoothing's two planes and the
        # object regions' state plane (13 of the 25 bytes a pixel the bound counts, each touched
        # whole), so a measurement that missed the call would fail here.
        assert growth > 12 * report["pixels"], growth / report["pixels"]


@pytest.fixture(scope="module")
def cli_rest(frames):
    cli = peak.find_cli()
    if cli is None:
        pytest.skip("graspfind_cli not found: pip install . or set GRASPFIND_CLI")
    return cli, peak.cli_rest_mib(cli, frames)


@pytest.mark.parametrize("size, dtype, sensor", peak.cli_cases())
def test_graspfind_cli_on_a_file_grows_by_at_most_the_stated_bytes_a_pixel(frames, cli_rest, size, dtype, sensor):
    cli, rest_mib = cli_rest
    path, growth, status, stderr = peak.measure_cli(cli, frames, size, dtype, sensor, rest_mib)
    assert status == 0, stderr
    assert growth <= peak.cli_bound(size), (path.name, growth / peak.MIB)
