"""Collision-checking throughput for NICOL's right arm in a 4-cuboid scene.

Prints single-call and batched configs/s (1 and 2 threads) and edge checks/s, with the
single-call rate as the baseline the others are compared with (these machines are shared and
noisy: read the ratios). Run: ``python tools/bench_collision.py [--n 20000] [--seed 0]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from nicol_drake.collision import CollisionChecker
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import SceneSamplingConfig, sample_scene


def rate(fn, n: int, repeats: int = 3) -> float:
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    scene = sample_scene(rng, SceneSamplingConfig(min_cuboids=4, max_cuboids=4))
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(args.n, 8))
    t = time.perf_counter()
    c1 = CollisionChecker(scene, threads=1)
    build = time.perf_counter() - t
    c2 = CollisionChecker(scene, threads=2)
    t = time.perf_counter()
    for _ in range(20):
        c2.set_scene(sample_scene(rng, SceneSamplingConfig(min_cuboids=4, max_cuboids=4), home_checker=lambda s: True))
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
                 rate(lambda: c2.check_edges(Q[:n_edges], Q2[:n_edges]), n_edges)))
    base = rows[0][1]
    print(f"scene: {len(scene.cuboids)} cuboids; checker build {1e3 * build:.0f} ms, scene swap {1e3 * swap:.2f} ms;"
          f" free fraction {c2.check_configs(Q).mean():.3f}")
    print("| check | per second | x single |")
    print("| --- | ---: | ---: |")
    for name, r in rows:
        print(f"| {name} | {r:,.0f} | {r / base:.2f} |")


if __name__ == "__main__":
    main()
