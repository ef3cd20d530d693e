"""An experiment for the planner: retreat from grasps before the network plans.

On shelves the network's candidates fail leaving the start's compartment (``diagnose_failures.py``).
Here each blocked test query of a family is planned twice by the diffusion planner alone (the
default but for its own retreat stage, ``DiffusionSettings.retreat``, off here): as it is, and between two retreat configurations
(:func:`nicol_drake.planning.retreat.retreat_configuration`: the hand moved ``--distance`` m
towards the robot, -x, against the side grasp's fingers-forward approach, 1.5x that distance when
the first has no solution; same orientation; each retreat segment certified) -- with the straight
line between the retreats tried first. Prints how
many each way solves. The experiment that led to the planners' retreat stage
(``DiffusionSettings.retreat``, ``retreat_where``, ``retreat_first``; report sections 8i, 8k, 9),
kept as its figures were made (without repair; no rule for bins, whose grasps leave upwards).
Run: ``python experiments/retreat_experiment.py [--family shelf --distance 0.15 --queries 20]``.
"""
import numpy as np
from common import blocked_test_queries, family_arguments, set_query_scene


def main() -> None:
    ap = family_arguments(__doc__.splitlines()[0])
    ap.add_argument("--distance", type=float, default=0.15)
    args = ap.parse_args()
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning.registry import PlannerSpec, make_planner
    from nicol_drake.planning.retreat import retreat_configuration

    q, idx = blocked_test_queries(args)
    checker = CollisionChecker()
    # the diffusion planner without its own retreat stage (its default since report 8k)
    planner = make_planner(PlannerSpec.from_dict({"name": "diffusion", "diffusion": {"retreat": 0.0, "repair_steps": 0, "attempts": 1}}), checker)

    def retreat(qq):
        return retreat_configuration(checker, qq, distances=(args.distance, 1.5 * args.distance))[0]

    plain = with_retreat = either = missing = 0
    for i in idx:
        set_query_scene(checker, q, i)
        a, b = q["start"][i], q["goal"][i]
        ok0 = planner.plan(a, b).success
        plain += ok0
        ra, rb = retreat(a), retreat(b)
        if ra is None or rb is None:
            missing += 1
            either += ok0
            continue
        ok = bool(checker.check_path(np.array([ra, rb]))) or planner.plan(ra, rb).success
        with_retreat += ok
        either += ok or ok0
    print(f"{args.family}: {len(idx)} blocked test queries; the network alone solves {plain}; between "
          f"retreats of {args.distance} m {with_retreat} (no retreat for {missing}); either way {either}")


if __name__ == "__main__":
    main()
