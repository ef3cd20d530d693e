"""The goal input of the closed loop: :class:`GoalSequenceSource`, a piecewise-constant sequence
of goal joint positions over simulated time."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from ..errors import InputError
from ..robot import NUM_JOINTS, validate_q


class GoalSequenceSource(LeafSystem):
    """A piecewise-constant goal: ``goals[i][1]`` from time ``goals[i][0]`` until the next.

    .. pydrake_system::

        name: GoalSequenceSource
        output_ports:
        - goal

    Output ports:
        goal: (8,) the goal joint positions in force at the context time (the first goal
            before its time).

    Args:
        goals: ``[(time, q (8,)), ...]`` with increasing times.
    """

    def __init__(self, goals):
        super().__init__()
        goals = list(goals)
        if not goals:
            raise InputError("goals: expected at least one (time, q) pair")
        self._times = np.array([float(t) for t, _ in goals])
        if np.any(np.diff(self._times) <= 0) or not np.all(np.isfinite(self._times)):
            raise InputError(f"goals: times must be finite and increasing, got {self._times.tolist()}")
        self._goals = np.array([validate_q(q, f"goals[{i}]") for i, (_, q) in enumerate(goals)])
        self.goal_output_port = self.DeclareVectorOutputPort(
            "goal", NUM_JOINTS, self._calc_goal, prerequisites_of_calc={self.time_ticket()})

    def goal_at(self, t: float) -> np.ndarray:
        i = max(0, int(np.searchsorted(self._times, t, side="right")) - 1)
        return self._goals[i].copy()

    def _calc_goal(self, context, output):
        output.SetFromVector(self.goal_at(context.get_time()))
