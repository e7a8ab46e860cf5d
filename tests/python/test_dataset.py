"""python -m graspfind dataset: rows in the documented Parquet schema, consistent with the scene and
its trials; whole shards kept on a rerun, truncated ones redone; folders of another schema or config,
bad options and an unreachable Ray refused with one line. Small frames and few scenes, on the
session's one Ray (conftest.ray_address)."""

import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from graspfind.dataset import (
    SCHEMA,
    VERSION_KEY,
    DatasetConfig,
    build_dataset,
    images,
    read_dataset,
    shard_path,
)
from graspfind.sim import TRIAL_REASONS, grasp_pose_to_world
from graspfind.trials import scene_spec

README = Path(__file__).resolve().parents[2] / "README.md"
SMALL = dict(kinds=("ur5", "cylinders", "mixed"), n_best=2, shard_size=2, width=160, height=120)
SMALL_ARGS = ["--kinds", "ur5,cylinders,mixed", "--shard-size", "2", "--width", "160", "--height", "120"]
N_SCENES = 3


@pytest.fixture(scope="module")
def built(ray_address, tmp_path_factory):
    """A folder of 3 scenes in 2 shards, and the summary of the run that wrote it."""
    out = tmp_path_factory.mktemp("dataset")
    return out, build_dataset(out, N_SCENES, DatasetConfig(**SMALL), workers=2)


def copy_of(built, tmp_path):
    shutil.copytree(built[0], tmp_path / "copy")
    return tmp_path / "copy"


def run_cli(argv, capsys):
    from graspfind.__main__ import main

    status = main(["dataset", *argv])
    return status, capsys.readouterr()


def test_shards_read_back_into_the_documented_schema(built):
    out, summary = built
    assert summary["written"] == [0, 1] and sorted(p.name for p in out.iterdir()) == [
        "shard-000000.parquet",
        "shard-000001.parquet",
    ]
    for k in (0, 1):
        assert pq.read_schema(shard_path(out, k)).remove_metadata() == SCHEMA
    table = read_dataset(out)
    assert table.column("scene_index").to_pylist() == [0, 1, 2]
    assert table.column("kind").to_pylist() == ["ur5", "cylinders", "mixed"]


def documented_columns():
    """The first cell of every row of the README's dataset schema table, e.g. `grasps.reason`."""
    text = README.read_text()
    section = text[text.index("### The dataset's schema") :]
    section = section[: section.index("\n## ")]
    return set(re.findall(r"^\| `([a-z_.0-9]+)` \|", section, re.M))


def schema_columns():
    names = set()
    for field in SCHEMA:
        names.add(field.name)
        inner = field.type.value_type if pa.types.is_list(field.type) else field.type
        if pa.types.is_struct(inner):
            names.update(f"{field.name}.{sub.name}" for sub in inner)
    return names


def test_readme_documents_every_column_of_the_schema():
    assert documented_columns() == schema_columns()


def test_a_row_holds_the_scene_its_camera_images_and_every_trial(built):
    rows = read_dataset(built[0]).to_pylist()
    for row in rows:
        spec = scene_spec(row["scene_index"], 0, SMALL["kinds"])
        assert (row["kind"], row["seed"], row["use_rgb"]) == (spec.kind, spec.seed, spec.use_rgb)
        depth, rgb, segmentation = images(row)
        assert depth.shape == (120, 160) and rgb.shape == (120, 160, 3) and segmentation.shape == (120, 160)
        assert np.nanmin(depth) > 0 and rgb.max() > rgb.min()
        body_ids = {obj["body_id"] for obj in row["objects"]}
        assert body_ids <= set(np.unique(segmentation).tolist())
        camera_pose = np.reshape(row["camera"]["pose_world"], (4, 4))
        assert row["grasps"], row["scene_index"]
        for rank, grasp in enumerate(row["grasps"]):
            assert grasp["rank"] == rank
            assert grasp["reason"] in TRIAL_REASONS
            assert grasp["success"] == (grasp["reason"] == "held")
            pose_camera = np.reshape(grasp["pose_camera"], (4, 4))
            assert np.reshape(grasp["pose_world"], (4, 4)) == pytest.approx(
                grasp_pose_to_world(camera_pose, pose_camera)
            )
            if grasp["success"]:
                assert grasp["lifted_body_id"] in body_ids


def test_a_rerun_keeps_every_whole_shard(built, tmp_path):
    out = copy_of(built, tmp_path)
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    summary = build_dataset(out, N_SCENES, DatasetConfig(**SMALL), workers=2)
    assert summary["written"] == [] and summary["kept"] == [0, 1] and summary["redone"] == []
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_a_truncated_shard_is_redone_to_the_same_rows(built, tmp_path):
    out = copy_of(built, tmp_path)
    path = shard_path(out, 1)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    summary = build_dataset(out, N_SCENES, DatasetConfig(**SMALL), workers=2)
    assert summary["redone"] == [1] and summary["written"] == [1] and summary["kept"] == [0]
    assert read_dataset(out).equals(read_dataset(built[0]))


def test_more_scenes_extend_the_set_and_redo_only_the_short_last_shard(built, tmp_path):
    out = copy_of(built, tmp_path)
    summary = build_dataset(out, 4, DatasetConfig(**SMALL))  # workers: the session's CPUs
    assert summary["kept"] == [0] and summary["redone"] == [1] and summary["written"] == [1]
    table = read_dataset(out)
    assert table.column("scene_index").to_pylist() == [0, 1, 2, 3]
    assert table.slice(0, 3).equals(read_dataset(built[0]))


def test_a_folder_of_another_config_is_refused_naming_the_difference(built, tmp_path, capsys):
    out = copy_of(built, tmp_path)
    status, printed = run_cli(["--scenes", "3", "--out", str(out), *SMALL_ARGS, "--n-best", "3"], capsys)
    assert status == 2
    assert printed.err.count("\n") == 1
    assert "another dataset config" in printed.err and "n_best 2 there, 3 here" in printed.err
    assert "--overwrite" in printed.err


def test_a_folder_of_another_schema_version_is_refused_unless_overwrite(built, tmp_path, capsys):
    out = copy_of(built, tmp_path)
    table = pq.read_table(shard_path(out, 0))
    older = {**table.schema.metadata, VERSION_KEY: b"0"}
    pq.write_table(table.replace_schema_metadata(older), shard_path(out, 0))
    argv = ["--scenes", "3", "--out", str(out), *SMALL_ARGS, "--n-best", "2"]
    status, printed = run_cli(argv, capsys)
    assert status == 2
    assert printed.err.count("\n") == 1 and "schema version 0" in printed.err and "--overwrite" in printed.err
    status, printed = run_cli([*argv, "--overwrite"], capsys)
    assert status == 0, printed.err
    assert read_dataset(out).equals(read_dataset(built[0]))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--kinds", "ur5,cubes"], "kinds: unknown scene kind 'cubes'"),
        (["--kinds", ","], "kinds: expected at least one"),
        (["--shard-size", "0"], "shard_size: expected at least 1, got 0"),
        (["--n-best", "0"], "n_best: expected at least 1, got 0"),
        (["--width", "8"], "width: expected 16 to 4096 pixels, got 8"),
        (["--q", "qnowhere"], "q: unknown configuration 'qnowhere'"),
        (["--scenes", "0"], "scenes: expected at least 1, got 0"),
        (["--workers", "0"], "workers: expected at least 1, got 0"),
        (["--ray-address", "127.0.0.1:port"], "ray-address '127.0.0.1:port': expected HOST:PORT"),
    ],
)
def test_bad_options_are_refused_with_one_line_naming_them(tmp_path, capsys, argv, message):
    status, printed = run_cli(["--scenes", "2", "--out", str(tmp_path / "d"), *argv], capsys)
    assert status == 2
    assert printed.err.count("\n") == 1 and message in printed.err


def test_an_out_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    status, printed = run_cli(["--scenes", "2", "--out", str(tmp_path / "file")], capsys)
    assert status == 2 and f"out: {tmp_path / 'file'} is not a folder" in printed.err


def own_lines(stderr):
    """stderr's lines without pybullet's import banner, which python -m graspfind prints as it
    builds its parser (evaluate's --sensor choices come from graspfind.sim)."""
    return [line for line in stderr.splitlines() if not line.startswith("pybullet build time:")]


def free_loopback_port():
    """A loopback port that nothing listens on (bound, read and released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("command", [["dataset", "--scenes", "2", "--out", "{tmp}/d"], ["evaluate", "--scenes", "2"]])
def test_an_unreachable_ray_address_is_one_line_naming_it_not_a_hang(tmp_path, command):
    address = f"127.0.0.1:{free_loopback_port()}"
    command = [arg.format(tmp=tmp_path) for arg in command]
    run = subprocess.run(
        [sys.executable, "-m", "graspfind", *command, "--ray-address", address],
        capture_output=True,
        text=True,
        timeout=120,  # ray.init alone would retry for minutes
        check=False,
    )
    assert run.returncode == 2
    lines = own_lines(run.stderr)
    assert len(lines) == 1 and lines[0].startswith(f"{command[0]}: ray-address {address}: cannot reach it"), run.stderr


def test_a_run_killed_at_a_random_moment_and_resumed_gives_the_rows_of_an_uninterrupted_one(ray_address, tmp_path):
    """The killed run is a subprocess on the session's Ray, SIGKILLed a random moment (seeded by
    GRASPFIND_KILL_SEED, default 0) after its first shard is written; the resumed and the
    uninterrupted runs are this process's."""
    import os
    import random
    import signal
    import time

    config = DatasetConfig(kinds=("ur5", "cylinders"), n_best=2, shard_size=1, width=160, height=120)
    n_scenes, killed = 5, tmp_path / "killed"
    argv = [sys.executable, "-m", "graspfind", "dataset", "--scenes", str(n_scenes), "--out", str(killed)]
    argv += ["--kinds", "ur5,cylinders", "--n-best", "2", "--shard-size", "1", "--width", "160", "--height", "120"]
    run = subprocess.Popen([*argv, "--workers", "2", "--ray-address", ray_address], stdout=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list(killed.glob("shard-*.parquet")) and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert run.poll() is None, "the run ended before it could be killed"
        time.sleep(random.Random(int(os.environ.get("GRASPFIND_KILL_SEED", "0"))).uniform(0.0, 0.5))
        run.send_signal(signal.SIGKILL)
    finally:
        run.kill()
        run.wait()
    assert run.returncode == -signal.SIGKILL
    left = sorted(p.name for p in killed.glob("shard-*.parquet"))
    assert 1 <= len(left) < n_scenes, left

    resumed = build_dataset(killed, n_scenes, config, workers=2)
    # Renamed only when complete, so every shard the kill left is whole and kept.
    assert [f"shard-{k:06d}.parquet" for k in resumed["kept"]] == left and resumed["redone"] == []
    assert sorted(resumed["kept"] + resumed["written"]) == list(range(n_scenes))
    whole = tmp_path / "whole"
    build_dataset(whole, n_scenes, config, workers=2)
    assert read_dataset(killed).equals(read_dataset(whole))
    assert not list(killed.glob(".shard-*"))  # no temporary file left behind


def test_the_readme_example_reads_the_folder(built):
    text = README.read_text()
    section = text[text.index("## Dataset: grasp labels") :]
    (example,) = re.findall(r"```python\n(.*?)```", section[: section.index("### The dataset's schema")], re.S)
    namespace = {}
    exec(compile(example.replace('"data/"', repr(str(built[0]))), "README.md", "exec"), namespace)
    assert namespace["depth"].shape == (120, 160) and len(namespace["rows"]) == N_SCENES
    assert all(g["success"] for g in namespace["held"])


def test_a_ray_address_where_something_else_listens_is_one_line_not_a_hang(tmp_path):
    """A loopback listener that accepts and stays silent: ray.init alone would wait for minutes."""
    import threading

    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(4)
        listener.settimeout(60)  # never waits longer, even if the command fails before connecting
        accepted = []

        def accept():
            try:
                accepted.append(listener.accept()[0])
            except OSError:
                pass

        accepting = threading.Thread(target=accept)
        accepting.start()
        address = f"127.0.0.1:{listener.getsockname()[1]}"
        run = subprocess.run(
            [sys.executable, "-m", "graspfind", "dataset", "--scenes", "2", "--out", str(tmp_path / "d")]
            + ["--ray-address", address],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        accepting.join()
        for connection in accepted:
            connection.close()
    assert run.returncode == 2
    assert own_lines(run.stderr) == [
        f"dataset: ray-address {address}: something listens there but gave no gRPC answer within 5 s, "
        "so it is not a Ray head"
    ]
