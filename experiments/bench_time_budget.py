"""What a time budget costs the network planner alone: success and time, with and without.

Two query sets in seeded scenes of the four families: blocked side-grasp queries (what the
network was trained on) and pairs of random collision-free configurations (what it was not:
most of them fail). The planner alone (``diffusion``, the shipped checkpoint) plans each query
with every ``--budgets`` value (``none``: no budget), interleaved query by query, one thread;
it prints per set and budget the success rate, the median time, and the median time of the
queries that failed.

    python experiments/bench_time_budget.py --scenes 3 --queries 4 --budgets none,0.3,0.5,1.0
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import md_table, pin_threads, quiet_drake  # noqa: E402


def random_pairs(checker, rng, n: int):
    """``n`` (start, goal) pairs of random collision-free configurations within the limits."""
    from nicol_drake.robot import ARM_LOWER, ARM_UPPER

    out = []
    while len(out) < n:
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, (64, 8))
        free = Q[checker.check_configs(Q)]
        for k in range(0, len(free) - 1, 2):
            if len(out) < n:
                out.append((free[k], free[k + 1]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=3, help="seeded scenes per family")
    ap.add_argument("--queries", type=int, default=4, help="queries of each set per scene")
    ap.add_argument("--budgets", default="none,0.3,0.5,1.0", help="comma-separated seconds, 'none' for no budget")
    ap.add_argument("--seed", type=int, default=300)
    args = ap.parse_args(argv)
    pin_threads(1)
    quiet_drake()
    import torch
    from bench_perception import queries_of

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning import PlannerSpec, make_planner

    budgets = [None if b == "none" else float(b) for b in args.budgets.split(",")]
    checker = CollisionChecker(threads=1)
    planners = {b: make_planner(PlannerSpec.from_dict({"name": "diffusion", "diffusion": {"time_budget": b}}), checker)
                for b in budgets}
    rows = {(kind, b): [] for kind in ("side grasps, blocked", "random configurations") for b in budgets}
    rng = np.random.default_rng(args.seed)
    warm = False
    for batch in queries_of(args.scenes, args.queries, args.seed):
        scene = batch[0][2]
        checker.set_scene(scene)
        sets = {"side grasps, blocked": [(q.q_start, q.q_goal) for _, _, _, q in batch],
                "random configurations": random_pairs(checker, rng, len(batch))}
        if not warm:  # the first call pays the networks' tracing
            for p in planners.values():
                p.plan(*sets["side grasps, blocked"][0])
            warm = True
        for kind, queries in sets.items():
            for a, b in queries:
                for budget, planner in planners.items():
                    torch.manual_seed(0)
                    t = time.perf_counter()
                    r = planner.plan(a, b)
                    rows[(kind, budget)].append((r.status == "success", time.perf_counter() - t))
        print(f"{len(rows[('side grasps, blocked', budgets[0])])} queries of each set", file=sys.stderr, flush=True)
    table = []
    for (kind, budget), res in rows.items():
        ok = np.array([s for s, _ in res])
        t = np.array([x for _, x in res])
        table.append([kind, "none" if budget is None else f"{budget:g} s", len(res), f"{100 * ok.mean():.1f}%",
                      f"{np.median(t):.3f}", f"{np.median(t[~ok]):.3f}" if (~ok).any() else "-",
                      f"{t.max():.3f}"])
    print("The network planner alone (`diffusion`, shipped checkpoint), one thread, the budgets interleaved "
          "query by query:\n")
    print(md_table(["queries", "time budget", "n", "success", "median s", "median s of the failures", "max s"],
                   table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
