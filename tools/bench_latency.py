"""Planning latency quiet and under load: the diffusion planner alone (shipped ``keypoints``
checkpoint, batch 32, DDIM-10) on blocked side-grasp queries, with torch's default intra-op
threads, with ``DiffusionSettings(threads=1)``, with the shipped one-step student (2 network
evaluations a round), with it on a one-thread collision checker, and the planners' default
(``PlannerSpec("diffusion")``: ``keypoints_families`` with its student, traced, shortest candidate
certified first) on a one-thread checker, first with nothing else running, then with ``--busy`` processes spinning on the CPU. Prints median times and the
loaded / quiet ratio.
Run: ``python tools/bench_latency.py [--queries 10] [--busy 2]``.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np


def _spin(stop):
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1


def queries(checker, n, seed=0):
    from nicol_drake.ik import SideGraspSampler

    rng = np.random.default_rng(seed)
    sampler = SideGraspSampler(checker)
    out = []
    while len(out) < n:
        a, b = (s.q for s in sampler.sample(rng, 2))
        if not checker.check_path(np.array([a, b])):
            out.append((a, b))
    return out


def run(planner, qs) -> float:
    times = []
    for a, b in qs:
        t = time.perf_counter()
        planner.plan(a, b)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--queries", type=int, default=10)
    ap.add_argument("--busy", type=int, default=2)
    args = ap.parse_args()
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.planning.registry import PlannerSpec, make_planner
    from nicol_drake.scene import sample_scene

    checker = CollisionChecker(sample_scene(np.random.default_rng(3)))
    qs = queries(checker, args.queries)
    model = load_checkpoint("keypoints")
    checker1 = CollisionChecker(checker.scene, threads=1)
    planners = {f"torch default ({torch.get_num_threads()} threads)": DiffusionPlanner(model, checker, DiffusionSettings(threads=None)),
                "threads=1": DiffusionPlanner(model, checker, DiffusionSettings(threads=1)),
                "threads=1, student": DiffusionPlanner(model, checker, DiffusionSettings(threads=1, student="keypoints_1step")),
                "threads=1, student, checker 1 thread": DiffusionPlanner(
                    model, checker1, DiffusionSettings(threads=1, student="keypoints_1step")),
                "the default diffusion planner, checker 1 thread": make_planner(PlannerSpec("diffusion"), checker1)}
    for p in planners.values():
        p.plan(*qs[0])
    quiet = {name: run(p, qs) for name, p in planners.items()}
    stop = mp.Event()
    procs = [mp.Process(target=_spin, args=(stop,), daemon=True) for _ in range(args.busy)]
    for p in procs:
        p.start()
    try:
        time.sleep(0.5)
        loaded = {name: run(p, qs) for name, p in planners.items()}
    finally:
        stop.set()
        for p in procs:
            p.join()
    print(f"{args.queries} blocked queries, diffusion planner alone; {args.busy} busy processes for 'loaded'")
    print("| inference threads | median quiet (s) | median loaded (s) | loaded / quiet |")
    print("| --- | ---: | ---: | ---: |")
    for name in planners:
        print(f"| {name} | {quiet[name]:.3f} | {loaded[name]:.3f} | {loaded[name] / quiet[name]:.2f} |")


if __name__ == "__main__":
    main()
