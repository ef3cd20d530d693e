"""Scenes at scale: the time to set a scene of N cuboids, and of the first Drake query after it.

Side by side: Drake's checker fed one shape at a time (``AddCollisionShapeToBody``, what the
checker did for every scene before; only up to ``--incremental-up-to`` cuboids, it grows as the
square), and ``CollisionChecker.set_scene`` (the sphere tier at once; Drake lazily, rebuilt as one
model above ``REBUILD_ABOVE`` cuboids). Run: ``python tools/bench_scenes.py [--sizes 50 200 1000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from nicol_drake.collision import CollisionChecker
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import Cuboid, Scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 1000])
    ap.add_argument("--incremental-up-to", type=int, default=200)
    args = ap.parse_args()
    from pydrake.geometry import Box

    rng = np.random.default_rng(0)
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(2000, 8))
    print("| cuboids | one shape at a time (s) | set_scene (s) | first 2,000 configurations after it (s) |")
    print("| ---: | ---: | ---: | ---: |")
    for n in args.sizes:
        scene = Scene(cuboids=tuple(Cuboid(f"c{i}", (0.03, 0.03, 0.03),
                                           tuple(rng.uniform([0.2, -0.9, 0.8], [0.85, 0.4, 1.4]))) for i in range(n)))
        incremental = "-"
        if n <= args.incremental_up_to:
            base = CollisionChecker(tier="drake")
            drake, world = base.drake_checker, base.model.plant.world_body()
            t = time.perf_counter()
            for cuboid in scene.cuboids:
                drake.AddCollisionShapeToBody("scene", world, Box(*cuboid.size), cuboid.pose())
            incremental = f"{time.perf_counter() - t:.3f}"
        checker = CollisionChecker()
        t = time.perf_counter()
        checker.set_scene(scene)
        t_set = time.perf_counter() - t
        t = time.perf_counter()
        checker.check_configs(Q)
        print(f"| {n} | {incremental} | {t_set:.3f} | {time.perf_counter() - t:.3f} |")


if __name__ == "__main__":
    main()
