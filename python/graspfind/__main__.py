"""python -m graspfind demo: render the UR5's qhigh frame, find the grasps, write the overlay
picture and the JSON, and print the grasps with their world positions."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def grasp_record(grasp, camera_pose_world) -> dict:
    from .evaluate import world_pose

    record = {
        "center": list(grasp.center),
        "angle": grasp.angle,
        "width_px": grasp.width_px,
        "width_m": grasp.width_m,
        "p1": list(grasp.p1),
        "p2": list(grasp.p2),
        "score": grasp.score,
        "support": grasp.support,
        "object_id": grasp.object_id,
        "depth": grasp.depth,
        "pose_camera": None if grasp.pose is None else np.asarray(grasp.pose).tolist(),
    }
    if grasp.pose is not None:
        record["pose_world"] = world_pose(grasp, camera_pose_world).tolist()
    return record


def demo(args: argparse.Namespace) -> int:
    import graspfind_cpp as gf

    from .draw import draw_grasps, write_png
    from .evaluate import correct_per_object
    from .sim import Scene, true_grasps

    with Scene(seed=args.seed) as scene:
        frame = scene.render(args.q)
    camera = frame.intrinsics.to_camera()
    grasps = gf.find_grasp(frame.depth, frame.rgb, camera=camera, n_best=args.n_best)

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    records = [grasp_record(g, frame.camera_pose_world) for g in grasps]
    document = {"configuration": args.q, "seed": args.seed, "grasps": records}
    (out / "grasps.json").write_text(json.dumps(document, indent=2))
    write_png(out / "overlay.png", draw_grasps(frame.rgb, grasps))

    print(f"{len(grasps)} grasps at {args.q} (seed {args.seed}); wrote {out / 'grasps.json'} and {out / 'overlay.png'}")
    print(f"{'#':>2} {'u':>7} {'v':>7} {'angle':>6} {'width mm':>8} {'score':>7} {'obj':>3}   world x, y, z (m)")
    for i, (g, r) in enumerate(zip(grasps, records)):
        x, y, z = np.asarray(r["pose_world"])[:3, 3]
        print(
            f"{i:>2} {g.center[0]:7.1f} {g.center[1]:7.1f} {g.angle:6.3f} {g.width_m * 1000:8.1f} {g.score:7.2f} "
            f"{g.object_id:>3}   {x:+.3f}, {y:+.3f}, {z:+.3f}"
        )
    truth = true_grasps(frame.objects, frame.intrinsics, frame.camera_pose_world)
    summary = ", ".join(f"{r.name}: {r.correct}" for r in correct_per_object(grasps, truth))
    print(f"correct grasps per block: {summary}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m graspfind", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    d = commands.add_parser("demo", help="find grasps on a rendered UR5 frame; write overlay.png and grasps.json")
    d.add_argument("--q", default="qhigh", help="named configuration (qhigh, qlow, qhigher, qtilt15, qtilt30)")
    d.add_argument("--seed", type=int, default=0, help="scene seed")
    d.add_argument("--n-best", type=int, default=6)
    d.add_argument("--out", default="out", help="folder for grasps.json and overlay.png")
    d.set_defaults(run=demo)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
