"""How much a scene-conditioned checkpoint listens to its scene.

With the same starts, goals and noise, the checkpoint samples a batch for each of several scenes;
the table gives, per query (rad, mean absolute joint difference over keypoints and joints):

- ``between scenes``: how far the samples for two different scenes are apart (mean over pairs),
- ``spread``: how far the samples of one batch are from their mean (the noise's own effect),
- ``zero embedding``: how far the samples move when the scene embedding (a line-feature model:
  its line features, ``ModelConfig.line_points``) is replaced by zeros,
- ``ratio``: between scenes / spread (a model that uses the scene moves its samples by more than
  the noise does where the scenes differ; one that ignores it has a ratio near 0).

Scenes come from the scene families (``--families``), starts and goals from the side-grasp
sampler in the robot-only scene (the same for every scene, so only the scene changes).

    python experiments/bench_scene_sensitivity.py [--checkpoint keypoints_pc] [--scenes 6] [--queries 10]
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np
from common import md_header, pin_threads


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", default="keypoints_pc")
    ap.add_argument("--scenes", type=int, default=6, help="scenes per family")
    ap.add_argument("--families", default="tabletop,clutter,shelf,bin")
    ap.add_argument("--queries", type=int, default=10)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--steps", type=int, default=10, help="DDIM steps")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    import torch

    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.robot.ik import SideGraspSampler
    from nicol_drake.scene import SceneSamplingConfig, sample_scene

    pin_threads(1)
    model = load_checkpoint(args.checkpoint).eval()
    lines = bool(model.config.line_points)
    if not (model.config.use_point_cloud or lines):
        raise SystemExit(f"{args.checkpoint}: not a scene-conditioned checkpoint")
    rng = np.random.default_rng(args.seed)
    scenes = [(fam, sample_scene(rng, SceneSamplingConfig(family=fam), is_valid=home_is_free))
              for fam in args.families.split(",") for _ in range(args.scenes)]
    embeddings = []
    if model.config.use_point_cloud:
        with torch.no_grad():
            embeddings = [model.embed_scene(torch.from_numpy(s.point_cloud(model.config.num_points,
                                                                           np.random.default_rng(0)))[None])
                          for _, s in scenes]
    tiers = []
    if lines:
        from nicol_drake.collision.line_features import line_features
        from nicol_drake.collision.spheres import SphereTier

        for _, scene in scenes:
            tiers.append(SphereTier(threads=1))
            tiers[-1].set_scene(scene)
    sampler = SideGraspSampler(CollisionChecker())
    rows, feature_norms = [], []
    for q in range(args.queries):
        a, b = (s.q for s in sampler.sample(rng, 2))
        start = torch.from_numpy(np.repeat(a[None], args.batch, 0)).float()
        goal = torch.from_numpy(np.repeat(b[None], args.batch, 0)).float()
        # each scene's condition: its embedding and / or this query's line features in it
        conditions = []
        for k in range(len(scenes)):
            c = {"scene_embedding": embeddings[k]} if embeddings else {}
            if lines:
                f = line_features(tiers[k], a[None], b[None], model.config.line_points, model.config.line_cap)
                feature_norms.append(float(np.linalg.norm(f)))
                c["line_features"] = torch.from_numpy(np.repeat(f, args.batch, 0))
            conditions.append(c)

        def draw(condition):
            g = torch.Generator().manual_seed(args.seed + q)
            return model.sample(start, goal, sampler="ddim", steps=args.steps, generator=g,
                                **condition).double().numpy()

        samples = [draw(c) for c in conditions]
        between = np.mean([np.abs(x - y).mean() for x, y in itertools.combinations(samples, 2)])
        spread = np.mean([np.abs(x - x.mean(axis=0)).mean() for x in samples])
        zero = np.mean([np.abs(draw({k: torch.zeros_like(v) for k, v in c.items()}) - x).mean()
                        for c, x in zip(conditions[:3], samples[:3])])
        rows.append((between, spread, zero))
    rows = np.array(rows)
    what = []
    if embeddings:
        norms = torch.cat(embeddings).norm(dim=1)
        pair = np.mean([float((x - y).norm()) for x, y in itertools.combinations(embeddings, 2)])
        what.append(f"embedding norm {float(norms.mean()):.3f}, mean distance between two scenes' embeddings {pair:.3f}")
    if lines:
        what.append(f"line features ({model.config.line_points} points): mean norm {np.mean(feature_norms):.3f}, "
                    f"zero for {np.mean(np.array(feature_norms) == 0):.0%} of the scene-query pairs")
    print(f"checkpoint {args.checkpoint}: {len(scenes)} scenes ({args.families}), {args.queries} queries, "
          f"batch {args.batch}, DDIM-{args.steps}; " + "; ".join(what))
    print(md_header(["between scenes (rad)", "spread (rad)", "zero embedding (rad)", "ratio between / spread"], "rrrr"))
    b, s, z = rows.mean(axis=0)
    print(f"| {b:.4f} | {s:.4f} | {z:.4f} | {b / s:.3f} |")


if __name__ == "__main__":
    main()
