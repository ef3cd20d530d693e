"""Planning latency quiet and under load, on blocked side-grasp queries: the diffusion planner
alone (shipped ``keypoints`` checkpoint, batch 32, DDIM-10) with torch's default intra-op threads
and with ``DiffusionSettings(threads=1)``, with the shipped one-step student (2 network
evaluations a round) on a one-thread collision checker, the planners' defaults
(``PlannerSpec("diffusion")`` and ``PlannerSpec("hybrid")``: the default checkpoint with its
student) on a one-thread checker, and a floor: a fixed pure-Python loop of about the hybrid's
quiet time (no torch, no Drake, one thread), whose loaded / quiet ratio is what the machine's
scheduler leaves any one-thread computation with the busy processes beside it. Each of ``--rounds`` rounds plans every query with every planner
with nothing else running, then again with ``--busy`` processes spinning on the CPU; prints the
median times over all rounds, the loaded / quiet ratio of those medians, and the range of the
per-round ratios.
Run: ``python experiments/bench_latency.py [--queries 20] [--busy 2] [--rounds 3]``.
"""

from __future__ import annotations

import argparse

import numpy as np
from common import busy, md_header, query_times, side_grasp_queries


class FixedWork:
    """The floor row: ``plan`` runs a fixed pure-Python loop (one thread, CPU only)."""

    def __init__(self, n: int = 300_000):
        self.n = n

    def plan(self, a, b):
        x = 0
        for i in range(self.n):
            x += i * i
        return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--busy", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    import torch

    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.planning.registry import PlannerSpec, make_planner
    from nicol_drake.scene import sample_scene

    checker = CollisionChecker(sample_scene(np.random.default_rng(3), is_valid=home_is_free))
    qs = side_grasp_queries(checker, args.queries)
    model = load_checkpoint("keypoints")
    checker1 = CollisionChecker(checker.scene, threads=1)
    plain = {"retreat": 0.0, "repair_steps": 0, "attempts": 1}  # the network's own rows: no retreat, no repair, one attempt
    planners = {f"DDIM-10, torch default ({torch.get_num_threads()} threads)": DiffusionPlanner(
                    model, checker, DiffusionSettings(threads=None, student=None, **plain)),
                "DDIM-10, threads=1": DiffusionPlanner(model, checker, DiffusionSettings(threads=1, student=None, **plain)),
                "threads=1, student, checker 1 thread": DiffusionPlanner(
                    model, checker1, DiffusionSettings(threads=1, student="keypoints_1step", **plain)),
                "the default diffusion planner, checker 1 thread": make_planner(PlannerSpec("diffusion"), checker1),
                "the default hybrid, checker 1 thread": make_planner(PlannerSpec("hybrid"), checker1),
                "floor: a fixed pure-Python loop": FixedWork()}
    for p in planners.values():
        p.plan(*qs[0])
    quiet = {name: [] for name in planners}
    loaded = {name: [] for name in planners}
    ratios = {name: [] for name in planners}
    for _ in range(args.rounds):
        q_round = {name: query_times(p, qs) for name, p in planners.items()}
        with busy(args.busy):
            l_round = {name: query_times(p, qs) for name, p in planners.items()}
        for name in planners:
            quiet[name] += q_round[name]
            loaded[name] += l_round[name]
            ratios[name].append(np.median(l_round[name]) / np.median(q_round[name]))
    print(f"{args.queries} blocked queries x {args.rounds} rounds; {args.busy} busy processes for 'loaded'")
    print(md_header(["planner", "median quiet (s)", "median loaded (s)", "loaded / quiet", "per-round ratios"], "lrrrl"))
    for name in planners:
        mq, ml = np.median(quiet[name]), np.median(loaded[name])
        print(f"| {name} | {mq:.3f} | {ml:.3f} | {ml / mq:.2f} | {min(ratios[name]):.2f}-{max(ratios[name]):.2f} |")


if __name__ == "__main__":
    main()
