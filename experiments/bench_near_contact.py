"""Queries whose start or goal is closer than the clearance floor: planned with a local floor.

Fresh seeded side-grasp queries of each scene family are drawn (the project's query sampler,
no padding) until ``--per-family`` of them have an end that is collision-free but closer than
the checker's 1 mm floor (the sampler's grasps touch their objects). Each such query is planned
side by side with ``near_contact`` on (the default: a departure / approach segment with a local
floor of half the end's clearance, :mod:`nicol_drake.planning.near_contact`) and off (the
planner's own answer). Every returned plan is re-checked by Drake alone every ``--truth-step`` rad
and timed with TOPPRA, its spline certified with the same floors.

    python experiments/bench_near_contact.py --per-family 25      # ~5 min on 2 cores
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import family_scene, md_table, pin_threads, quiet_drake  # noqa: E402


def near_contact_queries(checker, family: str, wanted: int, seed: int, max_scenes: int):
    """``(queries, drawn)``: up to ``wanted`` (scene, query, [(end, clearance)]) with a near-contact
    end, and how many queries were drawn to find them."""
    from nicol_drake.planning.near_contact import below_floor
    from nicol_drake.queries import QuerySampler

    sampler = QuerySampler(checker)
    out, drawn = [], 0
    for k in range(max_scenes):
        rng = np.random.default_rng([seed, k])
        fs = family_scene(rng, family)
        sampler.set_scene(fs)
        for q in sampler.sample(rng, 10):
            drawn += 1
            ends = [(w, c) for w, c in (("start", below_floor(checker, q.q_start)),
                                        ("goal", below_floor(checker, q.q_goal))) if c is not None]
            if ends:
                out.append((fs.scene, q, ends))
                if len(out) >= wanted:
                    return out, drawn
    return out, drawn


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-family", type=int, default=25, help="near-contact queries per family")
    ap.add_argument("--families", default="tabletop,clutter,shelf,bin")
    ap.add_argument("--planner", default="hybrid", help="planner name")
    ap.add_argument("--truth-step", type=float, default=0.0005, help="ground-truth sample step (rad)")
    ap.add_argument("--max-scenes", type=int, default=2000, help="scenes drawn per family at most")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)
    pin_threads(1)
    quiet_drake()
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.collision.paths import interpolate_path
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.timing import time_parameterize

    t0 = time.perf_counter()
    checker = CollisionChecker(threads=1)
    truth = CollisionChecker(threads=1, tier="drake")
    planners = {"near_contact on": make_planner(PlannerSpec(args.planner), checker),
                "off": make_planner(PlannerSpec(args.planner, near_contact=False), checker)}
    rows, floors, reasons = [], [], {}
    for fi, family in enumerate(args.families.split(",")):
        queries, drawn = near_contact_queries(checker, family, args.per_family, args.seed + fi, args.max_scenes)
        res = {name: [] for name in planners}
        for i, (scene, q, ends) in enumerate(queries):
            checker.set_scene(scene)
            truth.set_scene(scene)
            for name, planner in planners.items():
                torch.manual_seed(i)
                t = time.perf_counter()
                r = planner.plan(q.q_start, q.q_goal)
                dt = time.perf_counter() - t
                touch = timed_ok = False
                if r.success:
                    touch = not bool(truth.check_configs(interpolate_path(r.keypoints, args.truth_step)).all())
                    timed = time_parameterize(r.keypoints, checker=checker, floors=r.segment_floors())
                    timed_ok = timed.success and timed.certified
                    if name == "near_contact on":
                        floors += list(r.local_floors.values())
                elif name == "near_contact on":
                    reasons[r.reason[:90]] = reasons.get(r.reason[:90], 0) + 1
                res[name].append((r.success, dt, touch, timed_ok))
            print(f"  {family} {i + 1}/{len(queries)}: ends {[(w, round(1e3 * c, 2)) for w, c in ends]} mm: "
                  + ", ".join(f"{n} {v[-1][0]}" for n, v in res.items()), file=sys.stderr, flush=True)
        for name, v in res.items():
            if not v:
                continue
            rows.append([family, name, f"{len(v)} of {drawn} drawn", f"{100 * np.mean([x[0] for x in v]):.1f}%",
                         f"{np.median([x[1] for x in v]):.3f}", sum(x[3] for x in v), sum(x[2] for x in v)])
    print(f"queries with a collision-free end closer than the {1e3 * checker.clearance_floor:g} mm floor, "
          f"planner {args.planner}; ground truth every {args.truth_step:g} rad by Drake alone:")
    print(md_table(["family", "near_contact", "queries", "planned", "median s", "timed and certified",
                    "touching (Drake, every step)"], rows, "llrrrrr"))
    if floors:
        print(f"local floors: {1e3 * min(floors):.3f} to {1e3 * max(floors):.3f} mm (median "
              f"{1e3 * np.median(floors):.3f} mm) over {len(floors)} near-contact ends planned")
    for why, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
        print(f"not planned ({n}): {why}")
    print(f"\n{time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
