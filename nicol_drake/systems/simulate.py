"""Running a built closed loop: :func:`simulate_closed_loop` drives it with Drake's
``Simulator`` and samples it every ``sample_period`` (executed and desired joint positions, the
planner status, and the scene graph's penetrations between the moving arm links and anything
else) into a :class:`~nicol_drake.systems.loop_report.ClosedLoopReport`."""

from __future__ import annotations

import time

import numpy as np

from ..errors import InputError
from ..robot import NUM_JOINTS, validate_q
from .contacts import ContactMonitor
from .diagram import ClosedLoop
from .loop_report import ClosedLoopReport


def simulate_closed_loop(loop: ClosedLoop, *, q_start, duration: float, sample_period: float = 0.01,
                         goal_tolerance: float = 0.01, final_goal=None, record: bool = False) -> ClosedLoopReport:
    """Simulate ``loop`` from ``q_start`` at rest for ``duration`` seconds; sample, check contacts.

    ``final_goal`` defaults to the goal source's last goal. With ``record`` and a visualizer, the
    Meshcat animation is recorded (publish it with ``loop.visualizer.PublishRecording()``).
    """
    from pydrake.systems.analysis import Simulator

    q_start = validate_q(q_start, "q_start", check_limits=True)
    if not duration > 0 or not sample_period > 0:
        raise InputError(f"duration/sample_period: expected > 0, got {duration!r}, {sample_period!r}")
    final_goal = loop.goal_source.goal_at(np.inf) if final_goal is None else validate_q(final_goal, "final_goal")
    simulator = Simulator(loop.diagram)
    root = simulator.get_mutable_context()
    plant_context = loop.plant.GetMyMutableContextFromRoot(root)
    loop.plant.SetPositions(plant_context, q_start)
    loop.plant.SetVelocities(plant_context, np.zeros(NUM_JOINTS))
    planner_context = loop.planner_system.GetMyContextFromRoot(root)
    sg_context = loop.scene_graph.GetMyContextFromRoot(root)
    query_port = loop.scene_graph.get_query_output_port()
    desired_port = loop.planner_system.desired_state_output_port
    monitor = ContactMonitor(loop.plant)
    if record and loop.visualizer is not None:
        loop.visualizer.StartRecording()

    times, qs, qds, vds = [], [], [], []

    def sample():
        t = root.get_time()
        times.append(t)
        qs.append(loop.plant.GetPositions(plant_context).copy())
        desired = np.asarray(desired_port.Eval(planner_context))
        qds.append(desired[:NUM_JOINTS].copy())
        vds.append(desired[NUM_JOINTS:].copy())
        monitor.sample(t, query_port.Eval(sg_context))

    wall_begin = time.perf_counter()
    simulator.Initialize()
    sample()
    n = int(np.ceil(duration / sample_period - 1e-9))
    for k in range(1, n + 1):
        simulator.AdvanceTo(min(k * sample_period, duration))
        sample()
    wall_time = time.perf_counter() - wall_begin
    if record and loop.visualizer is not None:
        loop.visualizer.StopRecording()

    state = loop.planner_system.get_planner_state(planner_context)
    status = loop.planner_system.status_output_port.Eval(planner_context)
    times, qs, qds, vds = np.array(times), np.array(qs), np.array(qds), np.array(vds)
    # the reference's acceleration as the change of its velocity between samples: a jump in the
    # velocity (a splice that is not continuous) shows here, where the acceleration output would
    # not see it; a continuous velocity within the limits gives at most 1
    limits = loop.planner_system.timing.acceleration_limits
    dt = np.diff(times)
    keep = dt > 1e-12
    ratio = (np.abs(np.diff(vds, axis=0))[keep] / dt[keep, None] / limits) if keep.any() else np.zeros((1, 1))
    errors_to_goal = np.linalg.norm(qs - final_goal, axis=1)
    final_error = float(errors_to_goal[-1])
    outside = np.flatnonzero(errors_to_goal > goal_tolerance)
    if final_error > goal_tolerance:
        settle_time = float("nan")
    else:
        settle_time = float(times[outside[-1] + 1]) if outside.size else float(times[0])
    successes = [p for p in state.history if p.success]
    contacts = sorted(monitor.records.values(), key=lambda c: c.first_time)
    history = state.history
    return ClosedLoopReport(
        goal_reached=final_error <= goal_tolerance, final_error=final_error, goal_tolerance=float(goal_tolerance),
        max_tracking_error=float(np.linalg.norm(qs - qds, axis=1).max()),
        reference_acceleration_ratio=float(ratio.max(initial=0.0)),
        arm_contact=any(c.kind != "self" for c in contacts), self_contact=any(c.kind == "self" for c in contacts),
        contacts=contacts, execution_time=successes[-1].end_time if successes else float("nan"),
        settle_time=settle_time, duration=float(times[-1]), wall_time=wall_time, num_plans=len(history), plans=tuple(history),
        num_replans=state.num_replans, planning_times=[p.planning_time for p in history],
        timing_times=[p.timing_time for p in history], plan_statuses=[p.status for p in history],
        plan_times=[p.start_time for p in history], plan_durations=[p.duration for p in history],
        plan_deviations=[p.timed.max_deviation if p.timed is not None else float("nan") for p in history],
        final_status=str(status), final_goal=final_goal, times=times, q=qs, q_desired=qds)
