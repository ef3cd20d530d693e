"""How close a dataset's labels pass to the obstacles: per scene family, the smallest clearance
(m, ``CollisionChecker.clearance``) along each of the first ``--plans`` blocked training plans'
dense paths (0.05 rad samples, ends excluded), median and 25th percentile over the plans.

    python tools/label_clearance.py data/families_12000x3 data/families_short_6000x3 --plans 25
"""

from __future__ import annotations

import argparse
import logging

import numpy as np


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="+", help="dataset directories (the shards written so far)")
    ap.add_argument("--plans", type=int, default=25, help="blocked training plans per family")
    args = ap.parse_args(argv)
    logging.getLogger("drake").setLevel(logging.WARNING)
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.data.dataset import load_plans
    from nicol_drake.families import FAMILY_BLOCKED_FRACTION as FAMILIES

    checker = CollisionChecker(threads=1)
    print("| dataset | family | plans | median of the smallest clearance (m) | 25th percentile (m) |")
    print("| --- | --- | ---: | ---: | ---: |")
    for data in args.data:
        plans = load_plans(data, "train", partial=True)
        family, blocked = np.array(plans["family"]), np.array(plans["blocked"], bool)
        for name in FAMILIES:
            smallest = []
            for i in np.flatnonzero((family == name) & blocked)[: args.plans]:
                dense = plans["dense"][i]
                if len(dense) <= 2:
                    continue
                checker.set_scene(plans["scenes"][int(plans["scene_index"][i])])
                smallest.append(min(checker.clearance(q, 0.2) for q in dense[1:-1]))
            if smallest:
                print(f"| {data} | {name} | {len(smallest)} | {np.median(smallest):.4f} | "
                      f"{np.percentile(smallest, 25):.4f} |")


if __name__ == "__main__":
    main()
