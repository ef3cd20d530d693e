"""A closed-loop scenario end to end: :func:`run_closed_loop` builds the loop of a
:class:`~nicol_drake.systems.scenario.Scenario`, simulates it, and optionally records the run as
a static Meshcat HTML animation (the entry point of ``simulate`` and ``demo``)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from ..io import atomic_write_text
from ..visualization import get_meshcat
from .diagram import build_closed_loop
from .loop_report import ClosedLoopReport
from .scenario import Scenario, load_scenario
from .simulate import simulate_closed_loop


def run_closed_loop(scenario, *, planner=None, checker=None, timing_checker=None, meshcat_html=None,
                    duration: float | None = None) -> ClosedLoopReport:
    """Build and simulate a scenario; the reusable entry point of ``simulate`` and ``demo``.

    Args:
        scenario: a :class:`~nicol_drake.systems.scenario.Scenario` or a path/name for
            :func:`~nicol_drake.systems.scenario.load_scenario`.
        planner: a planner object to use instead of the scenario's (it must be bound to
            ``checker``).
        checker: the planner's :class:`~nicol_drake.collision.CollisionChecker` (default: a
            new one with the scenario's ``collision`` settings).
        timing_checker: the checker that certifies the timed plans (default: a new, unpadded
            one; the scene is set on both by the planner system).
        meshcat_html: write a static Meshcat HTML animation of the run to this path.
        duration: simulate this long instead of ``scenario.duration``.
    """
    from dataclasses import replace

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if planner is not None and checker is None:
        checker = getattr(planner, "checker", None)
        if checker is None:
            raise InputError("checker: pass the CollisionChecker the given planner is bound to")
    checker = checker or scenario.make_checker()
    # the timed motion is certified without the planner's padding (the padding is a margin on top)
    timing_checker = timing_checker or replace(scenario.collision, padding=0.0).make_checker()
    planner = planner or scenario.make_planner(checker)
    scene = scenario.make_scene()
    meshcat = None
    if meshcat_html:
        meshcat = get_meshcat()
        meshcat.Delete()
        meshcat.DeleteRecording()
    loop = build_closed_loop(scene=scene, planner=planner, checker=checker, timing_checker=timing_checker,
                             goals=scenario.goal_sequence(),
                             controller=scenario.controller, timing=scenario.timing,
                             time_step=scenario.time_step, planner_period=scenario.planner_period,
                             meshcat=meshcat,
                             cameras=tuple(scenario.perception.cameras) if scenario.perception else (),
                             perception=scenario.perception.settings if scenario.perception else None)
    report = simulate_closed_loop(loop, q_start=scenario.start_q(), duration=duration or scenario.duration,
                                  sample_period=scenario.sample_period, goal_tolerance=scenario.goal_tolerance,
                                  record=meshcat is not None)
    if meshcat is not None:
        loop.visualizer.PublishRecording()
        draw_planned_obstacles(meshcat, report.plans)
        atomic_write_text(Path(meshcat_html), meshcat.StaticHtml())
    return report


#: Colour (RGBA) of the point obstacles a plan was made against, in the Meshcat replay.
OBSTACLE_RGBA = (1.0, 0.45, 0.0, 1.0)


def draw_planned_obstacles(meshcat, plans) -> int:
    """Draw the point obstacles the last plan made against any was planned against (the balls the
    perception made of the cameras' clouds, unseen space included) under ``planned/`` in orange,
    each point at its ball's diameter; returns how many points were drawn."""
    from pydrake.geometry import Rgba
    from pydrake.perception import PointCloud

    scene = next((p.scene for p in reversed(plans) if p.scene is not None and p.scene.points), None)
    if scene is None:
        return 0
    drawn = 0
    for k, ps in enumerate(scene.points):
        cloud = PointCloud(len(ps))
        cloud.mutable_xyzs()[:] = ps.xyz.T
        meshcat.SetObject(f"planned/{k}_{ps.label or 'points'}", cloud, point_size=2 * ps.radius,
                          rgba=Rgba(*OBSTACLE_RGBA))
        drawn += len(ps)
    return drawn
