"""The hybrid planner against RRTConnect + simplify, interleaved query by query; prints a table.

Every planner plans each query in turn before the next query starts (the order rotated from query
to query), in one process on one checker, so a noisy machine slows them alike (the shoot-out of ``nicol-drake evaluate`` runs one
planner over all queries, then the next). Queries: the evaluation's own selection from a
dataset's test split (``EvalConfig(seed=...)``), its first ``--queries`` whose straight line is
blocked. Columns: success, median / mean / 90th-percentile time (s), median time and median
per-query time as multiples of RRTConnect's, median length against RRTConnect's, which planner
made the plans (direct / diffusion / backup), how many successes were certified.

    python experiments/bench_hybrid.py --data data/families_2400x3 --queries 76 \\
        --spec 'default={"name": "hybrid"}' \\
        --spec 'no-check-student={"name": "hybrid", "diffusion": {"check_student": false}}'

Each ``--spec`` is ``label=JSON`` (a :class:`~nicol_drake.planning.PlannerSpec` mapping);
``rrtconnect`` (the baseline, ``PlannerSpec("rrtconnect")``) always runs first on each query.
``--threads`` sets torch's and the checker's threads (1 by default, as the planners' default).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import (
    blocked_test_queries,
    md_header,
    paired_median_ratio,
    planner_spec,
    query_arguments,
    set_query_scene,
    write_json,
)


def main(argv=None) -> None:
    ap = query_arguments(argparse.ArgumentParser(description=__doc__.splitlines()[0]), 76)
    ap.add_argument("--spec", action="append", default=[], help="label=JSON planner spec (repeatable)")
    ap.add_argument("--json", help="write every query's rows here")
    args = ap.parse_args(argv)
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning.registry import PlannerSpec, make_planner

    specs = [("rrtconnect", PlannerSpec("rrtconnect"))] + [planner_spec(s) for s in args.spec or ['hybrid={"name": "hybrid"}']]
    q, blocked = blocked_test_queries(args)
    checker = CollisionChecker()
    planners = [(label, make_planner(spec, checker)) for label, spec in specs]
    rows = {label: [] for label, _ in planners}
    t_all = time.perf_counter()
    for n, i in enumerate(blocked):
        set_query_scene(checker, q, i)
        for label, planner in planners[n % len(planners):] + planners[: n % len(planners)]:  # rotated
            t = time.perf_counter()
            res = planner.plan(q["start"][i], q["goal"][i])
            rows[label].append({"query": int(i), "family": str(q["family"][i]), "success": bool(res.success),
                                "certified": bool(res.certified), "time": time.perf_counter() - t,
                                "length": float(res.length) if res.success else None, "planner": res.planner,
                                "times": {k: float(v) for k, v in res.times.items()}})
    base = rows["rrtconnect"]
    t_base = np.array([r["time"] for r in base])
    print(f"{len(blocked)} blocked test queries of {args.data}, planners interleaved per query "
          f"({time.perf_counter() - t_all:.0f} s)\n")
    print(md_header(["planner", "success", "certified", "median time (s)", "mean (s)", "p90 (s)", "median x RRTConnect",
                     "median of per-query x", "median length x RRTConnect", "made by"], "lrrrrrrrrl"))
    for label, rs in rows.items():
        t = np.array([r["time"] for r in rs])
        ok = [r["success"] for r in rs]
        lr, _ = paired_median_ratio(rs, base, "length")
        made = {}
        for r in rs:
            made[r["planner"]] = made.get(r["planner"], 0) + 1
        print(f"| {label} | {100 * np.mean(ok):.1f}% | {sum(r['certified'] for r in rs if r['success'])} "
              f"| {np.median(t):.3f} | {t.mean():.3f} | {np.percentile(t, 90):.3f} | {np.median(t) / np.median(t_base):.2f} "
              f"| {np.median(t / t_base):.2f} | {lr:.2f} | {', '.join(f'{k} {v}' for k, v in sorted(made.items()))} |")
    if args.json:
        write_json(args.json, {"data": args.data, "specs": {label: spec.to_dict() for label, spec in specs}, "rows": rows})


if __name__ == "__main__":
    main()
