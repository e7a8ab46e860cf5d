"""Physical grasp trials over a seeded set of scenes: render each scene, find its grasps, execute
every grasp in the simulated gripper (graspfind.sim.TrialWorld) and keep a record per scene.

The figures computed from those records are graspfind.stats'.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .sim import Scene, TrialWorld
from .sim.gripper import MAX_OPENING_M
from .sim.objects import EVERYDAY_KINDS, EverydayScene
from .stats import figures

# The UR5's three 5 cm cubes, mixed box sizes, more blocks, colours outside the report's hues
# (found without RGB, by the foreground test), and upright cylinders of 4-6 cm diameter.

SCENE_KINDS = ("ur5", "mixed", "many", "depth_only", "cylinders")
DEPTH_ONLY_COLORS = (("blue", (0.1, 0.3, 0.9)), ("green", (0.1, 0.7, 0.2)), ("purple", (0.5, 0.1, 0.7)))
REPORT_COLORS = ("orange", "red", "yellow")


@dataclass(frozen=True)
class SceneSpec:
    """One scene of the set: Scene(seed, sizes, colors, shapes); use_rgb=False calls find_grasp on
    depth alone. shapes is one shape for every block ("box" or "cylinder") or one per block."""

    index: int
    kind: str
    seed: int
    sizes: tuple
    colors: tuple
    use_rgb: bool = True
    shapes: str | tuple = "box"


def _random_boxes(rng, n, low_m=0.03, high_m=0.08, low_h_m=0.03, high_h_m=0.06):
    return tuple(
        (float(rng.uniform(low_m, high_m)), float(rng.uniform(low_m, high_m)), float(rng.uniform(low_h_m, high_h_m)))
        for _ in range(n)
    )


def _random_cylinders(rng, n, low_r_m=0.02, high_r_m=0.03, low_h_m=0.03, high_h_m=0.06):
    """Bounding boxes (d, d, h) of n upright cylinders: radius in [2, 3) cm, height in [3, 6) cm."""
    sizes = []
    for _ in range(n):
        d, h = 2 * float(rng.uniform(low_r_m, high_r_m)), float(rng.uniform(low_h_m, high_h_m))
        sizes.append((d, d, h))
    return tuple(sizes)


def scene_spec(index, seed=0, kinds=SCENE_KINDS):
    """The index-th scene of the set that starts at `seed`; its kind cycles through `kinds`
    (a kind's random sizes depend only on seed and index, so a scene is the same in any subset)."""
    kinds = check_kinds(kinds)
    kind = kinds[index % len(kinds)]
    scene_seed = seed * 1000 + index
    if kind in EVERYDAY_KINDS:
        return SceneSpec(index, kind, scene_seed, (), ())
    rng = np.random.default_rng([seed, index])
    if kind == "ur5":
        return SceneSpec(index, kind, scene_seed, ((0.05, 0.05, 0.05),) * 3, REPORT_COLORS)
    if kind == "mixed":
        n = int(rng.integers(2, 5))
        colors = tuple(REPORT_COLORS[int(i)] for i in rng.integers(0, 3, n))
        return SceneSpec(index, kind, scene_seed, _random_boxes(rng, n), colors)
    if kind == "many":
        return SceneSpec(index, kind, scene_seed, ((0.04, 0.04, 0.04),) * 5, REPORT_COLORS)
    if kind == "cylinders":
        return SceneSpec(index, kind, scene_seed, _random_cylinders(rng, 3), REPORT_COLORS, shapes="cylinder")
    return SceneSpec(index, kind, scene_seed, _random_boxes(rng, 3), DEPTH_ONLY_COLORS, use_rgb=False)


def check_kinds(kinds):
    """kinds as a tuple, or a ValueError naming the unknown one."""
    kinds = tuple(kinds)
    if not kinds:
        raise ValueError(f"kinds: expected at least one of {list(SCENE_KINDS)}")
    for kind in kinds:
        if kind not in SCENE_KINDS + EVERYDAY_KINDS:
            raise ValueError(f"kinds: unknown scene kind {kind!r}; give some of {list(SCENE_KINDS + EVERYDAY_KINDS)}")
    return kinds


def scene_specs(n_scenes, seed=0, start=0, kinds=SCENE_KINDS):
    return [scene_spec(i, seed, kinds) for i in range(start, start + n_scenes)]


def render_scene(spec, q="qhigh", width=640, height=480):
    """The spec's Frame at q. A spec whose blocks cannot all be placed loses its last block."""
    if spec.kind in EVERYDAY_KINDS:
        with EverydayScene(spec.kind, spec.seed, width=width, height=height) as scene:
            return scene.render(q)
    sizes, colors = list(spec.sizes), list(spec.colors)
    shapes = spec.shapes if isinstance(spec.shapes, str) else list(spec.shapes)
    while True:
        try:
            with Scene(
                seed=spec.seed,
                n_blocks=len(sizes),
                sizes=sizes,
                colors=colors,
                shapes=shapes,
                width=width,
                height=height,
            ) as scene:
                return scene.render(q)
        except ValueError:
            if len(sizes) == 1:
                raise
            sizes.pop()
            if not isinstance(shapes, str):
                shapes.pop()


class SceneTrials:
    """A rendered scene, its trial world and a cache of trial outcomes by grasp pose.

    The cache is exact: a trial's outcome depends only on the scene and the pose (deterministic
    physics), so a pose tried once never runs again; tuning leans on this. `seconds` holds the
    wall time of the render and of the last run's detection and trials.
    """

    def __init__(self, spec, q="qhigh", sensor=None, width=640, height=480):
        self.spec, self.q = spec, q
        start = time.perf_counter()
        self.frame = render_scene(spec, q, width, height)
        if sensor is not None:  # sensor(frame, rng): only the detector sees the degraded depth
            self.frame = sensor(self.frame, np.random.default_rng(spec.seed))
        self.seconds = {"render": time.perf_counter() - start, "detect": 0.0, "trials": 0.0}
        self.world = TrialWorld([*self.frame.objects, *self.frame.fixtures], self.frame.table_top_z_m)
        self.object_ids = {obj.body_id for obj in self.frame.objects}
        self._cache = {}

    def close(self):
        self.world.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.close()

    def target_body_id(self, grasp):
        """The object under the grasp's centre pixel (the render's segmentation), or None."""
        seg = self.frame.segmentation
        u, v = (int(round(c)) for c in grasp.center)
        if 0 <= v < seg.shape[0] and 0 <= u < seg.shape[1] and int(seg[v, u]) in self.object_ids:
            return int(seg[v, u])
        return None

    def trial(self, pose_world, opening_m=MAX_OPENING_M):
        key = (np.round(np.asarray(pose_world, dtype=float), 9).tobytes(), round(float(opening_m), 9))
        if key not in self._cache:
            self._cache[key] = self.world.run(pose_world, opening_m=opening_m)
        return self._cache[key]

    def run(self, config=None, n_best=6):
        """find_grasp on the frame with `config`, a trial for each grasp; the scene's record (a dict).

        It tries max(n_best, grasps_per_object x objects) grasps, so that coverage sees every
        object's own best two; top-1 and top-N read only the first n_best.
        """
        import graspfind_cpp as gf

        from .evaluate import world_pose

        frame = self.frame
        config = gf.Config() if config is None else config
        # Enough grasps for every object's own best two (coverage), however small n_best is.
        n_request = max(n_best, config.grasps_per_object * len(frame.objects))
        start = time.perf_counter()
        grasps = gf.find_grasp(
            frame.depth,
            frame.rgb if self.spec.use_rgb else None,
            camera=frame.intrinsics.to_camera(),
            config=config,
            n_best=n_request,
        )
        detected = time.perf_counter()
        trials = []
        for rank, grasp in enumerate(grasps):
            pose = world_pose(grasp, frame.camera_pose_world)
            result = self.trial(pose, trial_opening_m(grasp))
            trials.append(
                {
                    "rank": rank,
                    "center": [float(c) for c in grasp.center],
                    "angle": float(grasp.angle),
                    "width_px": float(grasp.width_px),
                    "width_m": float(grasp.width_m),
                    "p1": [float(c) for c in grasp.p1],
                    "p2": [float(c) for c in grasp.p2],
                    "score": float(grasp.score),
                    "support": int(grasp.support),
                    "object_id": int(grasp.object_id),
                    "depth": float(grasp.depth),
                    "target_body_id": self.target_body_id(grasp),
                    "pose_camera": np.asarray(grasp.pose).tolist(),
                    "pose_world": pose.tolist(),
                    "success": result.success,
                    "reason": result.reason,
                    "lifted_body_id": result.lifted_body_id,
                    "lifted_m": result.lifted_m,
                    "held": result.held,
                    "insertion_m": result.insertion_m,
                    "opening_m": result.opening_m,
                    "pre_grasp_opening_m": result.pre_grasp_opening_m,
                    "closing_depth_m": float(grasp.closing_depth_m),
                    "clearance_passed": bool(grasp.clearance_passed),
                }
            )
        self.seconds.update(detect=detected - start, trials=time.perf_counter() - detected)
        return {
            "index": self.spec.index,
            "kind": self.spec.kind,
            "seed": self.spec.seed,
            "use_rgb": self.spec.use_rgb,
            "objects": [
                {
                    "body_id": obj.body_id,
                    "name": obj.name,
                    "color": obj.color_name,
                    "shape": obj.shape,
                    "size_m": list(obj.size_m),
                    "radius_m": obj.radius_m,
                    "position_m": list(obj.position_m),
                    "yaw_rad": obj.yaw_rad,
                }
                for obj in frame.objects
            ],
            "trials": trials,
        }


def trial_opening_m(grasp):
    """How far the trial's jaws open before they descend: the grasp's pre-grasp opening (the
    clearance stage's), as a user's gripper opens, at most the gripper's maximum; the maximum
    when the grasp has none (found without a camera)."""
    if grasp.pre_grasp_opening_m is None:
        return MAX_OPENING_M
    return min(float(grasp.pre_grasp_opening_m), MAX_OPENING_M)


MAX_FRAME_SIDE = 4096  # a bound on the renders: TinyRenderer's time and memory grow with the pixels


def check_frame_size(width, height):
    """A rendered frame's width and height in pixels, each 16 to MAX_FRAME_SIDE, or ValueError naming it."""
    for name, value in (("width", width), ("height", height)):
        if not 16 <= value <= MAX_FRAME_SIDE:
            raise ValueError(f"{name}: expected 16 to {MAX_FRAME_SIDE} pixels, got {value}")


def scene_record(spec, config_json=None, n_best=6, q="qhigh", sensor=None, width=640, height=480):
    """One scene's record on a SceneTrials of its own: the unit of work a worker process runs
    (the Config crosses processes as its JSON, gf.Config.to_json). width, height: the rendered
    frame's pixels, the field of view unchanged (a camera of finer or coarser pixels)."""
    import graspfind_cpp as gf

    config = None if config_json is None else gf.Config.from_json(config_json)
    with SceneTrials(spec, q, sensor, width, height) as scene:
        return scene.run(config, n_best)


def figures_by_kind(records, n_best):
    """The figures of all records ("all") and of each kind present, in SCENE_KINDS order."""
    by_group = {"all": figures(records, n_best)}
    for kind in SCENE_KINDS + EVERYDAY_KINDS:
        group = [r for r in records if r["kind"] == kind]
        if group:
            by_group[kind] = figures(group, n_best)
    return by_group


def evaluate_scenes(
    specs,
    config=None,
    n_best=6,
    q="qhigh",
    progress=None,
    sensor=None,
    jobs=1,
    ray_address=None,
    width=640,
    height=480,
):
    """Runs every spec's trials; (scene records in spec order, figures by group: "all" and each kind).
    sensor(frame, rng), if given, turns each rendered frame into what the detector sees; width
    and height are the frames' pixels, as scene_record takes them.

    jobs > 1 or a ray_address runs the scenes as Ray tasks (graspfind.parallel), jobs at a time;
    the records are the same as run here one after another, since every trial is deterministic.
    """
    if jobs == 1 and ray_address is None:
        records = []
        for spec in specs:
            with SceneTrials(spec, q, sensor, width, height) as scene:
                records.append(scene.run(config, n_best))
            if progress is not None:
                progress.update(1)
    else:
        from .parallel import map_tasks

        records = [None] * len(specs)
        config_json = None if config is None else config.to_json()
        tasks = [(spec, config_json, n_best, q, sensor, width, height) for spec in specs]
        for i, record in map_tasks(scene_record, tasks, jobs, ray_address):
            records[i] = record
            if progress is not None:
                progress.update(1)
    return records, figures_by_kind(records, n_best)
