"""What one closed-loop run did: :class:`ClosedLoopReport` (goal reached, errors, contacts,
timings, per-plan figures and the joint samples), with its JSON form and a text summary."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..robot import NUM_JOINTS
from .contacts import ContactRecord


@dataclass(eq=False)
class ClosedLoopReport:
    """What happened in one closed-loop run (simulated times in s, angles in rad).

    Attributes:
        goal_reached: ``final_error <= goal_tolerance``.
        final_error: Euclidean norm of ``q(end) - final goal``.
        max_tracking_error: largest Euclidean norm of ``q - q_desired`` over the samples.
        reference_acceleration_ratio: largest ``|v_d(t_k) - v_d(t_k-1)| / (t_k - t_k-1)`` over
            the samples and joints, relative to the joint acceleration limits: at most 1 when the
            reference velocity is continuous and its acceleration within the limits (a jump, e.g.
            at a splice, shows as a large ratio).
        arm_contact: any contact of the arm with a scene obstacle or NICOL's fixed parts
            (table included) at a sampled step.
        self_contact: any contact between two moving arm links (not collision-filtered).
        contacts: one :class:`ContactRecord` per body pair in contact.
        execution_time: simulated time at which the last successful plan's trajectory ends
            (``nan`` without one).
        settle_time: first sample time from which ``||q - final goal|| <= goal_tolerance``
            holds to the end (``nan`` when it never does).
        duration: simulated seconds.
        wall_time: wall-clock seconds of the simulation, planning included.
        num_plans / num_replans: planning attempts / attempts after the initial one.
        planning_times / timing_times: wall-clock seconds of each attempt in the planner and
            in TOPPRA timing.
        plan_statuses / plan_times / plan_durations / plan_deviations: per attempt.
        final_status: the planner system's status at the end.
        times, q, q_desired: the samples (N,), (N, 8), (N, 8).
        final_goal: (8,).
        plans: every planning attempt (:class:`~nicol_drake.systems.planner_system.ExecutionPlan`,
            each with the planner's whole result as ``.result``); not part of :meth:`to_dict`.
    """

    goal_reached: bool
    final_error: float
    goal_tolerance: float
    max_tracking_error: float
    reference_acceleration_ratio: float
    arm_contact: bool
    self_contact: bool
    contacts: list[ContactRecord]
    execution_time: float
    settle_time: float
    duration: float
    wall_time: float
    num_plans: int
    num_replans: int
    planning_times: list[float]
    timing_times: list[float]
    plan_statuses: list[str]
    plan_times: list[float]
    plan_durations: list[float]
    plan_deviations: list[float]
    final_status: str
    final_goal: np.ndarray
    times: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, NUM_JOINTS)))
    q_desired: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, NUM_JOINTS)))
    plans: tuple = field(repr=False, default=())

    def to_dict(self) -> dict:
        """The scalar results (no sample arrays), JSON-able."""
        return {
            "goal_reached": bool(self.goal_reached), "final_error": float(self.final_error),
            "goal_tolerance": float(self.goal_tolerance), "max_tracking_error": float(self.max_tracking_error),
            "reference_acceleration_ratio": float(self.reference_acceleration_ratio),
            "arm_contact": bool(self.arm_contact), "self_contact": bool(self.self_contact),
            "contacts": [vars(c) for c in self.contacts], "execution_time": float(self.execution_time),
            "settle_time": float(self.settle_time), "duration": float(self.duration),
            "wall_time": float(self.wall_time), "num_plans": int(self.num_plans),
            "num_replans": int(self.num_replans), "planning_times": [float(t) for t in self.planning_times],
            "timing_times": [float(t) for t in self.timing_times], "plan_statuses": list(self.plan_statuses),
            "plan_times": [float(t) for t in self.plan_times],
            "plan_durations": [float(t) for t in self.plan_durations],
            "plan_deviations": [float(t) for t in self.plan_deviations], "final_status": self.final_status,
        }

    def summary(self) -> str:
        """A few human-readable lines."""
        lines = [
            f"goal reached: {'yes' if self.goal_reached else 'NO'} (final joint error {self.final_error:.3g} rad, "
            f"tolerance {self.goal_tolerance:g})",
            f"max tracking error: {self.max_tracking_error:.3g} rad; reference acceleration up to "
            f"{self.reference_acceleration_ratio:.2f}x the limits",
            f"arm contact with obstacles/table: {'YES' if self.arm_contact else 'none'}; "
            f"self contact: {'YES' if self.self_contact else 'none'}",
        ]
        for c in self.contacts:
            lines.append(f"  {c.kind}: {c.body_a} - {c.body_b} at t = {c.first_time:.2f}..{c.last_time:.2f} s, "
                         f"depth up to {1e3 * c.max_depth:.1f} mm")
        lines += [
            f"execution time: {self.execution_time:.2f} s ("
            f"{'did not settle' if math.isnan(self.settle_time) else f'settled at {self.settle_time:.2f} s'}) of "
            f"{self.duration:.2f} s simulated in {self.wall_time:.2f} s wall",
            f"plans: {self.num_plans} ({self.num_replans} re-plans); final status {self.final_status!r}",
        ]
        for i, (t, st, pt, tt, d, dev) in enumerate(zip(self.plan_times, self.plan_statuses, self.planning_times,
                                                         self.timing_times, self.plan_durations,
                                                         self.plan_deviations)):
            plan = self.plans[i] if i < len(self.plans) else None
            obstacles = f" (against {plan.obstacles})" if plan is not None and plan.obstacles else ""
            lead = ""
            if plan is not None and plan.lead_in is not None:
                lead = f", after braking {plan.lead_in_duration:.2f} s" + (
                    "" if plan.lead_in.certified else " (the brake is NOT certified in the new scene)")
            if st == "success":
                lines.append(f"  plan {i} at t = {t:.2f} s: {st}{obstacles}, planning {1e3 * pt:.1f} ms, timing "
                             f"{1e3 * tt:.1f} ms, duration {d:.2f} s{lead}, deviation {dev:.4f} rad")
            else:
                why = plan.result.reason if plan is not None and plan.result is not None else ""
                lines.append(f"  plan {i} at t = {t:.2f} s: {st}{obstacles}, planning {1e3 * pt:.1f} ms"
                             + (f": {why}" if why else ""))
        return "\n".join(lines)
