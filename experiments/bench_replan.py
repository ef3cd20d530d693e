"""Re-plans while the arm moves: the splice (a brake along the current path) in closed loop.

For seeded scenes of the four families, each run starts a blocked side-grasp query and, at a
seeded time while the arm may still be moving, changes the goal to another side grasp of the
same scene. Each run is simulated twice, side by side: with the goal change and without it
(the first goal only), in the project's closed loop (``run_closed_loop``: plant, inverse-dynamics
controller, planner system). It prints, over the runs whose re-plan came while the reference
moved (the others re-plan from rest):

* the reference's acceleration, as the change of the sampled reference velocity over the sample
  period relative to the limits (a velocity jump at a splice would show as a large ratio);
* the largest tracking error with and without the re-plan;
* the brake's duration and certification, and the time from the goal change to arrival;
* the ground truth: the executed reference (every plan's brake and trajectory, from its start to
  the next plan's) sampled every ``--truth-dt`` s and checked against the scene by Drake alone;
  and the plant's contacts.

    python experiments/bench_replan.py --runs 24        # ~4 min on 2 cores
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import family_scene, md_table, pin_threads, quiet_drake  # noqa: E402


def runs(n: int, seed: int):
    """``n`` (family, scene, start, goal 1, goal 2, change time): two blocked queries of one scene."""
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES

    sampler = QuerySampler(CollisionChecker(threads=1))
    out = []
    k = 0
    while len(out) < n:
        family = SCENE_FAMILIES[k % len(SCENE_FAMILIES)]
        rng = np.random.default_rng(seed + k)
        k += 1
        drawn = family_scene(rng, family)
        sampler.set_scene(drawn)
        a, b = sampler.sample(rng, 2, blocked_fraction=1.0)
        out.append((family, drawn.scene, a.q_start, a.q_goal, b.q_goal, float(rng.uniform(0.3, 2.0))))
    return out


def reference_samples(report, dt: float) -> np.ndarray:
    """The executed reference: each plan's desired positions from its start to the next plan's."""
    plans = report.plans
    qs = []
    for i, p in enumerate(plans):
        end = plans[i + 1].start_time if i + 1 < len(plans) else p.end_time
        for t in np.arange(p.start_time, end + dt, dt):
            qs.append(p.desired(min(t, end))[0])
    return np.array(qs)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24, help="closed-loop runs (each simulated twice)")
    ap.add_argument("--planner", default='{"name": "hybrid"}',
                    help="planner spec (JSON)")
    ap.add_argument("--truth-dt", type=float, default=0.001, help="ground-truth sample period (s)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    pin_threads(1)
    quiet_drake()
    import json

    from nicol_drake.collision import CheckerSettings, CollisionChecker
    from nicol_drake.planning import PlannerSpec
    from nicol_drake.systems import run_closed_loop
    from nicol_drake.systems.scenario import GoalStep, Scenario, SceneConfig

    t0 = time.perf_counter()
    spec = PlannerSpec.from_dict(json.loads(args.planner))
    truth = CollisionChecker(threads=1, tier="drake")
    rows, moving = [], 0
    for i, (family, scene, start, g1, g2, t_change) in enumerate(runs(args.runs, args.seed)):
        common = dict(scene=SceneConfig(cuboids=list(scene.cuboids)), start=start.tolist(), planner=spec,
                      collision=CheckerSettings(padding=0.0), duration=t_change + 6.0)
        with_change = Scenario(goals=[GoalStep(0.0, g1.tolist()), GoalStep(t_change, g2.tolist())], **common)
        without = Scenario(goal=g1.tolist(), **common)
        r = run_closed_loop(with_change)
        base = run_closed_loop(without)
        truth.set_scene(scene)
        ref = reference_samples(r, args.truth_dt)
        touches = int((~truth.check_configs(ref)).sum())
        replan = r.plans[1] if len(r.plans) > 1 else None
        lead = replan.lead_in if replan is not None else None
        moving += lead is not None
        rows.append(dict(family=family, moving=lead is not None, t_change=t_change,
                         ok=[p.status for p in r.plans], reached=r.goal_reached,
                         ratio=r.reference_acceleration_ratio, base_ratio=base.reference_acceleration_ratio,
                         err=r.max_tracking_error, base_err=base.max_tracking_error,
                         brake=lead.duration if lead is not None else 0.0,
                         brake_certified=lead is None or lead.certified,
                         certified=all(p.certified for p in r.plans if p.success),
                         arrive=(r.execution_time - t_change) if replan is not None and replan.success else np.nan,
                         touches=touches, samples=len(ref), contact=r.arm_contact or r.self_contact))
        x = rows[-1]
        print(f"  {i + 1}/{args.runs} {family}: re-plan at {t_change:.2f} s {'moving' if x['moving'] else 'at rest'}, "
              f"{x['ok']}, accel {x['ratio']:.3f}x, error {x['err']:.2e} rad (without {x['base_err']:.2e}), "
              f"brake {x['brake']:.2f} s, touches {touches}", file=sys.stderr, flush=True)

    def cell(sel, key, fmt, agg=np.max):
        vals = [x[key] for x in sel if np.isfinite(x[key])]
        return fmt.format(agg(vals)) if vals else "-"

    table = []
    for label, sel in (("re-plan while moving", [x for x in rows if x["moving"]]),
                       ("re-plan at rest", [x for x in rows if not x["moving"]]), ("all", rows)):
        if not sel:
            continue
        table.append([label, len(sel), sum(x["reached"] for x in sel),
                      cell(sel, "ratio", "{:.4f}"), cell(sel, "base_ratio", "{:.4f}"),
                      cell(sel, "err", "{:.2e}"), cell(sel, "base_err", "{:.2e}"),
                      cell(sel, "brake", "{:.2f}", np.median), cell(sel, "arrive", "{:.2f}", np.median),
                      sum(x["brake_certified"] and x["certified"] for x in sel),
                      sum(x["touches"] for x in sel), sum(x["contact"] for x in sel)])
    print()
    print(f"{len(rows)} closed-loop runs ({moving} re-planned while moving), planner {spec.name}; each also run "
          f"without the goal change; ground truth every {1e3 * args.truth_dt:g} ms of the executed reference "
          f"({sum(x['samples'] for x in rows):,} samples), Drake alone:")
    print(md_table(["runs", "n", "final goal reached", "max reference accel / limit", "(no re-plan)",
                    "max tracking error rad", "(no re-plan)", "median brake s", "median change-to-arrival s",
                    "every plan and brake certified", "reference samples touching", "plant contacts"],
                   table, "lrrrrrrrrrrr"))
    print(f"\n{time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
