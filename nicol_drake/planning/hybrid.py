"""The hybrid planner: the straight line when it is free, then diffusion, then a numeric planner
as the backup (the paper's proposal), optionally shortcut-smoothed, every returned plan certified
by the checker (:meth:`~nicol_drake.collision.CollisionChecker.certify_paths`)."""

from __future__ import annotations

import time

import numpy as np

from ..collision import interpolate_path
from ..robot import validate_q
from .result import PlanResult
from .smoothing import shortcut


def from_numeric(res) -> PlanResult:
    """A :class:`PlanResult` from a numeric planner's result."""
    path = res.path
    return PlanResult(status=res.status, keypoints=path,
                      path=interpolate_path(path) if len(path) else path,
                      planner=res.planner, times={"numeric": res.total_time, "total": res.total_time},
                      certified=res.certified, clearance_floor=res.clearance_floor)


class NumericAdapter:
    """A numeric planner with the planning call shape: ``plan(q_start, q_goal) -> PlanResult``."""

    def __init__(self, numeric, smooth: bool = False):
        self.numeric = numeric
        self.checker = numeric.checker
        self.smooth = smooth
        self.name = numeric.settings.planner

    def plan(self, q_start, q_goal) -> PlanResult:
        t0 = time.perf_counter()
        res = from_numeric(self.numeric.plan(q_start, q_goal))
        if res.success and self.smooth:
            _smooth(self.checker, res)
        res.times["total"] = time.perf_counter() - t0
        return res


def _smooth(checker, res: PlanResult) -> None:
    """Shortcut ``res`` (a certified plan) in place: each segment of the result is a certified
    shortcut or one of the plan's own segments, so the smoothed plan is certified too."""
    t = time.perf_counter()
    kp = shortcut(checker, res.keypoints)
    if len(kp) < len(res.keypoints):
        res.keypoints, res.path = kp, interpolate_path(kp)
    res.times["smoothing"] = res.times.get("smoothing", 0.0) + time.perf_counter() - t


class HybridPlanner:
    """The straight line when it is free, else the diffusion planner; when none of its candidates
    succeeds, the numeric planner.

    Args:
        diffusion: a :class:`~nicol_drake.planning.diffusion.DiffusionPlanner`.
        numeric: a :class:`~nicol_drake.numeric_planners.NumericPlanner` on the same checker.
        smooth: shortcut the chosen plan (re-checked) before returning it.
        direct_first: check the straight segment start -> goal at the final check step first and
            return it (``planner == "direct"``) when it is free: no plan is shorter, and about half
            of the tabletop queries are direct. ``False`` gives the paper's loop.
    """

    name = "hybrid"

    def __init__(self, diffusion, numeric, *, smooth: bool = True, direct_first: bool = True):
        if diffusion.checker is not numeric.checker:
            from ..errors import ConfigError

            raise ConfigError("numeric: must use the same CollisionChecker as the diffusion planner")
        self.diffusion = diffusion
        self.numeric = numeric
        self.checker = diffusion.checker
        self.smooth = smooth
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
                return PlanResult(status="success", keypoints=line, path=interpolate_path(line),
                                  planner="direct", times={"collision": direct_time, "total": direct_time},
                                  certified=True, clearance_floor=self.checker.clearance_floor)
        res = self.diffusion.plan(q_start, q_goal)
        res.times["collision"] += direct_time
        if res.status == "no_plan_found":
            backup = from_numeric(self.numeric.plan(q_start, q_goal))
            backup.times.update(inference=res.times["inference"], collision=res.times["collision"])
            backup.in_batch_success_rate = res.in_batch_success_rate
            backup.rounds = res.rounds
            res = backup
        if res.success and self.smooth:
            _smooth(self.checker, res)
        res.times["total"] = time.perf_counter() - t0
        return res


def make_planner(name: str, checker, *, checkpoint: str | None = None, diffusion_settings=None,
                 numeric_settings=None, smooth: bool = True, direct_first: bool = True):
    """A planner by name: ``diffusion``, ``hybrid`` (need ``checkpoint``) or a numeric planner's
    name (``rrtconnect``, ``prmstar``, ``bitstar``, ``aorrtc``, ``informedrrtstar``)."""
    from ..errors import ConfigError
    from ..numeric_planners import PLANNERS, NumericPlanner, PlannerSettings

    if name in PLANNERS:
        settings = numeric_settings or PlannerSettings(planner=name)
        if settings.planner != name:
            settings = PlannerSettings.from_dict({**settings.to_dict(), "planner": name})
        return NumericAdapter(NumericPlanner(checker, settings), smooth=False)
    if name not in ("diffusion", "hybrid"):
        raise ConfigError(f"planner: unknown planner {name!r}; expected diffusion, hybrid or one of {list(PLANNERS)}")
    if checkpoint is None:
        raise ConfigError(f"checkpoint: planner {name!r} needs a checkpoint (a shipped name or a path)")
    from ..learning.checkpoint import load_checkpoint
    from .diffusion import DiffusionPlanner, DiffusionSettings

    model = load_checkpoint(checkpoint)
    diffusion = DiffusionPlanner(model, checker, diffusion_settings or DiffusionSettings())
    if name == "diffusion":
        return diffusion
    numeric = NumericPlanner(checker, numeric_settings or PlannerSettings(planner="rrtconnect"))
    return HybridPlanner(diffusion, numeric, smooth=smooth, direct_first=direct_first)
