"""The two-tier, certified checker against Drake alone, side by side in one run.

Prints: exactness on random configurations (random tabletop scenes and shelf scenes of 2 cm
boards), configurations per second of each tier, the diffusion planner's candidate batches and
RRTConnect queries (two-tier vs ``tier="drake"``, both certified), the certification time of a
2.5 rad path in free space, and how many returned plans collide when re-checked by Drake alone
every 0.0005 rad. Run: ``python experiments/bench_certified.py [--scenes 100 --configs 2000]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import best_rate as rate
from common import md_header

from nicol_drake.collision import CollisionChecker, home_is_free
from nicol_drake.robot import ARM_LOWER, ARM_UPPER, HOME
from nicol_drake.scene import Cuboid, Scene, sample_scene


def shelf_scene(rng) -> Scene:
    """Two compartments of 2 cm boards in front of NICOL, at a random place on the table."""
    x = rng.uniform(0.45, 0.6)
    y = rng.uniform(-0.55, -0.25)
    z0, h, w, d, t = 0.8, 0.25, 0.45, 0.3, 0.02
    boards = [("bottom", (d, w, t), (x, y, z0 + t / 2)), ("middle", (d, w, t), (x, y, z0 + h)),
              ("top", (d, w, t), (x, y, z0 + 2 * h)), ("left", (d, t, 2 * h), (x, y - w / 2, z0 + h)),
              ("right", (d, t, 2 * h), (x, y + w / 2, z0 + h)), ("back", (t, w, 2 * h), (x + d / 2, y, z0 + h))]
    return Scene(cuboids=[Cuboid(n, s, c) for n, s, c in boards])


def exactness(args, rng):
    two, drake = CollisionChecker(), CollisionChecker(tier="drake")
    total = wrong = decided = 0
    for s in range(args.scenes):
        scene = sample_scene(np.random.default_rng(s), is_valid=home_is_free) if s % 4 else shelf_scene(np.random.default_rng(s))
        two.set_scene(scene)
        drake.set_scene(scene)
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(args.configs, 8))
        before = two.num_drake_checks
        wrong += int(np.count_nonzero(two.check_configs(Q) != drake.check_configs(Q)))
        decided += len(Q) - (two.num_drake_checks - before)
        total += len(Q)
    print(f"exactness: {total} random configurations in {args.scenes} scenes (every 4th a shelf of 2 cm boards): "
          f"{wrong} differ from Drake; the sphere tier decided {decided / total:.1%} of them")


def throughput(rng):
    scene = sample_scene(np.random.default_rng(3), is_valid=home_is_free)
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(100_000, 8))
    rows = []
    for threads in (1, 2):
        two = CollisionChecker(scene, threads=threads)
        drake = CollisionChecker(scene, threads=threads, tier="drake")
        two.spheres.classify(Q[:10])
        rows.append((threads, rate(lambda: two.spheres.classify(Q), len(Q)), rate(lambda: two.check_configs(Q), len(Q)),
                     rate(lambda: drake.check_configs(Q[:20000]), 20000, 1)))
    print(md_header(["threads", "sphere tier (configs/s)", "two-tier check_configs", "Drake only", "two-tier x Drake"],
                    "rrrrr"))
    for th, s, t, d in rows:
        print(f"| {th} | {s:,.0f} | {t:,.0f} | {d:,.0f} | {t / d:.1f} |")


def candidate_batches(rng):
    """32 candidates of 3 keypoints around free configurations, as the diffusion planner checks."""
    scene = sample_scene(np.random.default_rng(1), is_valid=home_is_free)
    two, drake = CollisionChecker(scene), CollisionChecker(scene, tier="drake")
    free = [q for q in rng.uniform(ARM_LOWER, ARM_UPPER, size=(4000, 8)) if two.check_config(q)]
    batches = []
    for b in range(10):
        batch = []
        for k in range(32):
            a = free[(b * 32 + k) % len(free)]
            g = free[(b * 32 + k + 7) % len(free)]
            mid = (a + g) / 2 + rng.normal(0, 0.2, 8)
            batch.append(np.array([a, np.clip(mid, ARM_LOWER, ARM_UPPER), g]))
        batches.append(batch)
    two.check_paths(batches[0])
    t_two = rate(lambda: [two.check_paths(b) for b in batches], len(batches), 1)
    t_drake = rate(lambda: [drake.check_paths(b) for b in batches], len(batches), 1)
    t_sampled = rate(lambda: [drake.check_paths_sampled(b, 0.05) for b in batches], len(batches), 1)
    a = np.concatenate([two.check_paths(b) for b in batches[:3]])
    d = np.concatenate([drake.check_paths(b) for b in batches[:3]])
    frac = np.mean([two.check_paths(b).mean() for b in batches])
    # both tiers only ever certify free motions; near contact their step budgets can differ
    print(f"diffusion candidate batches (32 x 3 keypoints, {frac:.0%} certified): two-tier {t_two:.1f} batches/s, "
          f"Drake-only certified {t_drake:.1f}/s ({t_two / t_drake:.1f}x), Drake sampled at 0.05 rad (no proof) "
          f"{t_sampled:.1f}/s; of {len(a)} candidates certified by one tier only: two-tier {int(np.sum(a & ~d))}, "
          f"Drake-only {int(np.sum(d & ~a))}")


def rrtconnect_queries(rng, n):
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings
    from nicol_drake.robot.ik import SideGraspSampler

    times = {"two-tier": [], "drake": []}
    blocked = []
    plans = []
    for q in range(n):
        scene = sample_scene(np.random.default_rng(100 + q), is_valid=home_is_free) if q % 2 else shelf_scene(np.random.default_rng(100 + q))
        checkers = {"two-tier": CollisionChecker(scene), "drake": CollisionChecker(scene, tier="drake")}
        sampler = SideGraspSampler(checkers["two-tier"])
        a, b = (s.q for s in sampler.sample(np.random.default_rng(q), 2))
        for name, c in checkers.items():
            t = time.perf_counter()
            res = NumericPlanner(c, PlannerSettings(seed=q, time_budget=10.0)).plan(a, b)
            times[name].append(time.perf_counter() - t)
            if name == "two-tier":
                blocked.append(not res.statistics["straight_line"])
                if res.success:
                    plans.append((scene, res.path))
    m2, md = np.median(times["two-tier"]), np.median(times["drake"])
    print(f"RRTConnect + simplify, {n} side-grasp queries (half in shelves): median {m2 * 1e3:.1f} ms two-tier, "
          f"{md * 1e3:.1f} ms Drake-only ({md / m2:.1f}x)")
    blocked = np.array(blocked)
    if blocked.any():
        b2, bd = np.median(np.array(times["two-tier"])[blocked]), np.median(np.array(times["drake"])[blocked])
        print(f"  the {int(blocked.sum())} whose straight line is blocked: median {b2 * 1e3:.1f} ms two-tier, "
              f"{bd * 1e3:.1f} ms Drake-only ({bd / b2:.1f}x)")
    return plans


def dense_recheck(plans):
    drake = CollisionChecker(tier="drake")
    bad = 0
    for scene, path in plans:
        drake.set_scene(scene)
        bad += int(not drake.check_paths_sampled([path], 0.0005)[0])
    print(f"returned plans re-checked by Drake alone every 0.0005 rad: {bad} of {len(plans)} collide")


def free_path_certification():
    c = CollisionChecker()
    rng = np.random.default_rng(0)
    qa = HOME.copy()
    for _ in range(10000):  # a 2.5 rad segment from HOME, inside the limits, certified free
        d = rng.normal(size=8)
        qb = qa + 2.5 * d / np.linalg.norm(d)
        if np.all((qb >= ARM_LOWER) & (qb <= ARM_UPPER)) and c.certify_path(np.array([qa, qb])).certified:
            break
    path = np.array([qa, qb])
    c.certify_path(path)
    ms = 1e3 / rate(lambda: c.certify_path(path), 1, 20)
    cert = c.certify_path(path)
    print(f"certification of a {np.linalg.norm(qb - qa):.2f} rad free path (no obstacles but NICOL itself): "
          f"{ms:.2f} ms ({cert.sphere_steps} sphere steps, {cert.drake_steps} Drake steps)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=100)
    ap.add_argument("--configs", type=int, default=2000)
    ap.add_argument("--queries", type=int, default=20)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    exactness(args, rng)
    throughput(rng)
    candidate_batches(rng)
    free_path_certification()
    plans = rrtconnect_queries(rng, args.queries)
    dense_recheck(plans)


if __name__ == "__main__":
    main()
