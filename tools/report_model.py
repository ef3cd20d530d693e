"""Report on the collision model: per-link mesh coverage of the primitives (reads the meshes from
``../shared``) and the fraction of uniformly random right-arm configurations that are free with
no obstacles. Run: ``python tools/report_model.py [--n 20000] [--seed 0] [--no-coverage]``."""

from __future__ import annotations

import argparse
import json
from collections import Counter

import numpy as np

from nicol_drake.collision import CollisionChecker
from nicol_drake.resources import models_dir
from nicol_drake.robot import ARM_LOWER, ARM_UPPER, HOME


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-coverage", action="store_true")
    args = ap.parse_args()
    if not args.no_coverage:
        from fit_link_primitives import report

        report(json.loads((models_dir() / "nicol" / "link_primitives.json").read_text())["links"])
    checker = CollisionChecker()
    Q = np.random.default_rng(args.seed).uniform(ARM_LOWER, ARM_UPPER, size=(args.n, 8))
    free = checker.check_configs(Q)
    print(f"home {HOME.tolist()} free: {checker.check_config(HOME)}")
    print(f"free fraction of {args.n} uniform configurations (seed {args.seed}), no obstacles: {free.mean():.4f}")
    counts = Counter(pair for q in Q[~free][:1000] for pair in checker.colliding_pairs(q))
    print("most frequent contacts among the first 1000 colliding configurations:")
    for pair, n in counts.most_common(8):
        print(f"  {pair[0]} - {pair[1]}: {n}")


if __name__ == "__main__":
    main()
