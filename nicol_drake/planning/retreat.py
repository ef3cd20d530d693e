"""Retreat configurations: the hand moved a short way along a direction, its orientation kept.

A grasp inside a compartment (a shelf's) is left along the way the hand came in; the network
plans far better between such retreat configurations than between the grasps themselves
(``tools/retreat_experiment.py``: 14 of 20 blocked shelf test queries against 4). This module
finds them: Drake's ``InverseKinematics`` for the hand point (``r_laser``) moved by ``distance``
along ``direction`` (world frame), the orientation of the hand at ``q`` kept, seeded at and pulled
towards ``q``; a solution counts when it is inside the joint limits, collision-free and the
straight joint-space segment from ``q`` to it is certified by the checker.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..robot import validate_q

#: The side grasps' approach is fingers forward (+x): they are left towards the robot.
TOWARDS_ROBOT = (-1.0, 0.0, 0.0)


def retreat_configuration(checker, q, *, direction=TOWARDS_ROBOT, distances=(0.15, 0.225)):
    """The first of ``distances`` (m) whose retreat from ``q`` along ``direction`` has a solution
    (see the module docstring): ``(q_retreat, distance)``, or ``(None, None)`` when none has. The
    IK is :class:`~nicol_drake.ik.SideGraspSampler`'s, with the hand's orientation at ``q`` and
    ``q`` as its nominal posture (its tolerances, limit margin and collision check)."""
    from ..ik import HAND_FRAME, SideGraspConfig, SideGraspSampler

    q = validate_q(q, "q", check_limits=True)
    u = np.asarray(direction, float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-9:
        raise InputError(f"direction: expected a finite, non-zero 3-vector, got {direction!r}")
    u = u / np.linalg.norm(u)
    distances = [float(d) for d in distances]
    if not distances or any(not (np.isfinite(d) and d > 0) for d in distances):
        raise InputError(f"distances: expected positive lengths (m), got {distances!r}")
    plant = checker.model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X = plant.GetFrameByName(HAND_FRAME).CalcPoseInWorld(context)
    solver = SideGraspSampler(checker, SideGraspConfig(nominal=tuple(float(v) for v in q)), orientation=X.rotation())
    for d in distances:
        sol = solver.solve(X.translation() + d * u, q_guess=q)
        if sol is not None and checker.check_path(np.array([q, sol.q])):
            return sol.q, d
    return None, None


__all__ = ["retreat_configuration", "TOWARDS_ROBOT"]
