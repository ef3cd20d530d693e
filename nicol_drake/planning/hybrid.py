"""The hybrid planner: the straight line when it is free, then diffusion, then a numeric planner
as the backup (the paper's proposal), optionally shortcut-smoothed, every returned plan certified
by the checker (:meth:`~nicol_drake.collision.CollisionChecker.certify_paths`)."""

from __future__ import annotations

import time

import numpy as np

from ..collision import interpolate_path
from ..errors import ConfigError
from ..robot import validate_q
from .result import PlanResult
from .smoothing import corner_cuts, partial_shortcuts, shortcut

#: The hybrid's corner cuts (docs/decisions.md, smoothing): the fractions of the
#: neighbouring segments a cut spans, Drake's exact steps a cut may take (a cut that grazes an
#: obstacle for longer is not made), the least a cut must save, relative to the plan's length, to
#: be tried (a cut that saves less costs as much), and vertices without a certified cut frozen.
CORNER_FRACTIONS = (0.5, 0.2)
CORNER_DRAKE_STEPS = 1
CORNER_MIN_GAIN = 0.003
CORNER_FREEZE = True


def _smooth(checker, res: PlanResult, rounds: int = 0, corner_rounds: int = 0) -> None:
    """Shorten ``res`` (a certified plan) in place: vertex reduction, then ``rounds`` rounds of
    batched shortcuts between points inside segments, then ``corner_rounds`` rounds of corner
    cuts; each segment of the result is a certified shortcut or cut or a piece of one of the
    plan's own segments, so the smoothed plan is certified too."""
    t = time.perf_counter()
    kp = shortcut(checker, res.keypoints)
    if rounds:
        kp = partial_shortcuts(checker, kp, rounds=rounds)
    if corner_rounds:
        kp = corner_cuts(checker, kp, rounds=corner_rounds, fractions=CORNER_FRACTIONS, drake_steps=CORNER_DRAKE_STEPS,
                         min_gain=CORNER_MIN_GAIN, freeze=CORNER_FREEZE)
    if not np.array_equal(kp, res.keypoints):
        res.keypoints, res.path = kp, interpolate_path(kp, res.path_step)
    res.times["smoothing"] = res.times.get("smoothing", 0.0) + time.perf_counter() - t


class HybridPlanner:
    """The straight line when it is free, else the diffusion planner; when none of its candidates
    succeeds, the numeric planner.

    Args:
        diffusion: a :class:`~nicol_drake.planning.diffusion.DiffusionPlanner`.
        numeric: a :class:`~nicol_drake.planning.numeric.NumericPlanner` on the same checker.
        smooth: shortcut the chosen plan (re-checked) before returning it.
        smooth_rounds: rounds of shortcuts between points inside segments after the vertex
            reduction (:func:`~nicol_drake.planning.smoothing.partial_shortcuts`, 32
            candidates a round in one batch).
        corner_rounds: rounds of certified corner cuts after them
            (:func:`~nicol_drake.planning.smoothing.corner_cuts`).
        direct_first: check the straight segment start -> goal at the final check step first and
            return it (``planner == "direct"``) when it is free: no plan is shorter, and about half
            of the tabletop queries are direct. ``False`` gives the paper's loop.

    ``make_planner("hybrid", checker)`` builds its diffusion planner with the hybrid's settings
    (:data:`~nicol_drake.planning.diffusion.HYBRID`, with what its spec overrides); a
    :class:`~nicol_drake.planning.diffusion.DiffusionPlanner` built directly and passed here keeps
    its own (``dataclasses.replace(HYBRID, ...)`` gives it the hybrid's).
    """

    name = "hybrid"

    def __init__(self, diffusion, numeric, *, smooth: bool = True, direct_first: bool = True, smooth_rounds: int = 0,
                 corner_rounds: int = 4):
        if diffusion.checker is not numeric.checker:
            raise ConfigError("numeric: must use the same CollisionChecker as the diffusion planner")
        self.diffusion = diffusion
        self.numeric = numeric
        self.checker = diffusion.checker
        self.smooth = smooth
        self.smooth_rounds = int(smooth_rounds)
        self.corner_rounds = int(corner_rounds)
        self.direct_first = direct_first

    def plan(self, q_start, q_goal) -> PlanResult:
        t0 = time.perf_counter()
        q_start = validate_q(q_start, "q_start")
        q_goal = validate_q(q_goal, "q_goal")
        direct_time = 0.0
        if self.direct_first:
            # an invalid start or goal fails this check too; the diffusion planner names which
            line = np.array([q_start, q_goal])
            free = self.checker.check_path(line)
            direct_time = time.perf_counter() - t0
            if free:
                return PlanResult(status="success", keypoints=line, planner="direct", times={"collision": direct_time, "total": direct_time},
                                  certified=True, clearance_floor=self.checker.clearance_floor)
        res = self.diffusion.plan(q_start, q_goal)
        res.times["collision"] += direct_time
        if res.status in ("start_invalid", "goal_invalid"):
            res.planner = self.name  # the hybrid's own check of its ends, whichever stage made it
        if res.status == "no_plan_found":
            backup = self.numeric.plan(q_start, q_goal)
            for key in ("inference", "collision", "repair", "retreat"):
                backup.times[key] += res.times[key]
            backup.statistics.update(res.statistics)
            backup.candidates = res.candidates
            if not backup.success:
                backup.reason = f"the network: {res.reason}; then the backup: {backup.reason}"
            res = backup
        if res.success and self.smooth:
            _smooth(self.checker, res, self.smooth_rounds, self.corner_rounds)
        res.times["total"] = time.perf_counter() - t0
        return res
