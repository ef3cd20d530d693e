"""Scenes at scale: the time to set a scene of N cuboids, and of the first Drake query after it.

Side by side: Drake's checker fed one shape at a time (``AddCollisionShapeToBody``, what the
checker did for every scene before; only up to ``--incremental-up-to`` cuboids, it grows as the
square), and ``CollisionChecker.set_scene`` (the sphere tier at once; Drake lazily, rebuilt as one
model above ``REBUILD_ABOVE`` cuboids). Run: ``python experiments/bench_scenes.py [--sizes 50 200 1000]``.

``--families`` instead times the scene families (:mod:`nicol_drake.scene.families`): per family, the
time to sample a scene (home check included) and a query (start, goal, the certified straight-line
test and the goal redraws for the family's blocked share), the share of blocked queries, and the
share a query draw has blocked without redraws. Run:
``python experiments/bench_scenes.py --families [--scenes 20 --queries 10]``.

``--sync`` times bringing Drake's checker to each new scene of the families (what the first Drake
query after ``set_scene`` pays), side by side on the same scenes: the checker's pool of box slots
(``SceneGraph.ChangeShape``, the default), and the shapes added afresh to Drake's checker
(``RemoveAllAddedCollisionShapes`` then ``AddCollisionShapeToBody`` per cuboid, what the checker
did before the slots). Run: ``python experiments/bench_scenes.py --sync [--scenes 20]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import md_header

from nicol_drake.collision import CollisionChecker
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import Cuboid, Scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[50, 200, 1000])
    ap.add_argument("--incremental-up-to", type=int, default=200)
    ap.add_argument("--families", action="store_true", help="time the scene families instead")
    ap.add_argument("--sync", action="store_true", help="time Drake's scene sync: slots against added shapes")
    ap.add_argument("--scenes", type=int, default=20, help="with --families: scenes per family")
    ap.add_argument("--queries", type=int, default=10, help="with --families: queries per scene")
    args = ap.parse_args()
    if args.families:
        bench_families(args.scenes, args.queries)
        return
    if args.sync:
        bench_sync(args.scenes)
        return
    from pydrake.geometry import Box

    rng = np.random.default_rng(0)
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(2000, 8))
    print(md_header(["cuboids", "one shape at a time (s)", "set_scene (s)", "first 2,000 configurations after it (s)"],
                    "rrrr"))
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


def bench_sync(num_scenes: int) -> None:
    from pydrake.geometry import Box

    from nicol_drake.collision import home_is_free
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    slots = CollisionChecker()
    added = CollisionChecker(tier="drake")
    drake, world = added.drake_checker, added.model.plant.world_body()
    slots.drake_checker  # build both Drake models before timing
    print(f"{num_scenes} scenes per family, scenes in turn (each family after the previous one's)")
    print(md_header(["family", "cuboids", "slots: median ms", "added shapes: median ms", "added / slots"]))
    for family in SCENE_FAMILIES:
        config = SceneSamplingConfig(family=family)
        scenes = [sample_family_scene(np.random.default_rng([3, k]), config, is_valid=home_is_free).scene
                  for k in range(num_scenes)]
        t_slots, t_added = [], []
        for scene in scenes:
            slots.set_scene(scene)
            t = time.perf_counter()
            slots.drake_checker  # the sync the first Drake query after set_scene runs
            t_slots.append(time.perf_counter() - t)
            t = time.perf_counter()
            drake.RemoveAllAddedCollisionShapes()
            for cuboid in scene.cuboids:
                drake.AddCollisionShapeToBody("scene", world, Box(*cuboid.size), cuboid.pose())
            t_added.append(time.perf_counter() - t)
        n = [len(s.cuboids) for s in scenes]
        a, b = 1e3 * np.median(t_slots), 1e3 * np.median(t_added)
        print(f"| {family} | {min(n)}-{max(n)} | {a:.1f} | {b:.1f} | {b / a:.1f} |")


def bench_families(num_scenes: int, num_queries: int) -> None:
    from nicol_drake.collision import home_is_free
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig
    from nicol_drake.scene.families import FAMILY_BLOCKED_FRACTION, sample_family_scene

    checker = CollisionChecker(threads=1)
    queries = QuerySampler(checker)
    calls = [0]

    def is_valid(scene):
        calls[0] += 1
        return home_is_free(scene)

    home_is_free(None)  # build the home checker before timing
    print(f"{num_scenes} scenes per family, {num_queries} queries per scene (one thread)")
    print(md_header(["family", "cuboids", "ms per scene", "home checks per scene", "ms per query", "blocked (share wanted)",
                     "blocked without redraws", "goal redraws per query"]))
    for family in SCENE_FAMILIES:
        config = SceneSamplingConfig(family=family)
        calls[0] = 0
        t = time.perf_counter()
        drawn = [sample_family_scene(np.random.default_rng([0, k]), config, is_valid=is_valid)
                 for k in range(num_scenes)]
        t_scene = (time.perf_counter() - t) / num_scenes
        checks = calls[0] / num_scenes
        t_query, blocked, redraws, natural = 0.0, [], [], []
        for k, fs in enumerate(drawn):
            queries.set_scene(fs)
            t = time.perf_counter()
            qs = queries.sample(np.random.default_rng([1, k]), num_queries)
            t_query += time.perf_counter() - t
            blocked += [q.blocked for q in qs]
            redraws += [q.goal_redraws for q in qs]
            natural += [q.blocked for q in queries.sample(np.random.default_rng([2, k]), num_queries,
                                                          blocked_fraction=0.0)]
        n = [len(fs.scene.cuboids) for fs in drawn]
        print(f"| {family} | {min(n)}-{max(n)} | {1e3 * t_scene:.1f} | {checks:.2f} | "
              f"{1e3 * t_query / len(blocked):.1f} | {np.mean(blocked):.0%} ({FAMILY_BLOCKED_FRACTION[family]:.0%}) | "
              f"{np.mean(natural):.0%} | {np.mean(redraws):.1f} |")


if __name__ == "__main__":
    main()
