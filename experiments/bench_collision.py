"""Drake's own collision-checking throughput for NICOL's right arm in a 4-cuboid scene (the
checker's ``tier="drake"``, sampled paths; ``experiments/bench_certified.py`` compares the two tiers
and the certified checks).

Prints single-call and batched configs/s (1 and 2 threads) and edge checks/s, with the
single-call rate as the baseline the others are compared with (these machines are shared and
noisy: read the ratios), a 32-candidate diffusion batch checked all at once vs coarse to fine,
and with ``--geometry`` what the fixed geometry costs (the model with parts of it stripped).
Run: ``python experiments/bench_collision.py [--n 20000] [--seed 0] [--geometry]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import best_rate as rate
from common import md_header

from nicol_drake.collision import CollisionChecker, home_is_free
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import SceneSamplingConfig, sample_scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--geometry", action="store_true", help="also time the model with parts stripped")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    scene = sample_scene(rng, SceneSamplingConfig(min_cuboids=4, max_cuboids=4), is_valid=home_is_free)
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(args.n, 8))
    t = time.perf_counter()
    c1 = CollisionChecker(scene, threads=1, tier="drake")
    build = time.perf_counter() - t
    c2 = CollisionChecker(scene, threads=2, tier="drake")
    t = time.perf_counter()
    for _ in range(20):
        c2.set_scene(sample_scene(rng, SceneSamplingConfig(min_cuboids=4, max_cuboids=4), is_valid=lambda s: True))
    swap = (time.perf_counter() - t) / 20
    c2.set_scene(scene)
    drake1 = c1.drake_checker
    n_single = min(args.n, 5000)
    rows = [
        ("single CheckConfigCollisionFree (1 thread)", rate(lambda: [drake1.CheckConfigCollisionFree(q) for q in Q[:n_single]], n_single)),
        ("batched check_configs, 1 thread", rate(lambda: c1.check_configs(Q), args.n)),
        ("batched check_configs, 2 threads", rate(lambda: c2.check_configs(Q), args.n)),
    ]
    Q2 = np.clip(Q + rng.normal(0, 0.1, Q.shape), ARM_LOWER, ARM_UPPER)
    n_edges = min(args.n, 4000)
    rows.append(("edges (~0.28 rad, 0.05 rad step), 2 threads",
                 rate(lambda: c2.drake_checker.CheckEdgesCollisionFree(list(zip(Q[:n_edges], Q2[:n_edges])),
                                                                       c2._parallel), n_edges)))
    base = rows[0][1]
    print(f"scene: {len(scene.cuboids)} cuboids; checker build {1e3 * build:.0f} ms, scene swap {1e3 * swap:.2f} ms;"
          f" free fraction {c2.check_configs(Q).mean():.3f}")
    print(md_header(["check", "per second", "x single"]))
    for name, r in rows:
        print(f"| {name} | {r:,.0f} | {r / base:.2f} |")

    # A diffusion batch: 32 candidate 3-keypoint paths between free configurations, checked at
    # 0.05 rad; all samples in one call (baseline) vs coarse to fine (exact, early drop-out).
    free = Q[c2.check_configs(Q)]
    batches = [[free[rng.choice(len(free), 3)] for _ in range(32)] for _ in range(10)]
    full = rate(lambda: [c2.check_paths_sampled(b, 0.05, strides=(1,)) for b in batches], len(batches))
    progressive = rate(lambda: [c2.check_paths_sampled(b, 0.05) for b in batches], len(batches))
    same = all((c2.check_paths_sampled(b, 0.05) == c2.check_paths_sampled(b, 0.05, strides=(1,))).all() for b in batches)
    in_batch = np.mean([c2.check_paths_sampled(b, 0.05).mean() for b in batches])
    print(f"\n32-candidate batches (3 random free keypoints each, {in_batch:.0%} free), 2 threads; "
          f"results identical: {same}")
    print(md_header(["path check", "batches per second", "x all at once"]))
    print(f"| all samples in one call | {full:,.1f} | 1.00 |")
    print(f"| coarse to fine (strides 16, 4, 1) | {progressive:,.1f} | {progressive / full:.2f} |")
    if args.geometry:
        geometry_cost(Q)


def geometry_cost(Q) -> None:
    """Robot alone (no cuboids), 1 thread: the full model vs copies of its URDF with the collision
    geometry of some links removed (not valid models: only to see where the time goes)."""
    import re
    import tempfile
    from pathlib import Path

    from pydrake.common import Parallelism
    from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker

    from nicol_drake.resources import models_dir

    source = (models_dir() / "nicol" / "nicol.urdf").read_text()

    def strip(keep) -> str:
        def link(m):
            return m.group(0) if keep(m.group(1)) else re.sub(r"<collision.*?</collision>", "", m.group(0), flags=re.S)
        return re.sub(r'<link name="([^"]+)">.*?</link>', link, source, flags=re.S)

    variants = [("full model (right arm, left arm, torso, frame, head, table)", source),
                ("without the left arm", strip(lambda n: not n.startswith("l_"))),
                ("right arm and table only", strip(lambda n: n.startswith("r_") or n == "plate_link"))]
    print("\nrobot alone, 1 thread, batched")
    print(md_header(["collision geometry", "configs per second", "x full", "free fraction"]))
    base = None
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in variants:
            path = Path(tmp) / "nicol.urdf"
            path.write_text(text)
            builder = RobotDiagramBuilder(time_step=0.0)
            (instance,) = builder.parser().AddModels(str(path))
            builder.plant().Finalize()
            checker = SceneGraphCollisionChecker(model=builder.Build(), robot_model_instances=[instance],
                                                 edge_step_size=0.05,
                                                 implicit_context_parallelism=Parallelism(1))
            free = np.zeros(len(Q), bool)

            def run():
                free[:] = checker.CheckConfigsCollisionFree(list(Q), Parallelism(1))
            r = rate(run, len(Q))
            base = base or r
            print(f"| {name} | {r:,.0f} | {r / base:.2f} | {free.mean():.3f} |")


if __name__ == "__main__":
    main()
