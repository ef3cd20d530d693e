"""Which query ends survive perception: both ends valid among the perceived balls, per setting.

A query can only be planned from a camera when its start and goal are free among the balls
the camera's view became. For seeded blocked side-grasp queries of the four families (the
perception benchmark's, whose ends are free among the true cuboids), each setting perceives
the scene and checks both ends (the two-tier checker, exact); it prints, per setting, the share
of queries with both ends valid (per family), the median frame-to-obstacles time and balls.

The settings compared: the head camera alone, with a frame at ``robot.LOOK`` fused in, and
with a camera behind NICOL's right shoulder too; each with the balls refined near the query's
ends (``focus_clearance``, the default), without (``0``: the unseen space is still refined next
to the arm at the start, where it stops), and with 5 mm seen voxels everywhere.

    python experiments/bench_perception_ends.py --scenes 6
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import md_table, pin_threads, quiet_drake  # noqa: E402

REAR_RIGHT = {"name": "rear_right", "eye": [-0.25, -0.6, 1.0], "target": [0.6, -0.4, 0.95]}
VIEWS = {"head": (False, False), "head + look": (True, False), "head + look + rear_right": (True, True)}
BALLS = {"refined near the ends": {}, "1 cm, refined only next to the arm": {"focus_clearance": 0.0},
         "5 mm, refined only next to the arm": {"focus_clearance": 0.0, "voxel": 0.005}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=6, help="seeded scenes per family")
    ap.add_argument("--queries", type=int, default=2, help="blocked side-grasp queries per scene")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    pin_threads(1)
    quiet_drake()
    from bench_perception import queries_of

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.perception import HEAD_CAMERA, DepthCamera, PerceptionSettings
    from nicol_drake.robot import LOOK
    from nicol_drake.scene import Scene
    from nicol_drake.systems.camera import perceive_scene

    rear = DepthCamera.looking_at(REAR_RIGHT["name"], REAR_RIGHT["eye"], REAR_RIGHT["target"])
    checker = CollisionChecker(threads=1)
    rows = {(v, b): {"ok": [], "s": [], "n": []} for v in VIEWS for b in BALLS}
    families = []
    for batch in queries_of(args.scenes, args.queries, args.seed):
        for _, family, scene, q in batch:
            families.append(family)
            for view, (look, second) in VIEWS.items():
                cams = (HEAD_CAMERA, rear) if second else (HEAD_CAMERA,)
                for balls, extra in BALLS.items():
                    seen = perceive_scene(scene, q.q_start, PerceptionSettings(**extra), cameras=cams,
                                          earlier=(LOOK,) if look else (), focus=(q.q_start, q.q_goal))
                    checker.set_scene(Scene(points=seen.sets))
                    row = rows[(view, balls)]
                    row["ok"].append(bool(checker.check_configs(np.array([q.q_start, q.q_goal])).all()))
                    row["s"].append(seen.seconds)
                    row["n"].append(seen.num_points)
        print(f"{len(families)} queries", file=sys.stderr, flush=True)
    families = np.array(families)
    names = sorted(set(families))
    table = []
    for (view, balls), row in rows.items():
        ok = np.array(row["ok"])
        table.append([view, balls, f"{100 * ok.mean():.0f}%"]
                     + [f"{ok[families == f].sum()}/{(families == f).sum()}" for f in names]
                     + [f"{1e3 * np.median(row['s']):.0f}", f"{int(np.median(row['n'])):,}"])
    print(f"{len(families)} blocked queries ({args.scenes} scenes x {args.queries} per family), ends free among "
          "the true cuboids; both ends valid among the perceived balls:\n")
    print(md_table(["cameras", "balls", "both ends valid"] + names + ["frame to obstacles, median ms",
                                                                     "balls, median"], table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
