"""python -m graspfind demo: render the UR5's qhigh frame, find the grasps, write the overlay
picture and the JSON, and print the grasps with their world positions.

python -m graspfind evaluate: physical trials in pybullet over a seeded set of scenes (top-1
success, top-N success, per-object coverage, with 95% Wilson intervals).

python -m graspfind dataset: grasp labels from physical trials on many scenes, on Ray, written as
Parquet shards (a killed run resumes where it stopped).

python -m graspfind tune: search the Config with Optuna for the most trial successes on training
scenes, report it on validation scenes against the defaults and save the Config JSON.

python -m graspfind calibrate: hand-eye calibration from images of a checkerboard and the flange
poses they were taken at; writes the camera's pose on the flange (or in the base) as JSON."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

import numpy as np

# The named configurations of graspfind.sim.VIEWS and FIXED_VIEWS (a test keeps them equal), listed here so
# that parsing the arguments does not start pybullet.
VIEW_NAMES = ("qhigh", "qlow", "qhigher", "qtilt15", "qtilt30")
FIXED_VIEW_NAMES = ("fixed35", "fixed50", "fixed60", "fixed70")


def require_extra(command: str, extra: str, *modules: str) -> None:
    """Stops with one line naming the extra to install when a module it brings is missing."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError:
            raise SystemExit(
                f"graspfind {command}: needs the '{extra}' extra (no module {name!r}); "
                f"install it with: pip install 'graspfind[{extra}]'"
            ) from None


def demo(args: argparse.Namespace) -> int:
    import graspfind_cpp as gf

    from .draw import draw_grasps, stages_picture, write_png
    from .evaluate import correct_per_object
    from .sim import Scene, true_grasps

    with Scene(seed=args.seed) as scene:
        frame = scene.render(args.q)
    camera = frame.intrinsics.to_camera()
    # The UR5's blocks are red, orange and yellow: the demo asks for the report's hue test by name.
    config = gf.Config(object_test=gf.ObjectTest.color)
    camera_pose_world, calibration = frame.camera_pose_world, None
    if args.calibrate:
        found = gf.find_grasp(frame.depth, frame.rgb, camera=camera, config=config, n_best=args.n_best)
        camera_pose_world, calibration = _calibrated_camera_pose(frame, found, args.seed)
    grasps = gf.find_grasp(
        frame.depth, frame.rgb, camera=camera, config=config, n_best=args.n_best, camera_pose=camera_pose_world
    )

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, cols = frame.depth.shape
    source = {"simulation": "graspfind.sim.Scene", "configuration": args.q, "seed": args.seed}
    if calibration is not None:
        source["calibration"] = calibration
    document = gf.grasps_to_json(grasps, rows, cols, camera, camera_pose_world, source)
    (out / "grasps.json").write_text(document + "\n")
    write_png(out / "overlay.png", draw_grasps(frame.rgb, grasps))
    write_png(out / "stages.png", stages_picture(frame.depth, frame.rgb, camera, config=config, n_best=args.n_best))

    print(
        f"{len(grasps)} grasps at {args.q} (seed {args.seed}); wrote grasps.json, overlay.png and stages.png in {out}"
    )
    print(f"{'#':>2} {'u':>7} {'v':>7} {'angle':>6} {'width mm':>8} {'score':>7} {'obj':>3}   world x, y, z (m)")
    for i, g in enumerate(grasps):
        x, y, z = g.position_world
        print(
            f"{i:>2} {g.center[0]:7.1f} {g.center[1]:7.1f} {g.angle:6.3f} {g.width_m * 1000:8.1f} {g.score:7.2f} "
            f"{g.object_id:>3}   {x:+.3f}, {y:+.3f}, {z:+.3f}"
        )
    truth = true_grasps(frame.objects, frame.intrinsics, frame.camera_pose_world)
    summary = ", ".join(f"{r.name}: {r.correct}" for r in correct_per_object(grasps, truth))
    print(f"correct grasps per block: {summary}")
    return 0


def _calibrated_camera_pose(frame, grasps, seed):
    """Calibrates the wrist camera in simulation (15 views of a board on the table), prints how
    far the result is from the true mount, and returns the frame's camera pose through it."""
    from .calibrate import Board, hand_eye
    from .evaluate import world_pose
    from .sim import Scene, add_board, capture_calibration_views, ur5_model
    from .sim.ik import rotation_error

    board = Board(9, 6, 0.025)
    with Scene(seed=seed, n_blocks=0) as scene:
        views = capture_calibration_views(scene, add_board(scene, board), n_views=15, seed=seed)
    T_base_flange = [v.T_base_flange for v in views]
    result = hand_eye(T_base_flange, [v.rgb for v in views], views[0].intrinsics, board)
    true = ur5_model.camera_in_flange()
    rotation_deg = np.degrees(np.linalg.norm(rotation_error(true[:3, :3], result.T[:3, :3])))
    translation_mm = 1000 * np.linalg.norm(result.T[:3, 3] - true[:3, 3])
    pose = ur5_model.flange_pose_world(frame.joint_positions_rad) @ result.T
    off_mm = [
        1000 * np.linalg.norm(world_pose(g, pose)[:3, 3] - world_pose(g, frame.camera_pose_world)[:3, 3])
        for g in grasps
        if g.pose is not None
    ]
    print(
        f"calibrated the wrist camera from {len(result.views)} simulated views of a {board.cols}x{board.rows} "
        f"board: residuals {result.rotation_rms_deg:.3f} deg, {result.translation_rms_mm:.2f} mm rms; "
        f"against the true mount {rotation_deg:.3f} deg, {translation_mm:.2f} mm; world positions below are "
        f"through the calibrated mount, at most {max(off_mm, default=0.0):.2f} mm from the true mount's"
    )
    calibration = result.to_json()
    calibration["error_against_true_mount"] = {"rotation_deg": rotation_deg, "translation_mm": translation_mm}
    return pose, calibration


def calibrate(args: argparse.Namespace) -> int:
    """One line on stderr and exit status 2 for bad input, as graspfind_cli does."""
    try:
        from .calibrate import Board, hand_eye, read_camera, read_images, read_poses, write_calibration

        board = Board.parse(args.board, args.square)
        flags = [args.fx, args.fy, args.cx, args.cy]
        if args.camera is not None:
            camera = read_camera(args.camera)
        elif all(f is not None for f in flags):
            camera = dict(zip(("fx", "fy", "cx", "cy"), flags))
        else:
            raise ValueError("camera: give --camera FILE or all of --fx --fy --cx --cy")
        names, images = read_images(args.images)
        poses = read_poses(args.poses)
        if len(poses) != len(names):
            raise ValueError(
                f"poses {args.poses}: {len(poses)} poses for {len(names)} images in {args.images}; "
                "give one pose per image, in the order of the image names"
            )
        setup = "eye_to_hand" if args.eye_to_hand else "eye_in_hand"
        result = hand_eye(poses, images, camera, board, method=args.method, setup=setup)
    except ValueError as error:
        print(f"calibrate: {error}", file=sys.stderr)
        return 2
    result.skipped = [(names[i], reason) for i, reason in result.skipped]
    result.views = [names[i] for i in result.views]
    write_calibration(args.out, result)
    print(result.residual_table())
    print(f'wrote {args.out}: {result.name} (also "matrix"), 4x4 row-major, metres')
    print(np.array2string(result.T, precision=6, suppress_small=True))
    return 0


def _progress(total, desc):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=sys.stderr, unit="scene", leave=False)


def _fail(command, error) -> int:
    """Bad input: one line naming it, exit status 2."""
    print(f"{command}: {error}", file=sys.stderr)
    return 2


def _check_ray_address(address):
    """An unreachable --ray-address fails first, before any scene is rendered."""
    from .parallel import check_reachable

    if address:
        check_reachable(address)


def _kinds(text):
    """--kinds: names from SCENE_KINDS and graspfind.sim.objects.SCENE_KINDS, or "everyday" for all of those."""
    from .sim.objects import EVERYDAY_KINDS
    from .trials import SCENE_KINDS

    kinds = [k for name in text.split(",") for k in (EVERYDAY_KINDS if name == "everyday" else (name,))]
    unknown = [k for k in kinds if k not in SCENE_KINDS + EVERYDAY_KINDS]
    if unknown:
        raise SystemExit(
            f"evaluate: --kinds: unknown kind {unknown[0]!r}; give some of {', '.join(SCENE_KINDS + EVERYDAY_KINDS)}"
        )
    return tuple(kinds)


def evaluate(args: argparse.Namespace) -> int:
    require_extra("evaluate", "sim", "tqdm", *(["matplotlib"] if args.plot else []))
    try:
        _check_ray_address(args.ray_address)
        if args.jobs < 1:
            raise ValueError(f"jobs: expected at least 1, got {args.jobs}")
        from .trials import check_frame_size

        check_frame_size(args.width, args.height)
    except (ValueError, ConnectionError) as error:
        return _fail("evaluate", error)
    from .stats import figures_table, plot_figures
    from .trials import evaluate_scenes, scene_specs
    from .tune import read_config

    config = read_config(args.config) if args.config else None
    sensor = None
    if args.sensor:
        from .sim.sensors import sensor_transform

        sensor = sensor_transform(args.sensor, args.noise_scale)
    specs = scene_specs(args.scenes, args.seed, kinds=_kinds(args.kinds))
    with _progress(len(specs), "trials") as progress:
        records, by_group = evaluate_scenes(
            specs,
            config,
            args.n_best,
            args.q,
            progress,
            sensor,
            jobs=args.jobs,
            ray_address=args.ray_address,
            width=args.width,
            height=args.height,
        )
    print(
        f"physical trials: {len(specs)} scenes from seed {args.seed} at {args.q} ({args.width}x{args.height}), "
        f"top {args.n_best} grasps, "
        f"config {args.config or 'defaults'}, "
        + (f"sensor {args.sensor} x {args.noise_scale:g}" if args.sensor else "clean frames")
    )
    print(figures_table(by_group, args.n_best))
    if args.json:
        document = {
            "command": "evaluate",
            "seed": args.seed,
            "q": args.q,
            "width": args.width,
            "height": args.height,
            "n_best": args.n_best,
            "config": args.config,
            "sensor": args.sensor,
            "noise_scale": args.noise_scale if args.sensor else None,
            "figures": by_group["all"],
            "figures_by_kind": {k: v for k, v in by_group.items() if k != "all"},
            "scenes": records,
        }
        Path(args.json).write_text(json.dumps(document, indent=1))
        print(f"wrote {args.json}")
    if args.plot:
        plot_figures(by_group, args.n_best, args.plot)
        print(f"wrote {args.plot}")
    return 0


def tune(args: argparse.Namespace) -> int:
    require_extra("tune", "sim", "tqdm", "optuna")
    from .trials import scene_specs
    from .tune import check_storage_url, report_table, tune, with_params, write_config

    if args.storage:
        try:
            check_storage_url(args.storage)
        except ValueError as error:
            return _fail("tune", error)

    train = scene_specs(args.train_scenes, args.train_seed)
    val = scene_specs(args.val_scenes, args.val_seed)
    if {s.seed for s in train} & {s.seed for s in val}:
        raise SystemExit("tune: the training and validation scenes overlap; give different --train-seed and --val-seed")
    from tqdm import tqdm

    try:
        with tqdm(total=args.trials, desc="optuna", file=sys.stderr, unit="trial", leave=False) as progress:
            report = tune(train, val, args.trials, args.seed, args.n_best, args.q, progress, args.storage, args.study)
    except ValueError as error:  # e.g. an RDB URL whose database driver is not installed
        return _fail("tune", error)
    shared = f" in study {args.study!r} of {args.storage}" if args.storage else ""
    print(
        f"tuning: {args.trials} Optuna trials{shared} (TPE, seed {report['sampler_seed']}) on {len(train)} training "
        f"scenes (set seed {args.train_seed}), validated on {len(val)} (set seed {args.val_seed}), top {args.n_best}"
    )
    print(report_table(report))
    write_config(with_params(report["adopted"]), args.out)
    print(f"wrote {args.out}")
    if args.report:
        Path(args.report).write_text(json.dumps(report, indent=1))
        print(f"wrote {args.report}")
    return 0


def _sensor_name(text):
    # Imported here, not when the parser is built: graspfind.sim loads pybullet, which prints a
    # banner on stdout before any command's one line of error.
    from .sim.sensors import sensor_model

    try:
        sensor_model(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return text


def _noise_scale(text):
    from .sim.sensors import check_noise_scale

    try:
        return check_noise_scale(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def dataset(args: argparse.Namespace) -> int:
    try:
        _check_ray_address(args.ray_address)
        from .dataset import DatasetConfig, build_dataset
        from .trials import SCENE_KINDS
        from .tune import read_config

        config = DatasetConfig(
            kinds=SCENE_KINDS if args.kinds is None else tuple(k for k in args.kinds.split(",") if k),
            seed=args.seed,
            q=args.q,
            n_best=args.n_best,
            shard_size=args.shard_size,
            width=args.width,
            height=args.height,
            config_json=read_config(args.config).to_json() if args.config else "",
        )

        def written(k, rows):
            held = sum(g["success"] for row in rows for g in row["grasps"])
            tried = sum(len(row["grasps"]) for row in rows)
            print(
                f"shard {k}: scenes {rows[0]['scene_index']}-{rows[-1]['scene_index']}, {held} of {tried} grasps held"
            )

        summary = build_dataset(
            args.out, args.scenes, config, args.workers, args.ray_address, args.overwrite, on_shard=written
        )
    except (ValueError, ConnectionError, OSError) as error:
        return _fail("dataset", error)
    print(
        f"dataset: {args.scenes} scenes in {args.out}: {len(summary['written'])} shards written, "
        f"{len(summary['kept'])} kept whole, {len(summary['redone'])} redone (unreadable or short)"
    )
    return 0


def main(argv=None) -> int:
    from graspfind_cpp import __version__

    parser = argparse.ArgumentParser(prog="python -m graspfind", description=__doc__)
    parser.add_argument("--version", action="version", version=f"graspfind {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    d = commands.add_parser("demo", help="find grasps on a rendered UR5 frame; write overlay.png and grasps.json")
    d.add_argument("--q", default="qhigh", choices=VIEW_NAMES, help="named configuration")
    d.add_argument("--seed", type=int, default=0, help="scene seed")
    d.add_argument("--n-best", type=int, default=6)
    d.add_argument("--out", default="out", help="folder for grasps.json and overlay.png")
    d.add_argument(
        "--calibrate", action="store_true", help="hand-eye calibrate in simulation first; world poses through it"
    )
    d.set_defaults(run=demo)

    e = commands.add_parser("evaluate", help="physical trials in pybullet over a seeded set of scenes")
    e.add_argument(
        "--scenes", type=int, default=40, help="how many scenes (kinds cycle: ur5, mixed, many, depth_only, cylinders)"
    )
    e.add_argument(
        "--kinds",
        default="ur5,mixed,many,depth_only,cylinders",
        help="comma-separated scene kinds to cycle through; 'everyday' stands for graspfind.sim.objects' kinds "
        "(upright, lying, bottles_cans, mugs_toys, meshes, bowls, pile, flush, bin)",
    )
    e.add_argument("--seed", type=int, default=0, help="seed of the scene set")
    e.add_argument("--n-best", type=int, default=6, help="grasps tried per scene")
    e.add_argument(
        "--q",
        default="qhigh",
        choices=VIEW_NAMES + FIXED_VIEW_NAMES,
        help="named configuration the frame is rendered at (a wrist view), or a fixed camera beside the table",
    )
    e.add_argument("--config", help="Config JSON (as graspfind_cli --config reads); default: gf.Config()")
    e.add_argument("--json", help="write the figures and every trial's record here")
    e.add_argument("--plot", help="write a bar chart of the figures here (PNG)")
    e.add_argument(
        "--sensor", type=_sensor_name, help="the detector sees this sensor model's depth (graspfind.sim.SENSOR_NAMES)"
    )
    e.add_argument("--noise-scale", type=_noise_scale, default=1.0, help="multiplies the sensor's noise (2 = twice)")
    e.add_argument("--width", type=int, default=640, help="frame width, pixels (the field of view stays: finer pixels)")
    e.add_argument("--height", type=int, default=480, help="frame height, pixels")
    e.add_argument("--jobs", type=int, default=1, help="scenes at once, as Ray tasks (1: in this process)")
    e.add_argument("--ray-address", help="run the scenes on this Ray cluster (HOST:PORT, ray://HOST:PORT or auto)")
    e.set_defaults(run=evaluate)

    t = commands.add_parser("tune", help="search the Config with Optuna for the most trial successes")
    t.add_argument("--trials", type=int, default=40, help="Optuna trials (the first is the defaults)")
    t.add_argument("--train-scenes", type=int, default=8, help="training scenes (evaluate's set at --train-seed)")
    t.add_argument("--val-scenes", type=int, default=8, help="validation scenes (evaluate's set at --val-seed)")
    t.add_argument("--train-seed", type=int, default=0)
    t.add_argument("--val-seed", type=int, default=1)
    t.add_argument("--seed", type=int, default=0, help="the TPE sampler's seed")
    t.add_argument("--n-best", type=int, default=6, help="grasps tried per scene")
    t.add_argument("--q", default="qhigh", choices=VIEW_NAMES, help="named configuration the frames are rendered at")
    t.add_argument("--out", default="best.json", help="the adopted Config as JSON (graspfind_cli --config reads it)")
    t.add_argument("--report", help="write the whole tuning report (figures, every trial) here as JSON")
    t.add_argument(
        "--storage",
        help="Optuna storage shared by every tune process naming it: sqlite:///tune.db, journal:tune.log, an RDB URL",
    )
    t.add_argument("--study", default="graspfind", help="the study's name in --storage")
    t.set_defaults(run=tune)

    c = commands.add_parser("calibrate", help="hand-eye calibration from checkerboard images and flange poses")
    c.add_argument("--images", required=True, help="folder of the board's images (PNG/JPEG), sorted by name")
    c.add_argument("--poses", required=True, help="JSON: T_base_flange (4x4, row-major, metres) per image, in order")
    c.add_argument("--board", required=True, help="inner corners COLSxROWS, such as 9x6")
    c.add_argument("--square", type=float, required=True, help="square size in metres")
    c.add_argument("--camera", help='intrinsics JSON {"fx", "fy", "cx", "cy"} (as graspfind_cli reads)')
    for name in ("fx", "fy", "cx", "cy"):
        c.add_argument(f"--{name}", type=float, help="intrinsics, pixels (instead of --camera)")
    c.add_argument("--eye-to-hand", action="store_true", help="fixed camera, board on the flange: gives T_base_cam")
    c.add_argument(
        "--method", default="refined", help="refined (default), tsai, park, horaud, andreff, daniilidis, shah, li"
    )
    c.add_argument("--out", default="calibration.json", help="the calibration JSON to write")
    c.set_defaults(run=calibrate)
    s = commands.add_parser("dataset", help="grasp labels from physical trials as Parquet shards, on Ray")
    s.add_argument("--scenes", type=int, required=True, help="scenes 0 .. N-1 of the set")
    s.add_argument("--kinds", help="scene kinds to cycle through, comma-separated (default: every kind)")
    s.add_argument("--out", required=True, help="folder of the shards (shard-000000.parquet, ...)")
    s.add_argument("--shard-size", type=int, default=8, help="scenes a shard")
    s.add_argument("--workers", type=int, help="Ray tasks at once (default: local cores, or the cluster's CPUs)")
    s.add_argument("--ray-address", help="join this Ray cluster (HOST:PORT, ray://HOST:PORT or auto)")
    s.add_argument("--overwrite", action="store_true", help="replace shards of another schema or config")
    s.add_argument("--seed", type=int, default=0, help="seed of the scene set")
    s.add_argument("--q", default="qhigh", help="named configuration the frames are rendered at")
    s.add_argument("--n-best", type=int, default=6, help="grasps asked of find_grasp (at least 2 per object)")
    s.add_argument("--config", help="Config JSON (as graspfind_cli --config reads); default: gf.Config()")
    s.add_argument("--width", type=int, default=640, help="frame width, pixels")
    s.add_argument("--height", type=int, default=480, help="frame height, pixels")
    s.set_defaults(run=dataset)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
