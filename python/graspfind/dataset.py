"""python -m graspfind dataset: grasp labels from physical trials, written as Parquet shards.

Scene i is graspfind.trials.scene_spec(i, seed, kinds), rendered at q; find_grasp runs on it and
every grasp it returns is executed in the simulated gripper (graspfind.sim.TrialWorld). A scene
is one row (SCHEMA; README.md describes every column). Shard k holds scenes k * shard_size to
(k + 1) * shard_size - 1 (the last one may hold fewer), in scene order, in DIR/shard-00000k.parquet.

The scenes run as Ray tasks (graspfind.parallel) and the driver writes each shard when its last
scene is back: to a temporary name, then renamed, so a shard on disk is always whole. A rerun
reads every shard there is: shards of another schema version or another dataset config make it
stop with one line (unless overwrite), whole ones are kept, and unreadable (truncated) or short
ones are redone. Every row depends only on the config and the scene index (the physics is
deterministic), so a killed run resumed gives the rows an uninterrupted run gives.
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

SCHEMA_VERSION = 1
SHARD_GLOB = "shard-*.parquet"
VERSION_KEY, CONFIG_KEY = b"graspfind.schema_version", b"graspfind.dataset"

_POSE = pa.list_(pa.float64(), 16)  # a 4x4 pose, row-major
_POINT = pa.list_(pa.float64())
GRASP = pa.struct(
    [
        ("rank", pa.int32()),
        ("center", _POINT),
        ("angle", pa.float64()),
        ("width_px", pa.float64()),
        ("width_m", pa.float64()),
        ("p1", _POINT),
        ("p2", _POINT),
        ("score", pa.float64()),
        ("support", pa.int32()),
        ("object_id", pa.int32()),
        ("depth", pa.float64()),
        ("target_body_id", pa.int32()),
        ("pose_camera", _POSE),
        ("pose_world", _POSE),
        ("success", pa.bool_()),
        ("reason", pa.string()),
        ("lifted_body_id", pa.int32()),
        ("lifted_m", pa.float64()),
        ("held", pa.bool_()),
        ("insertion_m", pa.float64()),
        ("opening_m", pa.float64()),
    ]
)
OBJECT = pa.struct(
    [
        ("body_id", pa.int32()),
        ("name", pa.string()),
        ("color", pa.string()),
        ("shape", pa.string()),
        ("size_m", _POINT),
        ("radius_m", pa.float64()),
        ("position_m", _POINT),
        ("yaw_rad", pa.float64()),
    ]
)
CAMERA = pa.struct(
    [
        ("fx", pa.float64()),
        ("fy", pa.float64()),
        ("cx", pa.float64()),
        ("cy", pa.float64()),
        ("width", pa.int32()),
        ("height", pa.int32()),
        ("pose_world", _POSE),
    ]
)
SCHEMA = pa.schema(
    [
        ("scene_index", pa.int64()),
        ("kind", pa.string()),
        ("seed", pa.int64()),
        ("use_rgb", pa.bool_()),
        ("spec", pa.string()),
        ("q", pa.string()),
        ("joint_positions_rad", _POINT),
        ("camera", CAMERA),
        ("objects", pa.list_(OBJECT)),
        ("grasps", pa.list_(GRASP)),
        ("depth", pa.binary()),  # float32 metres, (height, width), little-endian, row-major
        ("rgb", pa.binary()),  # uint8, (height, width, 3)
        ("segmentation", pa.binary()),  # int32 pybullet body ids, (height, width), -1 = none
    ]
)


@dataclass(frozen=True)
class DatasetConfig:
    """Everything a row depends on besides its scene index (so shards of two configs never mix)."""

    kinds: tuple
    seed: int = 0
    q: str = "qhigh"
    n_best: int = 6
    shard_size: int = 8
    width: int = 640
    height: int = 480
    config_json: str = ""  # graspfind_cpp.Config.to_json(); "" is the defaults

    def __post_init__(self):
        from .sim import CONFIGURATIONS
        from .trials import check_frame_size, check_kinds

        object.__setattr__(self, "kinds", check_kinds(self.kinds))
        if self.q not in CONFIGURATIONS:
            raise ValueError(f"q: unknown configuration {self.q!r}; give one of {sorted(CONFIGURATIONS)}")
        for name in ("n_best", "shard_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected at least 1, got {getattr(self, name)}")
        check_frame_size(self.width, self.height)
        if not self.config_json:
            import graspfind_cpp as gf

            object.__setattr__(self, "config_json", gf.Config().to_json())

    def identity(self) -> dict:
        """What a shard's metadata records of the config; JSON-comparable."""
        document = dataclasses.asdict(self)
        document["kinds"] = list(self.kinds)
        document["config"] = json.loads(document.pop("config_json"))
        return document


def shard_path(out, k) -> Path:
    return Path(out) / f"shard-{k:06d}.parquet"


def shard_scenes(k, n_scenes, shard_size) -> range:
    return range(k * shard_size, min((k + 1) * shard_size, n_scenes))


def _flat(pose) -> list:
    return [float(x) for x in np.asarray(pose, dtype=float).reshape(16)]


def label_scene(index, dataset_config):
    """Scene `index` rendered, detected and tried: (its row as a dict of SCHEMA, wall seconds spent
    on render, detect and trials, and the CPU seconds of the whole). The unit of work of a Ray task."""
    import graspfind_cpp as gf

    from .trials import SceneTrials, scene_spec

    c = dataset_config
    cpu_start = time.process_time()
    spec = scene_spec(index, c.seed, c.kinds)
    with SceneTrials(spec, c.q, width=c.width, height=c.height) as scene:
        record = scene.run(gf.Config.from_json(c.config_json), c.n_best)
        frame, seconds = scene.frame, dict(scene.seconds)
    seconds["cpu"] = time.process_time() - cpu_start  # what this process got of a core meanwhile
    k = frame.intrinsics
    row = {
        "scene_index": index,
        "kind": spec.kind,
        "seed": spec.seed,
        "use_rgb": spec.use_rgb,
        "spec": json.dumps(dataclasses.asdict(spec)),
        "q": c.q,
        "joint_positions_rad": [float(x) for x in frame.joint_positions_rad],
        "camera": {
            "fx": k.fx,
            "fy": k.fy,
            "cx": k.cx,
            "cy": k.cy,
            "width": k.width,
            "height": k.height,
            "pose_world": _flat(frame.camera_pose_world),
        },
        "objects": record["objects"],
        "grasps": [
            {**t, "pose_camera": _flat(t["pose_camera"]), "pose_world": _flat(t["pose_world"])}
            for t in record["trials"]
        ],
        "depth": np.ascontiguousarray(frame.depth, dtype="<f4").tobytes(),
        "rgb": np.ascontiguousarray(frame.rgb, dtype=np.uint8).tobytes(),
        "segmentation": np.ascontiguousarray(frame.segmentation, dtype="<i4").tobytes(),
    }
    return row, seconds


def images(row) -> tuple:
    """(depth, rgb, segmentation) of a row (a dict, as Table.to_pylist gives) as numpy arrays."""
    h, w = row["camera"]["height"], row["camera"]["width"]
    return (
        np.frombuffer(row["depth"], dtype="<f4").reshape(h, w),
        np.frombuffer(row["rgb"], dtype=np.uint8).reshape(h, w, 3),
        np.frombuffer(row["segmentation"], dtype="<i4").reshape(h, w),
    )


def _metadata(dataset_config) -> dict:
    return {VERSION_KEY: str(SCHEMA_VERSION).encode(), CONFIG_KEY: json.dumps(dataset_config.identity()).encode()}


def write_shard(out, k, rows, dataset_config):
    """Writes rows as shard k, whole or not at all: a temporary file, flushed, then renamed."""
    table = pa.Table.from_pylist(rows, schema=SCHEMA.with_metadata(_metadata(dataset_config)))
    final = shard_path(out, k)
    temporary = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    pq.write_table(table, temporary, compression="zstd")
    with open(temporary, "rb") as f:
        os.fsync(f.fileno())
    os.replace(temporary, final)


def _shard_number(path) -> int | None:
    stem = path.name[len("shard-") : -len(".parquet")]
    return int(stem) if stem.isdigit() else None


def _first_difference(theirs, ours) -> str:
    for key in ours:
        if theirs.get(key) != ours[key]:
            return f"{key} {json.dumps(theirs.get(key))} there, {json.dumps(ours[key])} here"
    return "other keys"


def _is_whole(path, scenes) -> bool:
    """Whether the shard reads back in full, in SCHEMA, with exactly these scenes."""
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException):
        return False
    return table.schema.remove_metadata() == SCHEMA and table.column("scene_index").to_pylist() == list(scenes)


def scan_folder(out, n_scenes, dataset_config, overwrite=False) -> tuple:
    """(whole shards to keep, shards removed to be redone) of the folder. Refuses (ValueError)
    a folder holding shards of another schema version or config, unless overwrite (which
    removes every shard). Leftover temporary files of a killed run are removed."""
    out = Path(out)
    for temporary in out.glob(".shard-*.tmp"):
        temporary.unlink()
    paths = sorted(p for p in out.glob(SHARD_GLOB) if _shard_number(p) is not None)
    if overwrite:
        for path in paths:
            path.unlink()
        return set(), set()
    ours, readable = dataset_config.identity(), []
    for path in paths:
        try:
            metadata = pq.read_schema(path).metadata or {}
        except (OSError, pa.ArrowException):
            continue  # unreadable: redone below
        version = metadata.get(VERSION_KEY, b"none").decode()
        if version != str(SCHEMA_VERSION):
            raise ValueError(
                f"{out}: holds shards of schema version {version} ({path.name}); this writes version "
                f"{SCHEMA_VERSION}; give --overwrite to replace them"
            )
        theirs = json.loads(metadata.get(CONFIG_KEY, b"{}"))
        if theirs != ours:
            raise ValueError(
                f"{out}: holds shards of another dataset config ({path.name}: {_first_difference(theirs, ours)}); "
                "give --overwrite to replace them, or another --out"
            )
        readable.append(path)
    whole, redo = set(), set()
    n_shards = -(-n_scenes // dataset_config.shard_size)
    for path in paths:
        k = _shard_number(path)
        if k >= n_shards:
            continue  # beyond this run's scenes: left as it is
        if path in readable and _is_whole(path, shard_scenes(k, n_scenes, dataset_config.shard_size)):
            whole.add(k)
        else:
            path.unlink()
            redo.add(k)
    return whole, redo


def build_dataset(out, n_scenes, dataset_config, workers=None, ray_address=None, overwrite=False, on_shard=None):
    """Writes the shards of scenes 0 .. n_scenes - 1 that out lacks; a summary (a dict).

    workers: Ray tasks at once (default: the CPUs of the Ray session, a local one of this machine's
    cores or the cluster at ray_address); on_shard(k, rows) is called after
    each shard is written. The summary has the shards written, kept and redone, and the seconds
    each new scene took by stage (render, detect, trials; and cpu, its CPU time)."""
    from .parallel import map_tasks

    if n_scenes < 1:
        raise ValueError(f"scenes: expected at least 1, got {n_scenes}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers: expected at least 1, got {workers}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {out} is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    whole, redo = scan_folder(out, n_scenes, dataset_config, overwrite)
    size = dataset_config.shard_size
    todo = [k for k in range(-(-n_scenes // size)) if k not in whole]
    indices = [i for k in todo for i in shard_scenes(k, n_scenes, size)]
    rows, seconds = {k: {} for k in todo}, []
    if indices:
        tasks = [(i, dataset_config) for i in indices]
        for position, (row, spent) in map_tasks(label_scene, tasks, workers, ray_address):
            i = indices[position]
            k = i // size
            rows[k][i] = row
            seconds.append(spent)
            if len(rows[k]) == len(shard_scenes(k, n_scenes, size)):
                done = rows.pop(k)
                shard_rows = [done[j] for j in sorted(done)]
                write_shard(out, k, shard_rows, dataset_config)
                if on_shard is not None:
                    on_shard(k, shard_rows)
    return {"written": todo, "kept": sorted(whole), "redone": sorted(redo), "seconds": seconds}


def read_dataset(out) -> pa.Table:
    """Every shard of the folder in scene order, as one table."""
    paths = sorted(Path(out).glob(SHARD_GLOB))
    if not paths:
        raise ValueError(f"out: no {SHARD_GLOB} in {out}")
    return pa.concat_tables([pq.read_table(p) for p in paths])
