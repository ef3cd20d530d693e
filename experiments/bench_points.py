"""Point obstacles against the same scenes as cuboids: the checker's costs and the hybrid's plans.

For seeded scenes of the four families, each scene's cuboids are also given as a point cloud
sampled on their faces (``Scene.surface_points``: points at most ``--spacing`` apart, balls of
``--radius``), without the cuboids. It prints, side by side in one run:

* ``set_scene`` of a cloud of ``--set-points`` points (a random subset of a scene's face points);
* the two-tier ``check_configs`` throughput on the cloud scene over the cuboid scene, on uniform
  random configurations and on configurations along the queries' straight lines (near the
  obstacles), with the share the sphere tier decides;
* per family, the hybrid planner on the same seeded side-grasp queries in both scenes: success,
  median time and their ratio, and the ground truth: every returned plan re-checked against the
  true cuboids by Drake alone (``tier="drake"``) every ``--truth-step`` rad.

    python experiments/bench_points.py --scenes 5 --queries 2       # ~10 min on 2 cores
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import md_table, pin_threads, quiet_drake  # noqa: E402


def family_queries(scenes: int, per_scene: int, seed: int):
    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig, sample_family_scene

    sampler = QuerySampler(CollisionChecker(threads=1))
    out = []
    for k, family in enumerate(SCENE_FAMILIES):
        for s in range(scenes):
            drawn = sample_family_scene(np.random.default_rng(seed + 100 * k + s),
                                        dataclasses.replace(SceneSamplingConfig(), family=family),
                                        is_valid=home_is_free)
            sampler.set_scene(drawn)
            for q in sampler.sample(np.random.default_rng(seed + 1000 + 100 * k + s), per_scene, blocked_fraction=1.0):
                out.append((family, drawn.scene, q))
    return out


def truth_violations(truth_checker, keypoints, step: float) -> bool:
    """Whether the plan touches a true cuboid at a sample every ``step`` rad (Drake alone)."""
    from nicol_drake.collision.paths import interpolate_path

    return not bool(truth_checker.check_configs(interpolate_path(np.asarray(keypoints, float), step)).all())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=5, help="seeded scenes per family")
    ap.add_argument("--queries", type=int, default=2, help="blocked side-grasp queries per scene")
    ap.add_argument("--spacing", type=float, default=0.005, help="face points at most this far apart (m)")
    ap.add_argument("--radius", type=float, default=0.005, help="ball radius of each point (m)")
    ap.add_argument("--set-points", type=int, default=20_000, help="points of the set_scene timing")
    ap.add_argument("--configs", type=int, default=20_000, help="configurations of the throughput runs")
    ap.add_argument("--truth-step", type=float, default=0.0005, help="ground-truth sample step (rad)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1, help="checker threads (and torch's)")
    ap.add_argument("--no-plans", action="store_true", help="the checker's figures only")
    args = ap.parse_args(argv)
    pin_threads(args.threads)
    quiet_drake()
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.robot import ARM_LOWER, ARM_UPPER
    from nicol_drake.scene import PointSet, Scene

    t0 = time.perf_counter()
    queries = family_queries(args.scenes, args.queries, args.seed)
    scenes = {}
    for family, scene, _ in queries:
        if id(scene) not in scenes:
            scenes[id(scene)] = (scene, Scene(points=(scene.surface_points(args.spacing, args.radius),)))
    npts = [c.num_points for _, c in scenes.values()]
    print(f"{len(queries)} blocked queries in {len(scenes)} scenes ({time.perf_counter() - t0:.0f} s); face points "
          f"every {1e3 * args.spacing:g} mm, balls of {1e3 * args.radius:g} mm: {int(np.median(npts)):,} points per "
          f"scene (median; {min(npts):,} to {max(npts):,})")

    # --- set_scene ---------------------------------------------------------------------------
    checker = CollisionChecker(threads=args.threads)
    rng = np.random.default_rng(args.seed)
    big = max(scenes.values(), key=lambda sc: sc[1].num_points)[1].points[0]
    sub = Scene(points=(PointSet(big.xyz[rng.choice(len(big), min(args.set_points, len(big)), replace=False)],
                                 big.radius),))
    cub = max(scenes.values(), key=lambda sc: sc[1].num_points)[0]
    times = {"cuboids": [], "cloud": []}
    for _ in range(7):
        for name, sc in (("cuboids", cub), ("cloud", sub)):
            checker.set_scene(None)
            t = time.perf_counter()
            checker.set_scene(sc)
            times[name].append(time.perf_counter() - t)
    print()
    print(md_table(["set_scene", "points", "median ms"],
                   [[f"{len(cub.cuboids)} cuboids", 0, f"{1e3 * np.median(times['cuboids']):.2f}"],
                    [f"cloud ({len(sub.points[0]):,} points)", f"{sub.num_points:,}",
                     f"{1e3 * np.median(times['cloud']):.2f}"]], "lrr"))

    # --- throughput ----------------------------------------------------------------------------
    uniform = ARM_LOWER + rng.random((args.configs, 8)) * (ARM_UPPER - ARM_LOWER)
    s = rng.random((args.configs // len(queries) + 1, 1))
    near = np.vstack([q.q_start + s * (q.q_goal - q.q_start) for _, _, q in queries])[: args.configs]
    rows = []
    for label, Q in (("uniform random", uniform), ("on the queries' lines", near)):
        rate, decided, agree = {"cuboids": 0.0, "cloud": 0.0}, {}, []
        for cuboids, cloud in list(scenes.values())[:: max(1, len(scenes) // 8)]:
            answers = []
            for name, sc in (("cuboids", cuboids), ("cloud", cloud)):
                checker.set_scene(sc)
                checker.check_configs(Q[:64])
                best = np.inf
                for _ in range(2):
                    t = time.perf_counter()
                    ok = checker.check_configs(Q)
                    best = min(best, time.perf_counter() - t)
                rate[name] += best
                decided.setdefault(name, []).append(float((checker.spheres.classify(Q) != -1).mean()))
                answers.append(ok)
            agree.append(float((answers[0] == answers[1]).mean()))
        n = len(decided["cuboids"])
        rows.append([label, f"{n * len(Q) / rate['cuboids']:,.0f}", f"{n * len(Q) / rate['cloud']:,.0f}",
                     f"{rate['cuboids'] / rate['cloud']:.2f}", f"{np.mean(decided['cuboids']):.3f}",
                     f"{np.mean(decided['cloud']):.3f}", f"{np.mean(agree):.4f}"])
    print()
    print(f"check_configs, two-tier, {args.threads} thread(s), {len(Q):,} configurations per scene:")
    print(md_table(["configurations", "cuboids /s", "cloud /s", "cloud x cuboids", "sphere tier decides (cuboids)",
                    "(cloud)", "same answer"], rows, "lrrrrrr"))
    if args.no_plans:
        return 0

    # --- planning ------------------------------------------------------------------------------
    truth = CollisionChecker(threads=args.threads, tier="drake")
    spec = PlannerSpec.from_dict({"name": "hybrid"})
    planner = make_planner(spec, checker)
    res, statuses, cloud_status, ends_ok = {}, {}, [], []
    for i, (family, scene, q) in enumerate(queries):
        cuboids, cloud = scenes[id(scene)]
        truth.set_scene(cuboids)
        for name, sc in (("cuboids", cuboids), ("cloud", cloud)):
            checker.set_scene(sc)
            torch.manual_seed(i)
            t = time.perf_counter()
            r = planner.plan(q.q_start, q.q_goal)
            dt = time.perf_counter() - t
            ok = r.status == "success"
            bad = ok and truth_violations(truth, r.keypoints, args.truth_step)
            res.setdefault((family, name), []).append((ok, dt, bad))
            statuses.setdefault(name, {}).setdefault(r.status, 0)
            statuses[name][r.status] += 1
            if name == "cloud":
                cloud_status.append(r.status)
                ends_ok.append((res[(family, "cuboids")][-1][0], ok))
        print(f"  {i + 1}/{len(queries)} {family}: cuboids {res[(family, 'cuboids')][-1][0]}, cloud "
              f"{res[(family, 'cloud')][-1][0]}", file=sys.stderr, flush=True)
    rows = []
    fams = list(dict.fromkeys(f for f, _, _ in queries)) + ["all"]
    for family in fams:
        a, b = ([x for (f, n), v in res.items() if n == name and family in ("all", f) for x in v]
                for name in ("cuboids", "cloud"))
        sa, sb = np.mean([x[0] for x in a]), np.mean([x[0] for x in b])
        ta = np.median([x[1] for x in a])
        tb = np.median([x[1] for x in b])
        both = [y[1] / x[1] for x, y in zip(a, b) if x[0] and y[0]]
        rows.append([family, len(a), f"{100 * sa:.0f}%", f"{100 * sb:.0f}%", f"{ta:.3f}", f"{tb:.3f}",
                     f"{np.median(both):.2f} ({len(both)})" if both else "-", sum(x[2] for x in a),
                     sum(x[2] for x in b)])
    print()
    print(f"hybrid planner, the same blocked queries; ground truth: every plan re-checked against the true cuboids "
          f"by Drake alone every {args.truth_step:g} rad:")
    print(md_table(["family", "queries", "success (cuboids)", "(cloud)", "median s (cuboids)", "(cloud)",
                    "cloud x cuboids, paired median (queries both solved)", "touch a true cuboid (cuboids)", "(cloud)"], rows, "lrrrrrrrr"))
    valid = [i for i, s in enumerate(cloud_status) if s not in ("start_invalid", "goal_invalid")]
    if valid:
        a = np.mean([ends_ok[i][0] for i in valid])
        b = np.mean([ends_ok[i][1] for i in valid])
        print(f"the {len(valid)} queries whose ends are free among the balls: success {100 * a:.0f}% (cuboids), "
              f"{100 * b:.0f}% (cloud)")
    for name, counts in statuses.items():
        print(f"statuses ({name}): " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    print(f"\n{time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
