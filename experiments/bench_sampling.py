"""Success / latency trade-off of the diffusion planner (network only, no backup) on test queries.

For each sampler setting (batch size x DDIM steps, or ``ddpm``: the schedule's 100 steps), the
checkpoint plans the same test queries (a seeded random sample of the test split, as in
``nicol-drake evaluate``) and the table gives success on all and on blocked queries, the network
evaluations per round, median inference time of a query and median total time, with the default
(batch 32, DDIM-10) as the baseline of the ratios. Every success is certified (the planner's own
check).

    python experiments/bench_sampling.py --data data/nicol_2000x10 [--checkpoint keypoints] [--queries 100]
        [--settings 32x10,32x4,32x2,32x1,32xddpm] [--student runs/keypoints_1step]

With ``--student`` (a one-step student of the checkpoint, ``nicol-drake distill``) three more rows:
the student alone, and the student finished by 1 (from step 20) or 2 (from step 30) DDIM steps of
the checkpoint (``DiffusionSettings.student``, ``refine_from``, ``refine_steps``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import eval_queries, md_header, set_query_scene

from nicol_drake.collision import CollisionChecker
from nicol_drake.learning.checkpoint import load_checkpoint
from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

SETTINGS = "32x10,32x5,32x3,16x10,16x5,64x10"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--checkpoint", default="keypoints")
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--settings", default=SETTINGS, help="comma-separated BATCHxSTEPS (STEPS: a number or ddpm)")
    ap.add_argument("--student", help="a one-step student of --checkpoint: adds the student rows")
    args = ap.parse_args()
    settings = []
    for item in args.settings.split(","):
        batch, _, steps = item.partition("x")
        settings.append((int(batch), steps if steps == "ddpm" else int(steps)))
    if args.student:
        settings += [(32, ("student", 0, 0)), (32, ("student", 20, 1)), (32, ("student", 30, 2))]
    queries = eval_queries(args.data, seed=args.seed, max_queries=args.queries)
    n = int(queries["random"].sum())
    blocked = queries["blocked"][:n]
    model = load_checkpoint(args.checkpoint)
    checker = CollisionChecker()
    rows = []
    for batch, steps in settings:
        if isinstance(steps, tuple):
            kw = {"student": args.student, "refine_from": steps[1], "refine_steps": steps[2]}
        else:
            kw = {"sampler": "ddpm"} if steps == "ddpm" else {"steps": steps}
        # the samplers alone: no retreat, no repair (the diffusion planner's defaults have both)
        planner = DiffusionPlanner(model, checker, DiffusionSettings(batch_size=batch, seed=args.seed, retreat=0.0,
                                                                     repair_steps=0, attempts=1, **kw))
        ok, inference, total = [], [], []
        t = time.perf_counter()
        for i in range(n):
            set_query_scene(checker, queries, i)
            res = planner.plan(queries["start"][i], queries["goal"][i])
            ok.append(res.success)
            inference.append(res.times["inference"])
            total.append(res.times["total"])
        ok = np.array(ok)
        rows.append((batch, steps, ok.mean(), ok[blocked].mean() if blocked.any() else float("nan"),
                     float(np.median(inference)), float(np.median(total)), time.perf_counter() - t))
    base = rows[0]
    print(f"checkpoint {args.checkpoint}, {n} test queries ({int(blocked.sum())} blocked), 3 rounds at most")
    print(md_header(["batch", "sampler", "network evaluations per round", "success all", "success blocked",
                     "median inference (s)", "x first row", "median total (s)", "x first row"], "rlrrrrrrr"))
    for batch, steps, s_all, s_blk, inf, tot, _ in rows:
        if isinstance(steps, tuple):
            label = "student" + (f" + {steps[2]} step(s) from t={steps[1]}" if steps[2] else " alone")
            evals = 1 + steps[2]
        else:
            label, evals = ("DDPM", model.config.num_train_timesteps) if steps == "ddpm" else (f"DDIM-{steps}", steps)
        print(f"| {batch} | {label} | {evals} | {100 * s_all:.1f}% | {100 * s_blk:.1f}% | {inf:.3f} | "
              f"{inf / base[4]:.2f} | {tot:.3f} | {tot / base[5]:.2f} |")


if __name__ == "__main__":
    main()
