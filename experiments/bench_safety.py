"""The safety benchmark: many seeded queries over every scene family, every plan re-checked.

Scenes of the four families are drawn seeded (scene ``k`` is of family ``k mod 4``), ten side-grasp
queries each (the family's share blocked); every ``--cloud-every``-th scene is planned from its
cuboids' face points (``Scene.surface_points``, 5 mm apart, balls of 5 mm) instead of the cuboids.
Each query is planned by the default hybrid; every returned plan is re-checked against the true
cuboids by Drake alone (``tier="drake"``) at samples every ``--truth-step`` rad of its keypoint
polyline, and its TOPPRA trajectory (timed on the planning checker, certified with the plan's
floors) at samples every ``--truth-dt`` s.

Rows go to ``--out`` as JSON lines, one per query, as they finish; a run killed and started again
continues with the queries no file of the run holds (with any ``--workers``). ``--worker W --workers N``
plans the queries ``i`` with ``i % N == W`` into ``<out>.W`` (run N processes, one per core);
``--summarize`` reads every ``<out>`` and ``<out>.W`` file and prints the table.

    python experiments/bench_safety.py --queries 10000 --out runs/results/safety/safety.jsonl \\
        --worker 0 --workers 2 &  (and --worker 1)   # ~1 hour with two processes on 2 cores
    python experiments/bench_safety.py --queries 10000 --out runs/results/safety/safety.jsonl --summarize
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import family_scene, md_table, pin_threads, quiet_drake  # noqa: E402

PER_SCENE = 10


def scene_of(k: int, seed: int, cloud_every: int):
    """Scene ``k``: (family, FamilyScene, planned-in Scene, kind)."""
    from nicol_drake.scene import SCENE_FAMILIES, Scene

    family = SCENE_FAMILIES[k % len(SCENE_FAMILIES)]
    rng = np.random.default_rng([seed, k])
    fs = family_scene(rng, family)
    if cloud_every and k % cloud_every == cloud_every - 1:
        return family, fs, Scene(points=(fs.scene.surface_points(0.005, 0.005),)), "cloud"
    return family, fs, fs.scene, "cuboids"


def done_indices(path: str) -> set[int]:
    out = set()
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                try:
                    out.add(int(json.loads(line)["i"]))
                except (ValueError, KeyError):
                    pass  # a line cut by a kill: that query runs again
    return out


def summarize(out: str) -> int:
    rows = []
    for path in sorted(set(glob.glob(out) + glob.glob(out + ".*"))):
        with open(path, encoding="utf-8") as f:
            for line in f:
                try:
                    rows.append(json.loads(line))
                except ValueError:
                    pass
    rows = list({r["i"]: r for r in rows}.values())
    if not rows:
        print(f"no rows in {out}*")
        return 1
    table = []
    groups = sorted({(r["family"], r["kind"]) for r in rows})
    for label, sel in [(f"{f} ({k})", [r for r in rows if (r["family"], r["kind"]) == (f, k)]) for f, k in groups] \
            + [("all", rows)]:
        ok = [r for r in sel if r["status"] == "success"]
        table.append([label, len(sel), sum(r["blocked"] for r in sel), f"{100 * len(ok) / len(sel):.1f}%",
                      sum(r["certified"] for r in ok), sum(r["timed"] == "success" and r["timed_certified"] for r in ok),
                      sum(r["path_touch"] for r in ok), sum(r["timed_touch"] for r in ok),
                      f"{sum(r['path_samples'] for r in ok):,}", f"{sum(r['timed_samples'] for r in ok):,}",
                      sum(bool(r["local_floors"]) for r in ok)])
    print(f"{len(rows):,} queries; every plan re-checked against the true cuboids by Drake alone (the keypoint "
          f"polyline every {rows[0]['truth_step']:g} rad, the timed trajectory every {1e3 * rows[0]['truth_dt']:g} ms):")
    print(md_table(["family (planned in)", "queries", "blocked", "success", "certified", "timed and certified",
                    "plans touching", "timed touching", "path samples", "timed samples", "near-contact ends"],
                   table, "lrrrrrrrrrr"))
    statuses = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    print("statuses: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    print(f"planning time: median {np.median([r['seconds'] for r in rows]):.3f} s, "
          f"p95 {np.percentile([r['seconds'] for r in rows], 95):.3f} s")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=10_000)
    ap.add_argument("--out", required=True, help="JSON lines (this worker's: <out>.W with --workers > 1)")
    ap.add_argument("--worker", type=int, default=0)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--cloud-every", type=int, default=5, help="every k-th scene as face points (0: none)")
    ap.add_argument("--truth-step", type=float, default=0.0005, help="path re-check step (rad)")
    ap.add_argument("--truth-dt", type=float, default=0.001, help="timed re-check period (s)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--summarize", action="store_true")
    args = ap.parse_args(argv)
    if args.summarize:
        return summarize(args.out)
    if not 0 <= args.worker < args.workers:
        raise SystemExit(f"--worker: expected 0..{args.workers - 1}, got {args.worker}")
    pin_threads(1)
    quiet_drake()
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.collision.paths import interpolate_path
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.queries import QuerySampler
    from nicol_drake.timing import time_parameterize

    out = args.out if args.workers == 1 else f"{args.out}.{args.worker}"
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    # every file of the run counts: a run split differently later (more workers) resumes too
    done = set().union(*(done_indices(f) for f in set(glob.glob(args.out) + glob.glob(args.out + ".*"))))
    checker = CollisionChecker(threads=1)
    truth = CollisionChecker(threads=1, tier="drake")
    planner = make_planner(PlannerSpec("hybrid"), checker)
    sampler = QuerySampler(CollisionChecker(threads=1))
    t0 = time.perf_counter()
    n_scenes = (args.queries + PER_SCENE - 1) // PER_SCENE
    written = 0
    with open(out, "a", encoding="utf-8") as f:
        for k in range(n_scenes):
            mine = [i for i in range(k * PER_SCENE, min((k + 1) * PER_SCENE, args.queries))
                    if i % args.workers == args.worker and i not in done]
            if not mine:
                continue
            family, fs, planned_in, kind = scene_of(k, args.seed, args.cloud_every)
            sampler.set_scene(fs)
            queries = sampler.sample(np.random.default_rng([args.seed, k, 1]), PER_SCENE)
            checker.set_scene(planned_in)
            truth.set_scene(fs.scene)
            for i in mine:
                q = queries[i - k * PER_SCENE]
                torch.manual_seed(i)
                t = time.perf_counter()
                r = planner.plan(q.q_start, q.q_goal)
                row = {"i": i, "scene": k, "family": family, "kind": kind, "blocked": bool(q.blocked),
                       "status": r.status, "planner": r.planner, "seconds": time.perf_counter() - t,
                       "certified": bool(r.certified), "local_floors": [[a, b] for a, b in r.local_floors.items()],
                       "path_touch": False, "timed_touch": False, "timed": None, "timed_certified": False,
                       "path_samples": 0, "timed_samples": 0, "truth_step": args.truth_step, "truth_dt": args.truth_dt}
                if r.success:
                    samples = interpolate_path(r.keypoints, args.truth_step)
                    row["path_touch"] = not bool(truth.check_configs(samples).all())
                    row["path_samples"] = len(samples)
                    timed = time_parameterize(r.keypoints, checker=checker, floors=r.segment_floors())
                    row["timed"], row["timed_certified"] = timed.status, bool(timed.certified)
                    if timed.success:
                        qs = timed.sample(np.arange(0.0, timed.duration + args.truth_dt, args.truth_dt))[0]
                        row["timed_touch"] = not bool(truth.check_configs(qs).all())
                        row["timed_samples"] = len(qs)
                f.write(json.dumps(row) + "\n")
                f.flush()
                written += 1
            print(f"scene {k + 1}/{n_scenes} ({family}, {kind}): {written} queries written by worker {args.worker} "
                  f"in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
