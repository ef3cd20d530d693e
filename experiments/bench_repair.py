"""Test-time repair on blocked side-grasp queries: the diffusion planner alone (shipped
checkpoint, batch 32, DDIM-10, no numeric backup), without and with repair, side by side.
Run: ``python experiments/bench_repair.py [--scenes 8 --per-scene 5 --steps 20]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import md_header, side_grasp_queries


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=8)
    ap.add_argument("--per-scene", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--checkpoint", default="keypoints")
    args = ap.parse_args()
    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.scene import sample_scene

    checker = CollisionChecker()
    model = load_checkpoint(args.checkpoint)
    planners = {"no repair": DiffusionPlanner(model, checker, DiffusionSettings(retreat=0.0, repair_steps=0, attempts=1)),
                f"repair ({args.steps} steps, 4 candidates)": DiffusionPlanner(
                    model, checker, DiffusionSettings(retreat=0.0, repair_steps=args.steps, attempts=1))}
    rows = {name: [] for name in planners}
    for s in range(args.scenes):
        checker.set_scene(sample_scene(np.random.default_rng(1000 + s), is_valid=home_is_free))
        for a, b in side_grasp_queries(checker, args.per_scene, seed=s):
            for name, planner in planners.items():
                t = time.perf_counter()
                res = planner.plan(a, b)
                rows[name].append((res.success and res.certified, time.perf_counter() - t, res.times.get("repair", 0.0)))
    n = args.scenes * args.per_scene
    print(f"{n} blocked side-grasp queries in {args.scenes} scenes; diffusion alone ({args.checkpoint}), no backup")
    print(md_header(["planner", "success (certified)", "median time (s)", "mean repair time (s)"]))
    for name, r in rows.items():
        ok = np.array([x[0] for x in r])
        print(f"| {name} | {ok.mean():.1%} | {np.median([x[1] for x in r]):.3f} | {np.mean([x[2] for x in r]):.3f} |")


if __name__ == "__main__":
    main()
