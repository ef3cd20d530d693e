"""Where the network's candidates fail on one scene family: the diffusion planner alone (the
default, one round, every candidate certified, no retreat stage) on the first ``--queries`` blocked test queries of
a family; prints how many it solved, the share of candidates that reach the goal, where along a
failed candidate (0 start, 1 goal) its first colliding sample lies (every 0.01 rad), and the
colliding pairs there.
Run: ``python experiments/diagnose_failures.py [--data data/families_2400x3 --family shelf --queries 20]``.
"""
import collections

import numpy as np
from common import blocked_test_queries, family_arguments, set_query_scene


def main() -> None:
    args = family_arguments(__doc__.splitlines()[0]).parse_args()
    from nicol_drake.collision import CollisionChecker, interpolate_path
    from nicol_drake.planning.registry import PlannerSpec, make_planner

    q, idx = blocked_test_queries(args)
    c = CollisionChecker()
    pl = make_planner(PlannerSpec.from_dict({"name": "diffusion", "diffusion": {
        "selection": "shortest", "max_rounds": 1, "retreat": 0.0, "repair_steps": 0, "attempts": 1}}), c)
    solved, fracs, reach, pairs = 0, [], [], collections.Counter()
    for i in idx:
        set_query_scene(c, q, i)
        r = pl.plan(q["start"][i], q["goal"][i])
        solved += r.success
        for seg, _, ok in r.candidates:
            reach.append(np.linalg.norm(seg[-1] - q["goal"][i]) < 1e-9)
            if ok:
                continue
            dense = interpolate_path(seg, 0.01)
            bad = np.flatnonzero(~c.check_configs(dense))
            if bad.size:
                fracs.append(bad[0] / max(1, len(dense) - 1))
                for p in c.colliding_pairs(dense[bad[0]])[:1]:
                    pairs[tuple(sorted(p))] += 1
    print(f"{len(idx)} blocked {args.family} queries: {solved} solved by the network alone; "
          f"{np.mean(reach):.0%} of the candidates reach the goal")
    if fracs:
        print("first collision along a failed candidate (10/25/50/75/90th percentiles):",
              np.percentile(fracs, [10, 25, 50, 75, 90]).round(2), f"({len(fracs)} candidates)")
    print("colliding pairs there:", pairs.most_common(6))


if __name__ == "__main__":
    main()
