"""The demo: a sampled scene, a side-grasp start and goal, the hybrid planner with the shipped
checkpoint inside the closed loop, a Meshcat replay, a joint plot and a printed summary; then the
same query planned from what the head camera sees, in closed loop, with its own replay."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..collision import home_is_free
from ..errors import InputError
from ..io import atomic_write_text
from ..planning.registry import DEFAULT_CHECKPOINT, PlannerSpec
from ..render import render_plan
from ..robot.ik import SideGraspSampler
from ..scene import sample_scene
from ..validate import seed as validate_seed
from .plots import plot_joint_trajectories
from .scenario import DEFAULT_COLLISION, PerceptionConfig, Scenario, SceneConfig


def pick_query(checker, rng, tries: int = 30):
    """A side-grasp start and goal; the first pair whose straight line is blocked, if any."""

    sampler = SideGraspSampler(checker)
    first = None
    for _ in range(tries):
        a, b = (s.q for s in sampler.sample(rng, 2))
        first = first or (a, b)
        if not checker.check_path(np.array([a, b])):
            return a, b, True
    return first[0], first[1], False


def run_demo(seed: int = 0, out_dir="demo", *, planner: str = "hybrid", checkpoint: str | None = None) -> dict:
    from .runner import run_closed_loop

    seed = validate_seed("seed", seed, error=InputError)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    scene = sample_scene(rng, is_valid=home_is_free)
    spec = PlannerSpec(name=planner, checkpoint=checkpoint)
    checker = DEFAULT_COLLISION.make_checker(scene)
    q_start, q_goal, blocked = pick_query(checker, rng)
    scenario = Scenario(scene=SceneConfig(cuboids=list(scene.cuboids)), start=q_start.tolist(),
                        goal=q_goal.tolist(), planner=spec, collision=DEFAULT_COLLISION, duration=12.0)
    report = run_closed_loop(scenario, checker=checker, meshcat_html=out / "demo.html")
    plot_joint_trajectories(report, out / "joints.png")
    first = report.plans[0].result if report.plans else None

    render_plan(scene, q_start, out / "render.png", path=first.path if first and first.success else None,
                q_goal=q_goal, title=f"nicol-drake demo, seed {seed}: plan {first.status if first else 'none'}")
    summary = {
        "seed": seed, "scene": scene.to_dict(), "q_start": q_start.tolist(), "q_goal": q_goal.tolist(),
        "straight_line_blocked": blocked, "planner": planner,
        "checkpoint": (checkpoint or DEFAULT_CHECKPOINT) if spec.learned else None,
        "plan_status": first.status if first else "none",
        "certified": bool(first.certified) if first else False,
        "clearance_floor": float(checker.clearance_floor),
        "answered_by": first.planner if first else None,
        "planning_times": {k: float(v) for k, v in (first.times.items() if first else [])},
        "statistics": first.to_dict()["statistics"] if first else {},
        "keypoints": len(first.keypoints) if first else 0,
        "path_length": float(first.length) if first else 0.0,
        "closed_loop": report.to_dict(),
        "files": {"replay": str(out / "demo.html"), "plot": str(out / "joints.png"),
                  "render": str(out / "render.png")},
    }

    # the same query planned from what the head camera sees (no cuboids given to the planner)
    # (no padding: the perceived balls already cover every voxel they were seen in, and the
    # unseen space stops 5 mm from the arm, which a padding would close)
    seen = replace(scenario, perception=PerceptionConfig(), collision=replace(scenario.collision, padding=0.0))
    cam = run_closed_loop(seen, meshcat_html=out / "demo_camera.html")
    cam_first = cam.plans[0] if cam.plans else None
    summary["camera"] = {
        "obstacles": cam_first.obstacles if cam_first else "",
        "plan_status": cam_first.status if cam_first else "none",
        "reason": cam_first.result.reason if cam_first and cam_first.result is not None else "",
        "certified_against_what_was_seen": bool(cam_first.certified) if cam_first else False,
        "goal_reached": bool(cam.goal_reached), "arm_contact_with_the_true_scene": bool(cam.arm_contact),
        "replay": str(out / "demo_camera.html"),
    }
    summary["files"]["camera_replay"] = str(out / "demo_camera.html")

    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    summary["text"] = report.summary()
    return summary
