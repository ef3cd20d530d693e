"""Where each planner's time goes: the per-stage split of ``PlanResult.times``, quiet and loaded.

The same seeded blocked side-grasp queries of the scene families are planned by each planner
(one thread everywhere; the planners interleaved query by query, ``--rounds`` times), first with
nothing else running, then with ``--busy`` processes spinning on the CPU beside it. For each planner and condition it prints the success and the
median of every stage over the queries: ``inference`` (the network), ``collision`` (checks and
certification outside OMPL), ``numeric`` (the numeric planner's whole call, with OMPL's
``planning`` and ``simplification`` inside it), ``smoothing``, ``retreat``, ``repair``, and
``other`` (the total less the stages: the Python between them), then the loaded / quiet ratio
of the median total.

    python experiments/bench_split.py --per-family 5 --busy 2 --rounds 3      # ~2 min on 2 cores
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import busy, family_scene, md_table, pin_threads, quiet_drake  # noqa: E402

#: Stages that add up to the total (``planning`` and ``simplification`` are inside ``numeric``).
STAGES = ("inference", "collision", "numeric", "smoothing", "retreat", "repair")


def family_queries(per_family: int, seed: int):
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES

    sampler = QuerySampler(CollisionChecker(threads=1))
    out = []
    for k, family in enumerate(SCENE_FAMILIES):
        for s in range(per_family):
            rng = np.random.default_rng([seed, k, s])
            drawn = family_scene(rng, family)
            sampler.set_scene(drawn)
            q = sampler.sample(rng, 1, blocked_fraction=1.0)[0]
            out.append((family, drawn.scene, q))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-family", type=int, default=5, help="blocked queries per family")
    ap.add_argument("--planner", action="append",
                    help='LABEL=JSON of a PlannerSpec (default: rrtconnect, native_rrtconnect, hybrid, diffusion)')
    ap.add_argument("--busy", type=int, default=2, help="spinning processes of the loaded run")
    ap.add_argument("--rounds", type=int, default=3, help="times every query is planned by every planner")
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)
    pin_threads(1)
    quiet_drake()
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning import PlannerSpec, make_planner

    specs = {}
    for item in args.planner or ['rrtconnect={"name": "rrtconnect", "numeric": {"time_budget": 5.0}}',
                                 'native_rrtconnect={"name": "native_rrtconnect", "numeric": {"time_budget": 5.0}}',
                                 'hybrid={"name": "hybrid"}', 'diffusion={"name": "diffusion"}']:
        label, _, text = item.partition("=")
        specs[label] = PlannerSpec.from_dict(json.loads(text))
    t0 = time.perf_counter()
    queries = family_queries(args.per_family, args.seed)
    checker = CollisionChecker(threads=1)
    planners = {label: make_planner(spec, checker) for label, spec in specs.items()}
    for planner in planners.values():  # warm: first calls compile and load
        checker.set_scene(queries[0][1])
        planner.plan(queries[0][2].q_start, queries[0][2].q_goal)
    results = {}
    for condition, load in (("quiet", 0), (f"{args.busy} busy", args.busy)):
        with busy(load):
            for _ in range(args.rounds):
                for i, (_, scene, q) in enumerate(queries):  # the planners interleaved query by query
                    checker.set_scene(scene)
                    for label, planner in planners.items():
                        torch.manual_seed(i)
                        r = planner.plan(q.q_start, q.q_goal)
                        results.setdefault((label, condition), []).append(r)
    rows = []
    medians = {}
    for (label, condition), rs in results.items():
        times = {k: np.array([r.times[k] for r in rs]) for k in (*STAGES, "planning", "simplification", "total")}
        other = times["total"] - sum(times[k] for k in STAGES)
        medians[(label, condition)] = float(np.median(times["total"]))
        lengths = [r.length for r in rs if r.success]
        rows.append([label, condition, f"{100 * np.mean([r.success for r in rs]):.0f}%",
                     f"{np.median(lengths):.3f}" if lengths else "-", f"{1e3 * np.median(times['total']):.1f}"]
                    + [f"{1e3 * np.median(times[k]):.1f}" for k in (*STAGES, "planning", "simplification")]
                    + [f"{1e3 * np.median(other):.1f}"])
    print(f"{len(queries)} blocked side-grasp queries ({args.per_family} per family), {args.rounds} rounds, the "
          f"planners interleaved query by query, one thread (OMPL unseeded); medians in ms over the queries and "
          f"rounds (each stage's own median, so they need not add up to the total's):")
    print(md_table(["planner", "machine", "success", "median length rad", "total", *STAGES, "OMPL planning",
                    "OMPL simplification", "other"], rows, "llrr" + "r" * (len(STAGES) + 4)))
    print()
    base = next(iter(planners))
    for label in planners:
        q, b = medians[(label, "quiet")], medians[(label, f"{args.busy} busy")]
        print(f"{label}: median total {1e3 * q:.1f} ms quiet ({q / medians[(base, 'quiet')]:.2f}x {base}'s), "
              f"{1e3 * b:.1f} ms with {args.busy} busy processes ({b / q:.2f}x quiet)")
    print(f"\n{time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
