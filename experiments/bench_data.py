"""Data-generation throughput: plans per second per core with the default dataset config, and
the projected time of the paper's 5,000 scenes x 20 plans on this machine.

Runs ``--scenes`` scenes in this process (one core, no Ray) and, side by side, the same scenes
with ``restarts=1`` (a single RRTConnect + simplify per query) as the baseline. With ``--screen``
the baseline is instead the default config with the edge screening of
:meth:`~nicol_drake.collision.CollisionChecker.check_edge` switched off (same plans, since the
answers are the same). ``--family`` draws every scene from one scene family. With
``--label-planner JSON`` (a learned planner's spec, ``DatasetConfig.label_planner``) the baseline
is the default config and the second row labels the blocked queries with that planner; the
table then adds the median length of the blocked plans and, over the queries both rows drew,
the median of the per-query length ratios against the baseline, and the median and 25th
percentile over the blocked plans of their smallest clearance along the dense path (measured
outside the timed part); ``--label-clearance M`` adds a third row, the label planner with
``DatasetConfig.label_clearance`` M. Run: ``python experiments/bench_data.py [--scenes 6]
[--plans-per-scene 10] [--cores 2] [--screen] [--family shelf] [--label-planner '{"name":
"hybrid"}' [--label-clearance 0.008]]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from common import md_header, ratio

from nicol_drake.collision import CollisionChecker
from nicol_drake.data.dataset import scene_from_arrays
from nicol_drake.data.generate import DatasetConfig, generate_shard


def smallest_clearance(arrays, k: int, checker: CollisionChecker) -> float:
    """The smallest clearance (m) along plan ``k``'s dense path of a shard (ends excluded)."""
    from nicol_drake.data.storage import unragged

    checker.set_scene(scene_from_arrays(arrays, int(arrays["plans/scene"][k])))
    dense = unragged(arrays["plans/dense"], arrays["plans/dense_offsets"])[k]
    return min(checker.clearance(q, 0.2) for q in dense[1:-1]) if len(dense) > 2 else float("nan")


def measure(config: DatasetConfig, screen: bool = True, checker: CollisionChecker | None = None) -> tuple[float, dict]:
    CollisionChecker.SCREEN_EDGES = screen
    # warm-up on this config's first shard: the worker's tools (and a label planner) are built
    # per config, so a warm-up on another config would leave their building in the timed part
    generate_shard(config, 0)
    t = time.perf_counter()
    plans = failures = 0
    paths, blocked, shards = [], {}, []
    for shard in range(config.num_shards):
        arrays, summary = generate_shard(config, shard)
        plans += summary["plans"]
        failures += summary["failures"]
        paths.append(arrays["plans/path"])
        shards.append(arrays)
        for k in np.flatnonzero(arrays["plans/blocked"]):  # blocked plans' lengths by their query
            query = (arrays["plans/start"][k].tobytes(), arrays["plans/goal"][k].tobytes())
            blocked[query] = float(arrays["plans/length"][k])
    rate = plans / (time.perf_counter() - t)
    clearance = []
    if checker is not None:  # outside the timed part
        for arrays in shards:
            clearance += [smallest_clearance(arrays, k, checker) for k in np.flatnonzero(arrays["plans/blocked"])]
    return rate, {"plans": plans, "failures": failures, "paths": paths, "blocked": blocked, "clearance": clearance}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--plans-per-scene", type=int, default=10)
    ap.add_argument("--cores", type=int, default=2, help="cores for the projection")
    ap.add_argument("--mix", default="mixed")
    ap.add_argument("--seed", type=int, default=100)
    ap.add_argument("--screen", action="store_true",
                    help="baseline: the default config without check_edge's screening")
    ap.add_argument("--family", default=None, help="every scene of this family (default: tabletop)")
    ap.add_argument("--label-planner", type=json.loads, default=None,
                    help="a learned planner's spec (JSON) labelling the blocked queries, against the default")
    ap.add_argument("--label-clearance", type=float, default=None,
                    help="with --label-planner: a third row, that planner with this DatasetConfig.label_clearance (m)")
    args = ap.parse_args()
    base = dict(scenes=args.scenes, plans_per_scene=args.plans_per_scene, scenes_per_shard=1,
                seed=args.seed, mix=args.mix)
    if args.family:
        base["families"] = {args.family: 1.0}
    if args.label_planner is not None:
        runs = (("default config (baseline)", DatasetConfig(**base), True),
                (f"label planner {json.dumps(args.label_planner)}", DatasetConfig(**base, label_planner=args.label_planner),
                 True))
        if args.label_clearance is not None:
            runs += ((f"label planner, label_clearance {args.label_clearance}",
                      DatasetConfig(**base, label_planner=args.label_planner, label_clearance=args.label_clearance),
                      True),)
    elif args.screen:
        runs = (("no edge screening (baseline)", DatasetConfig(**base), False),
                ("default config", DatasetConfig(**base), True))
    else:
        runs = (("restarts=1 (baseline)", DatasetConfig(**base, restarts=1), True),
                ("default config", DatasetConfig(**base), True))
    rows = []
    for name, cfg, screen in runs:
        rate, info = measure(cfg, screen, CollisionChecker(threads=1) if args.label_planner is not None else None)
        rows.append((name, cfg.restarts, rate, info))
    CollisionChecker.SCREEN_EDGES = True
    print(f"mix {args.mix}, family {args.family or 'tabletop'}, {args.scenes} scenes x "
          f"{args.plans_per_scene} plans, one core")
    print(md_header(["config", "restarts", "plans/s/core", "x baseline", f"paper scale (100,000 plans) on {args.cores} cores",
                     "blocked plans", "median blocked length (rad)", "per-query length x baseline"]
                    + (["blocked plans' smallest clearance, median / 25th pct. (mm)"] if args.label_planner is not None else [])))
    base_blocked = rows[0][3]["blocked"]
    for name, restarts, rate, info in rows:
        hours = 100_000 / (rate * args.cores) / 3600
        lengths = list(info["blocked"].values())
        both = [info["blocked"][q] / base_blocked[q] for q in info["blocked"] if q in base_blocked]
        print(f"| {name} | {restarts} | {rate:.2f} | {ratio(rate, rows[0][2]):.2f} | {hours:.2f} h | {len(lengths)} "
              f"| {np.median(lengths) if lengths else float('nan'):.3f} "
              f"| {np.median(both) if both else float('nan'):.3f} (n={len(both)}) |"
              + (f" {1e3 * np.nanmedian(info['clearance']):.1f} / {1e3 * np.nanpercentile(info['clearance'], 25):.1f} |"
                 if info["clearance"] else ""))
    if args.screen:
        a, b = rows[0][3]["paths"], rows[1][3]["paths"]
        same = len(a) == len(b) and all(x.shape == y.shape and (x == y).all() for x, y in zip(a, b))
        print(f"same plans with and without screening: {'yes' if same else 'no'} "
              f"({rows[1][3]['plans']} plans)")


if __name__ == "__main__":
    main()
