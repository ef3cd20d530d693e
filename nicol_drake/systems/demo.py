"""The demo: a sampled scene, a side-grasp start and goal, the hybrid planner with the shipped
checkpoint inside the closed loop, a Meshcat replay, a joint plot and a printed summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


class _Recording:
    """Wraps a planner and keeps its last result (for the summary's time split)."""

    def __init__(self, planner):
        self.planner = planner
        self.checker = planner.checker
        self.results = []

    def plan(self, q_start, q_goal):
        result = self.planner.plan(q_start, q_goal)
        self.results.append(result)
        return result


def pick_query(checker, rng, tries: int = 30):
    """A side-grasp start and goal; the first pair whose straight line is blocked, if any."""
    from ..ik import SideGraspSampler

    sampler = SideGraspSampler(checker)
    first = None
    for _ in range(tries):
        a, b = (s.q for s in sampler.sample(rng, 2))
        first = first or (a, b)
        if not checker.check_path(np.array([a, b])):
            return a, b, True
    return first[0], first[1], False


def run_demo(seed: int = 0, out_dir="demo", *, planner: str = "hybrid", checkpoint: str = "keypoints") -> dict:
    from ..collision import CollisionChecker
    from ..planning.hybrid import make_planner
    from ..scene import sample_scene
    from .closed_loop import plot_joint_trajectories, run_closed_loop
    from .scenario import CuboidConfig, PlannerConfig, Scenario, SceneConfig

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    scene = sample_scene(rng)
    pconf = PlannerConfig(name=planner, checkpoint=checkpoint)
    checker = CollisionChecker(scene, edge_step=pconf.edge_step, padding=pconf.padding)
    q_start, q_goal, blocked = pick_query(checker, rng)
    recording = _Recording(make_planner(planner, checker, checkpoint=checkpoint))
    scenario = Scenario(scene=SceneConfig(cuboids=[CuboidConfig(c.name, list(c.size), list(c.translation),
                                                                list(c.rpy)) for c in scene.cuboids]),
                        start=q_start.tolist(), goal=q_goal.tolist(), planner=pconf, duration=12.0).validate()
    report = run_closed_loop(scenario, planner=recording, checker=checker, meshcat_html=out / "demo.html")
    plot_joint_trajectories(report, out / "joints.png")
    first = recording.results[0] if recording.results else None
    summary = {
        "seed": seed, "scene": scene.to_dict(), "q_start": q_start.tolist(), "q_goal": q_goal.tolist(),
        "straight_line_blocked": blocked, "planner": planner, "checkpoint": checkpoint,
        "plan_status": first.status if first else "none",
        "certified": bool(first.certified) if first else False,
        "clearance_floor": float(checker.clearance_floor),
        "answered_by": first.planner if first else None,
        "planning_times": {k: float(v) for k, v in (first.times.items() if first else [])},
        "in_batch_success_rate": None if first is None or first.in_batch_success_rate != first.in_batch_success_rate
        else float(first.in_batch_success_rate),
        "keypoints": len(first.keypoints) if first else 0,
        "path_length": float(first.length) if first else 0.0,
        "closed_loop": report.to_dict(),
        "files": {"replay": str(out / "demo.html"), "plot": str(out / "joints.png")},
    }
    from ..io import atomic_write_text

    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    summary["text"] = report.summary()
    return summary
