"""How close a dataset's labels pass to the obstacles: per scene family, the smallest clearance
(m, ``CollisionChecker.clearance``) along each of the first ``--plans`` blocked training plans'
dense paths (0.05 rad samples, ends excluded), median and 25th percentile over the plans.

For a dataset made with ``DatasetConfig.label_clearance`` a second table gives, per family, the
share of its blocked plans certified at the full ``label_clearance``, at a floor lowered for a
near end, and at ``clearance_floor`` (``plans/label_floor``; all the shards written so far).

    python experiments/label_clearance.py data/families_12000x3 data/families_short_6000x3 --plans 25
"""

from __future__ import annotations

import argparse

import numpy as np
from common import md_header, quiet_drake


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="+", help="dataset directories (the shards written so far)")
    ap.add_argument("--plans", type=int, default=25, help="blocked training plans per family")
    args = ap.parse_args(argv)
    quiet_drake()
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.data.dataset import load_plans
    from nicol_drake.scene.families import FAMILY_BLOCKED_FRACTION as FAMILIES

    checker = CollisionChecker(threads=1)
    print(md_header(["dataset", "family", "plans", "median of the smallest clearance (m)", "25th percentile (m)"], "llrrr"))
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
    for data in args.data:
        floors(data)


def floors(data) -> None:
    """The shares of each family's blocked plans by the floor they were certified at."""
    from nicol_drake.data.reader import iter_shards, load_manifest
    from nicol_drake.scene import SCENE_FAMILIES
    from nicol_drake.scene.families import shard_families

    config = load_manifest(data)["config"]
    if config.get("label_clearance") is None:
        return
    top, base = float(config["label_clearance"]), float(config["clearance_floor"])
    f, fam = [], []
    for arrays, _ in iter_shards(data, partial=True):
        blocked = arrays["plans/blocked"]
        f.append(arrays["plans/label_floor"][blocked])
        fam.append(np.array(shard_families(arrays))[arrays["plans/scene"][blocked]])
    f, fam = np.concatenate(f), np.concatenate(fam)
    print(f"\n{data}: blocked plans by the floor they were certified at (label_clearance {top}, clearance_floor {base})")
    print(md_header(["family", "blocked plans", "at label_clearance", "lowered for a near end", "at clearance_floor"]))
    for name in ("all", *SCENE_FAMILIES):
        x = f if name == "all" else f[fam == name]
        if len(x):
            full, low = np.isclose(x, top), np.isclose(x, base)
            print(f"| {name} | {len(x)} | {full.mean():.1%} | {(~full & ~low).mean():.1%} | {low.mean():.1%} |")


if __name__ == "__main__":
    main()
