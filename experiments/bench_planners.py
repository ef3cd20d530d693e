"""Compare the numeric planners on random queries in random scenes; prints a Markdown table.

Query ``i`` draws a scene with :func:`nicol_drake.scene.sample_scene` (3-4 cuboids) and a start
and goal uniformly inside the joint limits, both collision-free. Queries whose straight segment
is blocked are preferred: up to ``--tries`` collision-free pairs are drawn and the first blocked
one is used; if none is blocked the last pair is used (every planner then returns the straight
line; the table reports how many queries were blocked). All draws come from
``numpy.random.default_rng(--seed)``, and query ``i`` seeds OMPL with ``--seed + i``.

Planners (each with ``--time-budget`` seconds):

- ``RRTConnect+simplify``: stops at its first solution, then OMPL's path simplifier;
- ``PRM* / AORRTC / BIT*``: optimise path length for the whole budget, not simplified
  (``--simplify-all`` simplifies them too).

Columns: success rate; median and 90th-percentile wall time of a query (all queries, failed
ones included); median path length (rad, successes); median ratio of a planner's length to the
shortest any planner found for that query; queries whose path failed the dense re-check.

The default (100 queries, 1 s) takes about 5-6 minutes on two cores (three planners use their
whole budget on each blocked query). Run::

    python experiments/bench_planners.py [--n 100] [--seed 0] [--time-budget 1.0] [--json out.json]
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np
from common import md_header, write_json

from nicol_drake.collision import CollisionChecker, home_is_free
from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import sample_scene

logger = logging.getLogger("bench_planners")

#: (label, planner name, simplify by default, restarts: the shortest of this many seeded plans)
PLANNER_SPECS = (
    ("RRTConnect+simplify", "rrtconnect", True, 1),
    ("RRTConnect+simplify, best of 3 (dataset default)", "rrtconnect", True, 3),
    ("PRM*", "prmstar", False, 1),
    ("AORRTC", "aorrtc", False, 1),
    ("BIT*", "bitstar", False, 1),
)


def random_valid_configs(checker, rng, n: int, batch: int = 256) -> np.ndarray:
    """``n`` configurations (n, 8), uniform in the joint limits and collision-free."""
    out = []
    while sum(len(o) for o in out) < n:
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(batch, len(ARM_LOWER)))
        out.append(Q[checker.check_configs(Q)])
    return np.vstack(out)[:n]


def draw_query(checker, rng, tries: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """A start and goal in the checker's scene; prefers a pair whose straight line is blocked."""
    Q = random_valid_configs(checker, rng, 2 * tries)
    for k in range(tries):
        q_start, q_goal = Q[2 * k], Q[2 * k + 1]
        if not checker.check_path([q_start, q_goal]):
            return q_start, q_goal, True
    return q_start, q_goal, False


def summarise(rows: list[dict], labels: list[str]) -> list[dict]:
    best = []
    for row in rows:
        lengths = [row[lab]["length"] for lab in labels if row[lab]["success"]]
        best.append(min(lengths) if lengths else np.nan)
    table = []
    for lab in labels:
        res = [row[lab] for row in rows]
        ok = np.array([r["success"] for r in res])
        times = np.array([r["total_time"] for r in res])
        lengths = np.array([r["length"] for r in res])
        ratios = np.array([r["length"] / b if r["success"] and b > 0 else np.nan
                           for r, b in zip(res, best)])
        table.append({
            "planner": lab, "success_rate": float(ok.mean()) if len(ok) else np.nan,
            "median_time": float(np.median(times)), "p90_time": float(np.percentile(times, 90)),
            "median_length": float(np.median(lengths[ok])) if ok.any() else np.nan,
            "median_ratio": float(np.nanmedian(ratios)) if np.isfinite(ratios).any() else np.nan,
            "path_invalid": int(sum(r["status"] == "path_invalid" for r in res)),
        })
    return table


def markdown(table: list[dict], n: int, blocked: int, time_budget: float) -> str:
    lines = [f"{n} queries ({blocked} with a blocked straight line), time budget {time_budget:g} s",
             "",
             md_header(["planner", "success", "median time (s)", "p90 time (s)", "median length (rad)", "length / best",
                        "path_invalid"], "lllllll")]
    for t in table:
        lines.append(f"| {t['planner']} | {t['success_rate']:.1%} | {t['median_time']:.3f} | "
                     f"{t['p90_time']:.3f} | {t['median_length']:.2f} | {t['median_ratio']:.2f} | "
                     f"{t['path_invalid']} |")
    return "\n".join(lines)


def dataset_plan(checker, q_start, q_goal, planner: str, args, i: int, restarts: int) -> dict:
    """One query planned as the dataset generator plans it (straight line when free, else the
    shortest of ``restarts`` seeded plans that passes the 0.005 rad check), with this budget."""
    from nicol_drake.data.generate import DatasetConfig, plan_query, straight_line_free

    config = DatasetConfig(numeric=PlannerSettings(planner=planner, time_budget=args.time_budget, simplify_time=5.0),
                           restarts=restarts)
    t = time.perf_counter()
    direct = straight_line_free(checker, q_start, q_goal)
    seeds = [(args.seed + i + 1_000_003 * r) % (2**31 - 2) for r in range(restarts)]
    best, stats = plan_query(checker, config, q_start, q_goal, direct, seeds)
    total = time.perf_counter() - t
    return {"status": "success" if best is not None else "no_plan_found", "success": best is not None,
            "length": best.length if best is not None else float("nan"), "total_time": total,
            "planning_time": stats["planning_time"], "num_collision_checks": stats["num_collision_checks"],
            "waypoints": len(best.keypoints) if best is not None else 0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100, help="number of queries (default 100)")
    ap.add_argument("--seed", type=int, default=0, help="seed of scenes, queries and OMPL")
    ap.add_argument("--time-budget", type=float, default=1.0, help="seconds per planner call")
    ap.add_argument("--tries", type=int, default=20, help="pairs drawn per query to find a blocked one")
    ap.add_argument("--simplify-all", action="store_true", help="simplify the optimising planners too")
    ap.add_argument("--json", help="write the per-query rows and the table to this file")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args()
    if args.n < 1:
        ap.error("--n must be >= 1")
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")

    rng = np.random.default_rng(args.seed)
    checker = CollisionChecker()
    labels = [lab for lab, _, _, _ in PLANNER_SPECS]
    rows, blocked = [], 0
    t_begin = time.perf_counter()
    for i in range(args.n):
        scene = sample_scene(rng, is_valid=home_is_free)
        checker.set_scene(scene)
        q_start, q_goal, is_blocked = draw_query(checker, rng, args.tries)
        blocked += is_blocked
        row = {"query": i, "blocked": is_blocked, "scene": scene.to_dict(),
               "q_start": q_start.tolist(), "q_goal": q_goal.tolist()}
        for label, name, simplify, restarts in PLANNER_SPECS:
            if restarts > 1:  # the dataset's own planning of a query (generate.plan_query)
                row[label] = dataset_plan(checker, q_start, q_goal, name, args, i, restarts)
                continue
            settings = PlannerSettings(planner=name, time_budget=args.time_budget,
                                       simplify=simplify or args.simplify_all,
                                       seed=(args.seed + i) % (2**31 - 2))
            res = NumericPlanner(checker, settings).plan(q_start, q_goal)
            row[label] = {"status": res.status, "success": res.success, "length": res.length,
                          "total_time": res.times["total"], "planning_time": res.times["planning"],
                          "num_collision_checks": res.statistics["num_collision_checks"], "waypoints": len(res.keypoints)}
        rows.append(row)
        logger.info("query %d/%d (%s): %s", i + 1, args.n, "blocked" if is_blocked else "free",
                    ", ".join(f"{lab} {row[lab]['status']}" for lab in labels))
    table = summarise(rows, labels)
    print(markdown(table, args.n, blocked, args.time_budget))
    print(f"\n({time.perf_counter() - t_begin:.0f} s)")
    if args.json:
        write_json(args.json, {"args": vars(args), "table": table, "rows": rows}, indent=1)


if __name__ == "__main__":
    main()
