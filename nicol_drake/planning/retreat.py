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
from ..robot import ARM_LOWER, ARM_UPPER, validate_q

#: The side grasps' approach is fingers forward (+x): they are left towards the robot.
TOWARDS_ROBOT = (-1.0, 0.0, 0.0)


def retreat_configuration(checker, q, *, direction=TOWARDS_ROBOT, distances=(0.15, 0.225),
                          position_tolerance: float = 1e-3, orientation_tolerance: float = 0.01):
    """The first of ``distances`` (m) whose retreat from ``q`` along ``direction`` has a solution
    (see the module docstring): ``(q_retreat, distance)``, or ``(None, None)`` when none has."""
    from pydrake.math import RotationMatrix
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve

    from ..ik import HAND_FRAME

    q = validate_q(q, "q", check_limits=True)
    u = np.asarray(direction, float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-9:
        raise InputError(f"direction: expected a finite, non-zero 3-vector, got {direction!r}")
    u = u / np.linalg.norm(u)
    distances = [float(d) for d in distances]
    if not distances or any(not (np.isfinite(d) and d > 0) for d in distances):
        raise InputError(f"distances: expected positive lengths (m), got {distances!r}")
    plant = checker.model.plant
    frame = plant.GetFrameByName(HAND_FRAME)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X = frame.CalcPoseInWorld(context)
    for d in distances:
        target = X.translation() + d * u
        tol = position_tolerance / np.sqrt(3) * 0.5
        ik = InverseKinematics(plant, with_joint_limits=True)
        ik.AddPositionConstraint(frame, np.zeros(3), plant.world_frame(), target - tol, target + tol)
        ik.AddOrientationConstraint(plant.world_frame(), X.rotation(), frame, RotationMatrix(),
                                    orientation_tolerance * 0.5)
        prog = ik.get_mutable_prog()
        prog.AddQuadraticErrorCost(np.eye(len(q)), q, ik.q())
        prog.SetInitialGuess(ik.q(), q)
        result = Solve(prog)
        if not result.is_success():
            continue
        q_r = np.clip(result.GetSolution(ik.q()), ARM_LOWER, ARM_UPPER)
        plant.SetPositions(context, q_r)
        X_r = frame.CalcPoseInWorld(context)
        if np.linalg.norm(X_r.translation() - target) > position_tolerance:
            continue
        if X_r.rotation().multiply(X.rotation().inverse()).ToAngleAxis().angle() > orientation_tolerance:
            continue
        if checker.check_path(np.array([q, q_r])):
            return q_r, d
    return None, None


__all__ = ["retreat_configuration", "TOWARDS_ROBOT"]
