"""Retreat configurations: the hand moved a short way along a direction, its orientation kept.

A grasp inside a compartment (a shelf's) is left along the way the hand came in; the network
plans far better between such retreat configurations than between the grasps themselves
(docs/decisions.md; ``experiments/retreat_experiment.py``). This module
finds them: Drake's ``InverseKinematics`` for the hand point (``r_laser``) moved by ``distance``
along ``direction`` (world frame), the orientation of the hand at ``q`` kept, seeded at and pulled
towards ``q``; a solution counts when it is inside the joint limits, collision-free and the
straight joint-space segment from ``q`` to it is certified by the checker.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import InputError
from ..robot import validate_q
from ..robot.ik import HAND_FRAME, SideGraspConfig, SideGraspSampler

#: The side grasps' approach is fingers forward (+x): they are left towards the robot.
TOWARDS_ROBOT = (-1.0, 0.0, 0.0)
#: Which queries ``DiffusionSettings.retreat`` retreats in: every failed one, or only those with
#: an end whose hand is covered (:func:`hand_covered`: under a shelf's board).
RETREAT_WHERE = ("always", "covered")


def hand_pose(checker, q, context=None):
    """World pose (a ``RigidTransform``) of the hand frame (``r_laser``) at ``q``, computed in
    ``context`` (a context of the checker's plant) when given: it saves creating one, ~0.25 ms."""

    plant = checker.model.plant
    context = plant.CreateDefaultContext() if context is None else context
    plant.SetPositions(context, np.asarray(q, float))
    return plant.GetFrameByName(HAND_FRAME).CalcPoseInWorld(context)


def hand_point(checker, q, context=None) -> np.ndarray:
    """World position of the hand point at ``q`` (see :func:`hand_pose`)."""
    return hand_pose(checker, q, context).translation()


@lru_cache(maxsize=8)
def _sorted_by_x(points) -> tuple[np.ndarray, np.ndarray]:
    """A point set's order by x and its sorted x (kept for the last few sets: a query tests both
    ends of the same scene)."""
    order = np.argsort(points.xyz[:, 0], kind="stable")
    return order, points.xyz[order, 0]


def points_above(points, p, height: float) -> bool:
    """Whether the vertical ray from ``p`` (3,) meets a ball of ``points`` (a
    :class:`~nicol_drake.scene.PointSet`) within ``height`` (m): only the slab ``|x - p_x| <= r``
    of the points sorted by x is looked at."""
    order, xs = _sorted_by_x(points)
    r = points.radius
    lo, hi = np.searchsorted(xs, [p[0] - r, p[0] + r])
    d = points.xyz[order[lo:hi]] - p
    return bool(np.any((np.hypot(d[:, 0], d[:, 1]) <= r) & (d[:, 2] >= -r) & (d[:, 2] <= height + r)))


def hand_covered(checker, q, *, height: float = 0.5, context=None) -> bool:
    """Whether an obstacle of the checker's scene lies above the hand point at ``q``: the vertical
    ray from it meets a cuboid or a point ball within ``height`` (m). A grasp inside a shelf's compartment is
    covered (the board above); one on a tabletop, in clutter, in an open bin or on top of a shelf
    is not. The hybrid retreats only in queries with a covered end (``retreat_where="covered"``):
    elsewhere the -x retreat rarely has a solution or helps (``experiments/retreat_experiment.py``)."""
    q = validate_q(q, "q")
    if not (isinstance(height, (int, float)) and not isinstance(height, bool) and np.isfinite(height) and height > 0):
        raise InputError(f"height: expected a positive length (m), got {height!r}")
    scene = checker.scene
    if scene is None or not (scene.cuboids or scene.points):
        return False
    p = hand_point(checker, q, context)
    if any(points_above(ps, p, height) for ps in scene.points):
        return True
    up = np.array([0.0, 0.0, 1.0])
    for c in scene.cuboids:
        R = c.rotation()
        o = R.T @ (p - np.asarray(c.translation))      # ray origin and direction in the box frame
        u = R.T @ up
        half = 0.5 * np.asarray(c.size)
        lo, hi = 0.0, float(height)
        for k in range(3):
            if abs(u[k]) < 1e-12:
                if abs(o[k]) > half[k]:
                    break
                continue
            t1, t2 = (-half[k] - o[k]) / u[k], (half[k] - o[k]) / u[k]
            lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
            if lo > hi:
                break
        else:
            return True
    return False


def retreat_configuration(checker, q, *, direction=TOWARDS_ROBOT, distances=(0.15, 0.225)):
    """The first of ``distances`` (m) whose retreat from ``q`` along ``direction`` has a solution
    (see the module docstring): ``(q_retreat, distance)``, or ``(None, None)`` when none has. The
    IK is :class:`~nicol_drake.robot.ik.SideGraspSampler`'s, with the hand's orientation at ``q`` and
    ``q`` as its nominal posture (its tolerances, limit margin and collision check)."""

    q = validate_q(q, "q", check_limits=True)
    u = np.asarray(direction, float)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-9:
        raise InputError(f"direction: expected a finite, non-zero 3-vector, got {direction!r}")
    u = u / np.linalg.norm(u)
    distances = [float(d) for d in distances]
    if not distances or any(not (np.isfinite(d) and d > 0) for d in distances):
        raise InputError(f"distances: expected positive lengths (m), got {distances!r}")
    X = hand_pose(checker, q)
    solver = SideGraspSampler(checker, SideGraspConfig(nominal=tuple(float(v) for v in q)), orientation=X.rotation())
    for d in distances:
        sol = solver.solve(X.translation() + d * u, q_guess=q)
        if sol is not None and checker.check_path(np.array([q, sol.q])):
            return sol.q, d
    return None, None


__all__ = ["retreat_configuration", "hand_covered", "hand_point", "hand_pose", "TOWARDS_ROBOT", "RETREAT_WHERE"]
