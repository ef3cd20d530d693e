"""What the line features cost a planning round: the features of one query
(:func:`nicol_drake.collision.line_features.line_features`, ``--points`` configurations, one thread), the
line encoder on a batch, and one traced network evaluation of the batch with and without the
features (``keypoints_line`` and ``keypoints_families``, the same U-Net), side by side, in
blocked side-grasp queries of family scenes; medians over ``--repeats``.

    python experiments/bench_line_features.py [--queries 20] [--batch 16] [--repeats 20]
"""

from __future__ import annotations

import argparse

import numpy as np
from common import md_header, pin_threads, quiet_drake
from common import median_seconds as median_time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    quiet_drake()
    pin_threads(1)
    import torch

    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.collision.line_features import line_features
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.robot.ik import SideGraspSampler
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    line, plain = load_checkpoint("keypoints_line").eval(), load_checkpoint("keypoints_families").eval()
    cfg = line.config
    checker = CollisionChecker(threads=1)
    grasps = SideGraspSampler(checker)
    rng = np.random.default_rng(0)
    rows = []
    families = SCENE_FAMILIES
    for k in range(args.queries):
        fs = sample_family_scene(rng, SceneSamplingConfig(family=families[k % len(families)]), is_valid=home_is_free)
        checker.set_scene(fs.scene)
        s = grasps.with_targets(fs.targets())
        a, b = s.sample(rng, 1)[0].q, s.sample(rng, 1)[0].q
        feats = lambda: line_features(checker.spheres, a[None], b[None], cfg.line_points, cfg.line_cap)  # noqa: E731
        f = torch.from_numpy(np.repeat(feats(), args.batch, 0))
        start = torch.from_numpy(np.repeat(a[None], args.batch, 0)).float()
        goal = torch.from_numpy(np.repeat(b[None], args.batch, 0)).float()
        g = torch.Generator().manual_seed(0)
        with torch.no_grad():
            rows.append((median_time(feats, args.repeats),
                         median_time(lambda: line.line_encoder(f), args.repeats),
                         median_time(lambda: line.sample(start, goal, steps=1, generator=g, traced=True,
                                                         line_features=f), args.repeats),
                         median_time(lambda: plain.sample(start, goal, steps=1, generator=g, traced=True),
                                     args.repeats)))
    r = np.median(np.array(rows), axis=0) * 1e3
    print(f"{args.queries} queries of the four families, batch {args.batch}, one thread, medians (ms)")
    print(md_header(["line features (one query)", "line encoder (batch)", "one evaluation, keypoints_line",
                     "one evaluation, keypoints_families", "ratio"], "rrrrr"))
    print(f"| {r[0]:.2f} | {r[1]:.2f} | {r[2]:.2f} | {r[3]:.2f} | {r[2] / r[3]:.2f} |")


if __name__ == "__main__":
    main()
