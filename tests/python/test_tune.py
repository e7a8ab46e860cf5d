"""Tuning from physical trials: a tiny Optuna run works end to end, starts from the defaults,
keeps them unless something beats them, and saves a Config JSON that the core reads back."""

import json

import graspfind_cpp as gf
import pytest

from graspfind.tune import SEARCH_SPACE, config_from_dict, config_to_dict, read_config


def test_config_json_round_trips_every_field():
    config = gf.Config()
    config.edge_threshold = 0.02
    config.object_test = gf.ObjectTest.foreground
    back = config_from_dict(json.loads(json.dumps(config_to_dict(config))))
    assert config_to_dict(back) == config_to_dict(config)


def test_config_json_with_an_unknown_key_is_rejected_naming_it():
    with pytest.raises(ValueError, match="edge_treshold"):
        config_from_dict({"edge_treshold": 0.02})


def test_tiny_tune_runs_and_is_not_worse_than_the_defaults_on_validation(tmp_path):
    from graspfind.__main__ import main

    out, report_path = tmp_path / "best.json", tmp_path / "tune.json"
    argv = ["tune", "--trials", "3", "--train-scenes", "2", "--val-scenes", "2", "--n-best", "4"]
    assert main([*argv, "--out", str(out), "--report", str(report_path)]) == 0
    report = json.loads(report_path.read_text())
    assert len(report["history"]) == 3
    assert report["history"][0]["params"] == pytest.approx(report["defaults"])  # the defaults go first
    assert report["validation"]["best"] >= report["validation"]["defaults"]
    assert report["train"]["best"] >= report["train"]["defaults"]
    saved = read_config(out)  # the Config JSON graspfind_cli --config reads
    for name in SEARCH_SPACE:
        assert getattr(saved, name) == pytest.approx(report["adopted"][name])
    if report["adopted_is_defaults"]:
        assert config_to_dict(saved) == config_to_dict(gf.Config())


def test_graspfind_cli_reads_the_saved_config(tmp_path):
    import os
    import shutil
    import subprocess

    import numpy as np

    from graspfind.tune import write_config

    cli = os.environ.get("GRASPFIND_CLI") or shutil.which("graspfind_cli")
    if cli is None:
        pytest.skip("graspfind_cli not found: put it on PATH (pip install .) or set GRASPFIND_CLI")
    config = gf.Config()
    config.similarity_radius_m = 0.03
    write_config(config, tmp_path / "best.json")
    np.save(tmp_path / "depth.npy", np.full((48, 64), 0.6, np.float32))
    run = subprocess.run(
        [cli, str(tmp_path / "depth.npy"), "--fx", "50", "--fy", "50", "--cx", "32", "--cy", "24"]
        + ["--config", str(tmp_path / "best.json")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
