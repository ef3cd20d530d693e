"""What a new scene costs the sphere tier (``SphereTier.set_scene``): the obstacle clusters built
all candidate clusters at once (``spheres._clusters``) against one cluster at a time (its
reference definition, ``spheres._clusters_one_at_a_time``), side by side on the same scenes,
alternating; prints a table. Both give the same clusters (checked here on every scene, and in
tests/test_certified.py).

    python experiments/bench_set_scene.py --scenes 200 --repeats 3
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from common import md_header


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=200, help="scenes, drawn evenly from the four families")
    ap.add_argument("--repeats", type=int, default=3, help="passes over the scenes, each way")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)

    from nicol_drake.collision import home_is_free, spheres
    from nicol_drake.collision.spheres import SphereTier
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    FAMILIES = list(SCENE_FAMILIES)
    rng = np.random.default_rng(args.seed)
    scenes = [sample_family_scene(rng, SceneSamplingConfig(family=FAMILIES[k % len(FAMILIES)]), is_valid=home_is_free).scene
              for k in range(args.scenes)]
    tier = SphereTier(threads=1)
    fast, reference = spheres._clusters, spheres._clusters_one_at_a_time
    times = {"all at once": [], "one at a time": []}
    try:
        for _ in range(args.repeats):
            for label, fn in (("one at a time", reference), ("all at once", fast)):
                spheres._clusters = fn
                t = time.perf_counter()
                for scene in scenes:
                    tier.set_scene(scene)
                times[label].append((time.perf_counter() - t) / len(scenes))
        spheres._clusters = fast
        same = True
        for scene in scenes:
            tier.set_scene(scene)
            F, I = tier._F.copy(), tier._I.copy()
            spheres._clusters = reference
            tier.set_scene(scene)
            spheres._clusters = fast
            same &= np.array_equal(F, tier._F) and np.array_equal(I, tier._I)
    finally:
        spheres._clusters = fast
    base = np.median(times["one at a time"])
    print(f"{args.scenes} scenes ({', '.join(FAMILIES)}), {args.repeats} passes each way, one thread\n")
    print(md_header(["clusters", "set_scene, median of passes (ms)", "x one at a time"]))
    for label, ts in times.items():
        print(f"| {label} | {1e3 * np.median(ts):.2f} | {np.median(ts) / base:.2f} |")
    print(f"\nthe tier's buffers the same both ways on every scene: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
