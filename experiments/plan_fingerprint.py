"""The plans of seeded queries, as a fingerprint: run it on two trees (before and after a change
that must not change behaviour) and compare.

    python experiments/plan_fingerprint.py before.json            # on the old tree
    python experiments/plan_fingerprint.py after.json             # on the new tree
    python experiments/plan_fingerprint.py --compare before.json after.json

Per scene family, ``--scenes`` seeded scenes with two seeded side-grasp queries each, planned by
RRTConnect (OMPL seeded, generous budgets so that simplification converges and the plans do not
depend on the machine's load), the diffusion planner alone and the hybrid; it prints a hash of
each planner's keypoints (rounded to 1e-9 rad) and writes them all. About 5 minutes.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")

PLANNERS = {"rrtconnect": {"name": "rrtconnect", "numeric": {"seed": 0, "simplify_time": 30.0, "time_budget": 30.0}},
            "diffusion": {"name": "diffusion"},
            "hybrid": {"name": "hybrid", "numeric": {"seed": 0}}}


def fingerprint(scenes: int, planners: list[str]) -> dict:
    import dataclasses

    import numpy as np
    import torch

    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig, sample_family_scene

    checker = CollisionChecker()
    sampler = QuerySampler(checker)
    queries = []
    for k, family in enumerate(SCENE_FAMILIES):
        for s in range(scenes):
            drawn = sample_family_scene(np.random.default_rng(100 * k + s),
                                        dataclasses.replace(SceneSamplingConfig(), family=family), is_valid=home_is_free)
            sampler.set_scene(drawn)
            queries += [(family, drawn.scene, q) for q in sampler.sample(np.random.default_rng(1000 + 100 * k + s), 2)]
    rows = {}
    for name in planners:
        spec = PlannerSpec.from_dict(PLANNERS[name])
        out = []
        for i, (family, scene, q) in enumerate(queries):
            checker.set_scene(scene)
            torch.manual_seed(i)
            r = make_planner(spec, checker).plan(q.q_start, q.q_goal)
            out.append({"family": family, "blocked": bool(q.blocked), "status": r.status, "planner": r.planner,
                        "certified": bool(r.certified), "keypoints": np.round(np.asarray(r.keypoints), 9).tolist()})
        rows[name] = out
        print(f"{name}: {digest(out)}  {sum(r['status'] == 'success' for r in out)} / {len(out)} solved", flush=True)
    return rows


def digest(rows) -> str:
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()[:16]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", help="JSON file to write the plans to")
    ap.add_argument("--scenes", type=int, default=3, help="seeded scenes per family (two queries each)")
    ap.add_argument("--planners", default=",".join(PLANNERS), help="comma-separated, of " + ", ".join(PLANNERS))
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two written fingerprints")
    args = ap.parse_args(argv)
    if args.compare:
        a, b = (json.load(open(p)) for p in args.compare)
        same = True
        for name in sorted(set(a) | set(b)):
            if a.get(name) == b.get(name):
                print(f"{name}: identical ({digest(a[name])})")
                continue
            same = False
            differ = [i for i, (x, y) in enumerate(zip(a.get(name, []), b.get(name, []))) if x != y]
            print(f"{name}: DIFFERENT at queries {differ}")
        return 0 if same else 1
    if not args.out:
        ap.error("the output file is required (or --compare A B)")
    planners = args.planners.split(",")
    unknown = [p for p in planners if p not in PLANNERS]
    if unknown:
        ap.error(f"--planners: unknown {unknown}; expected some of {list(PLANNERS)}")
    rows = fingerprint(args.scenes, planners)
    with open(args.out, "w") as f:
        json.dump(rows, f)
    return 0


if __name__ == "__main__":
    sys.exit(main())
