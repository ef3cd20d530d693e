"""Sampling-based motion planning for NICOL's right arm: OMPL planners over the Drake checker.

The planners run in OMPL's ``RealVectorStateSpace(8)`` bounded by the arm's joint limits. A state
is valid when :meth:`CollisionChecker.check_config` says so (equal to Drake's answer), and an
edge is valid when it is *certified* (:meth:`CollisionChecker.check_edge`: conservative
advancement, clearance >= ``checker.clearance_floor`` all along it): OMPL's own discrete motion
checks are replaced by a :class:`ompl.base.MotionValidator`, so every edge a planner or the path
simplifier accepts is a certified one.

Every path that comes back is certified again as a whole (:meth:`CollisionChecker.certify_path`);
a path that fails is reported as ``"path_invalid"``, never as a success (when the simplified path
fails, the planner's own path is tried first). Paths start exactly at ``q_start`` and end exactly
at ``q_goal``. (Sampled edge checks, even at 0.005 rad, let about one path in six of an
optimising planner graze an obstacle by 0.1-4 mm between samples; certified edges cannot.)

Expected failures (start or goal invalid, no plan within the time budget) come back as a
:class:`~nicol_drake.planning.result.PlanResult` with a status (the one result of every planner:
``keypoints`` are the waypoints, ``times["planning"]`` / ``times["simplification"]`` OMPL's solve
and simplifier, ``statistics["num_collision_checks"]`` / ``statistics["straight_line"]``); misuse (a configuration of the wrong shape or with NaN, an
unknown setting) raises :class:`~nicol_drake.errors.InputError` /
:class:`~nicol_drake.errors.ConfigError`.

OMPL is imported lazily, on the first :class:`NumericPlanner`; importing this module is light.
On that first import OMPL's console log level is lowered to warnings (its default here prints
every planner's progress to stderr); call ``ompl.util.setLogLevel`` afterwards to change it.

Example::

    checker = CollisionChecker(scene)
    planner = NumericPlanner(checker, PlannerSettings(planner="prmstar", time_budget=1.0))
    result = planner.plan(q_start, q_goal)
    if result.success:
        waypoints = result.keypoints     # (K, 8)
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, fields

import numpy as np

from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..robot import ARM_LOWER, ARM_UPPER, NUM_JOINTS, validate_q
from ..validate import boolean, integer, number
from .result import PlanResult, endpoint_reason

logger = logging.getLogger(__name__)

#: Planner names and the OMPL geometric classes they select.
PLANNER_CLASSES = {
    "rrtconnect": "RRTConnect",
    "prmstar": "PRMstar",
    "bitstar": "BITstar",
    "aorrtc": "AORRTC",
    "informedrrtstar": "InformedRRTstar",
}
PLANNERS = tuple(PLANNER_CLASSES)
#: Planners that optimise path length (they use the whole time budget).
OPTIMIZING_PLANNERS = frozenset({"prmstar", "bitstar", "aorrtc", "informedrrtstar"})
#: Planners whose roadmap :class:`NumericPlanner` keeps across queries in one scene.
ROADMAP_PLANNERS = frozenset({"prmstar"})

#: Tolerance (rad) for "the planner's path starts at q_start / ends at q_goal"; the ends are
#: then set to exactly ``q_start`` / ``q_goal``.
ENDPOINT_TOLERANCE = 1e-9
_MAX_OMPL_SEED = 2**31 - 2


def _empty_path() -> np.ndarray:
    return np.zeros((0, NUM_JOINTS))


# --- settings ----------------------------------------------------------------------------------
#: The longest ``time_budget`` / ``simplify_time`` (s) a query may be given: an hour (a larger one
#: is a typo, and a query in a cage would use all of it without a word).
MAX_TIME_BUDGET = 3600.0


@dataclass(frozen=True)
class PlannerSettings:
    """How :class:`NumericPlanner` plans one query.

    Planner:
        planner: one of :data:`PLANNERS` (case-insensitive; stored lower-case).
        time_budget: seconds given to OMPL's ``solve`` (at most :data:`MAX_TIME_BUDGET`).
            RRTConnect stops at its first solution; the optimising planners (PRM*, BIT*, AORRTC,
            Informed RRT*) use all of it.
        seed: 0..2**31-2: reseeds OMPL's (process-wide) seed generator before each query
            (``ompl.util.RNG.setSeed``; OMPL refuses 0, so ``seed + 1`` is passed), or ``None``
            for OMPL's own seeding. RRTConnect then returns the same path every time; planners
            stopped by the clock (and a kept PRM* roadmap) depend on timing too.

    Path:
        simplify: shorten the planner's path with OMPL's ``PathSimplifier`` (``reduceVertices`` and
            ``partialShortcutPath`` rounds, every edge checked by Drake) within ``simplify_time``.
        simplify_time: seconds for the simplification.
        try_straight_line: check the straight segment ``q_start -> q_goal`` first and return it
            (2 points) when it is free, without calling OMPL.
    """

    planner: str = "rrtconnect"
    time_budget: float = 1.0
    seed: int | None = None
    simplify: bool = True
    simplify_time: float = 0.25
    try_straight_line: bool = True

    def __post_init__(self):
        if not isinstance(self.planner, str) or self.planner.lower() not in PLANNER_CLASSES:
            raise ConfigError(f"planner: unknown planner {self.planner!r}; expected one of {list(PLANNERS)}")
        object.__setattr__(self, "planner", self.planner.lower())
        for name in ("time_budget", "simplify_time"):
            object.__setattr__(self, name, number(name, getattr(self, name), low=0, low_open=True,
                                                  high=MAX_TIME_BUDGET, unit="(s)"))
        for name in ("simplify", "try_straight_line"):
            object.__setattr__(self, name, boolean(name, getattr(self, name)))
        object.__setattr__(self, "seed", integer("seed", self.seed, low=0, high=_MAX_OMPL_SEED, none_ok=True))

    @classmethod
    def from_dict(cls, d) -> "PlannerSettings":
        """Settings from a dict (e.g. parsed JSON/YAML); unknown keys raise :class:`ConfigError`."""

        return dataclass_from_dict(cls, d, "planner settings")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


# --- OMPL --------------------------------------------------------------------------------------
_ompl_modules = None


def _ompl():
    """``(ompl.base, ompl.geometric, ompl.util)``, imported on first use."""
    global _ompl_modules
    if _ompl_modules is None:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_WARN)
        _ompl_modules = (ob, og, ou)
    return _ompl_modules


def _seed_ompl(seed: int) -> None:
    """Reseed OMPL's seed generator; later RNGs (planners, samplers) are derived from it.

    OMPL logs an error when reseeding after its first RNG was made, but does reseed; that
    message is silenced here.
    """
    _, _, ou = _ompl()
    if not hasattr(ou, "RNG") or not hasattr(ou.RNG, "setSeed"):  # pragma: no cover
        logger.warning("this OMPL build has no RNG.setSeed; seed %d ignored", seed)
        return
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(int(seed) + 1)
    finally:
        ou.setLogLevel(level)


def _make_motion_validator_class():
    ob, _, _ = _ompl()

    class DrakeMotionValidator(ob.MotionValidator):
        """OMPL motion validator backed by :meth:`CollisionChecker.check_edge` (certified edges)."""

        def __init__(self, si, to_q, checker):
            super().__init__(si)
            self._to_q = to_q
            self._checker = checker

        def checkMotion(self, s1, s2, *rest):  # noqa: N802 (OMPL's name)
            return bool(self._checker.check_edge(self._to_q(s1), self._to_q(s2)))

    return DrakeMotionValidator


_motion_validator_class = None


class NumericPlanner:
    """An OMPL planner over a :class:`~nicol_drake.collision.CollisionChecker` (a
    :class:`~nicol_drake.planning.result.Planner`; ``name`` is the settings' planner).

    One instance serves many queries. With ``planner="prmstar"`` the roadmap is kept across
    queries as long as ``checker.scene`` stays the same (compared by value), so later queries
    refine the same graph (``planner.clearQuery()`` between them); it is dropped when the scene
    changes or on :meth:`reset`. The other planners start afresh on every query.

    Args:
        checker: the collision checker; its current scene is the one planned in.
        settings: the :class:`PlannerSettings` (default: RRTConnect, 1 s).
    """

    def __init__(self, checker, settings: PlannerSettings | None = None):
        global _motion_validator_class
        if settings is None:
            settings = PlannerSettings()
        if not isinstance(settings, PlannerSettings):
            raise ConfigError(f"settings: expected PlannerSettings, got {type(settings).__name__}")
        self.checker = checker
        self.settings = settings
        self.name = settings.planner
        ob, og, _ = _ompl()

        self._space = ob.RealVectorStateSpace(NUM_JOINTS)
        bounds = ob.RealVectorBounds(NUM_JOINTS)
        for i in range(NUM_JOINTS):
            bounds.setLow(i, float(ARM_LOWER[i]))
            bounds.setHigh(i, float(ARM_UPPER[i]))
        self._space.setBounds(bounds)
        # OMPL's own interpolations (path repair, subdivision) then step like Drake's edge check.
        self._space.setLongestValidSegmentFraction(
            min(1.0, float(checker.edge_step) / self._space.getMaximumExtent()))

        self._setup = og.SimpleSetup(self._space)
        # A closure over the checker only, not ``self``: no reference cycle through C++, so a
        # planner that goes out of scope is freed with its OMPL objects.
        to_q = self._to_q

        def is_valid(state) -> bool:
            return bool(checker.check_config(to_q(state)))

        self._validity = is_valid  # kept alive for OMPL
        self._setup.setStateValidityChecker(self._validity)
        self._si = self._setup.getSpaceInformation()
        if _motion_validator_class is None:
            _motion_validator_class = _make_motion_validator_class()
        self._motion_validator = _motion_validator_class(self._si, to_q, checker)  # kept alive
        self._si.setMotionValidator(self._motion_validator)
        if settings.planner in OPTIMIZING_PLANNERS:
            self._objective = ob.PathLengthOptimizationObjective(self._si)
            self._setup.setOptimizationObjective(self._objective)
        self._planner = None
        self._roadmap_scene = None
        self._roadmap_queries = 0
        self._start = self._space.allocState()
        self._goal = self._space.allocState()

    # --- OMPL state conversion ------------------------------------------------------------
    @staticmethod
    def _to_q(state) -> np.ndarray:
        return np.array([state[i] for i in range(NUM_JOINTS)])

    @staticmethod
    def _set_state(state, q) -> None:
        for i in range(NUM_JOINTS):
            state[i] = float(q[i])

    def _path_array(self, ompl_path) -> np.ndarray:
        n = ompl_path.getStateCount()
        if n == 0:
            return _empty_path()
        return np.array([self._to_q(ompl_path.getState(i)) for i in range(n)])

    # --- planner lifetime -----------------------------------------------------------------
    def reset(self) -> None:
        """Drop the planner (and a kept PRM* roadmap); the next query starts afresh."""
        self._planner = None
        self._roadmap_scene = None
        self._roadmap_queries = 0

    @property
    def roadmap_size(self) -> int:
        """Milestones in the kept PRM* roadmap (0 when there is none)."""
        if self._planner is None or self.settings.planner not in ROADMAP_PLANNERS:
            return 0
        return int(self._planner.milestoneCount())

    @property
    def roadmap_queries(self) -> int:
        """OMPL queries the kept PRM* roadmap has served (0 when there is none)."""
        return self._roadmap_queries if self.settings.planner in ROADMAP_PLANNERS else 0

    def _prepare_planner(self) -> None:
        _, og, _ = _ompl()
        name = self.settings.planner
        scene = self.checker.scene
        keep = (name in ROADMAP_PLANNERS and self._planner is not None
                and (scene is self._roadmap_scene or scene == self._roadmap_scene))
        if keep:
            self._planner.clearQuery()
            logger.debug("%s: reusing the roadmap (%d milestones, %d queries)", name,
                         self.roadmap_size, self._roadmap_queries)
        else:
            if self._planner is not None and name in ROADMAP_PLANNERS:
                logger.debug("%s: the scene changed; new roadmap", name)
            self._planner = getattr(og, PLANNER_CLASSES[name])(self._si)
            self._setup.setPlanner(self._planner)
            self._roadmap_scene = scene
            self._roadmap_queries = 0
        self._roadmap_queries += 1
        # ProblemDefinition.setStartAndGoalStates keeps earlier solutions; drop them.
        self._setup.getProblemDefinition().clearSolutionPaths()

    # --- planning -------------------------------------------------------------------------
    #: Fresh planning attempts when a path fails the final dense re-check (``path_invalid``).
    PATH_INVALID_RETRIES = 2

    def plan(self, q_start, q_goal) -> PlanResult:
        """Plan from ``q_start`` (8,) to ``q_goal`` (8,) in the checker's current scene.

        A path that fails the final dense re-check is planned again (up to
        :attr:`PATH_INVALID_RETRIES` more times; times and checks add up) before
        ``"path_invalid"`` is returned.
        """
        result = self._plan_once(q_start, q_goal)
        for attempt in range(1, self.PATH_INVALID_RETRIES + 1):
            if result.status != "path_invalid":
                break
            again = self._plan_once(q_start, q_goal, attempt)
            for name in ("planning", "simplification", "numeric", "total"):
                again.times[name] += result.times[name]
            again.statistics["num_collision_checks"] += result.statistics["num_collision_checks"]
            result = again
        return result

    def _plan_once(self, q_start, q_goal, attempt: int = 0) -> PlanResult:
        """One attempt of :meth:`plan`.

        Raises :class:`InputError` for a wrong shape or NaN/inf; a start or goal outside the
        limits or in collision is the status ``"start_invalid"`` / ``"goal_invalid"``.
        """
        settings = self.settings
        checker = self.checker
        q_start = validate_q(q_start, "q_start")
        q_goal = validate_q(q_goal, "q_goal")
        t_begin = time.perf_counter()
        checks_begin = checker.num_checks

        def result(status, path=None, *, planning_time=0.0, simplification_time=0.0,
                   straight_line=False, reason="") -> PlanResult:
            total = time.perf_counter() - t_begin
            res = PlanResult(status=status, keypoints=_empty_path() if path is None else path,
                             planner=settings.planner, reason=reason,
                             times={"planning": planning_time, "simplification": simplification_time,
                                    "numeric": total, "total": total},
                             statistics={"num_collision_checks": checker.num_checks - checks_begin,
                                         "straight_line": straight_line},
                             certified=status == "success", clearance_floor=checker.clearance_floor)
            logger.debug("%s: %s in %.3f s (%d checks, %d waypoints)", res.planner, res.status, total,
                         res.statistics["num_collision_checks"], len(res.keypoints))
            return res

        if not checker.check_config(q_start):
            return result("start_invalid", reason=endpoint_reason(checker, q_start, "start"))
        if not checker.check_config(q_goal):
            return result("goal_invalid", reason=endpoint_reason(checker, q_goal, "goal"))
        straight = np.vstack([q_start, q_goal])
        if np.array_equal(q_start, q_goal):
            return result("success", straight, straight_line=True)
        if settings.try_straight_line and checker.check_path(straight):
            return result("success", straight, straight_line=True)

        ob, og, _ = _ompl()
        if settings.seed is not None:  # before the planner and simplifier make their RNGs
            _seed_ompl((settings.seed + attempt) % (_MAX_OMPL_SEED + 1))
        self._prepare_planner()
        self._set_state(self._start, q_start)
        self._set_state(self._goal, q_goal)
        self._setup.setStartAndGoalStates(self._start, self._goal)

        t_solve = time.perf_counter()
        status = self._setup.solve(settings.time_budget)
        planning_time = time.perf_counter() - t_solve
        status_type = status.getStatus()
        claims_exact = bool(self._setup.haveExactSolutionPath())
        ompl_path = self._setup.getSolutionPath() if self._setup.haveSolutionPath() else None
        path = _empty_path() if ompl_path is None else self._path_array(ompl_path)
        if not (status_type == ob.PlannerStatus.EXACT_SOLUTION and claims_exact
                and _joins(path, q_start, q_goal)):
            # ompl 2.0.1's AORRTC, when the straight edge is free, reports "Invalid goal" with a
            # zero-length [goal, goal] path while haveExactSolutionPath() is True. Such a claim is
            # not trusted: the straight segment is checked here instead.
            if status_type == ob.PlannerStatus.INVALID_GOAL or claims_exact:
                logger.warning("%s: OMPL status %r, exact=%s, with a path of %d states that does "
                               "not join start and goal; checking the straight segment instead",
                               settings.planner, status.asString(), claims_exact, len(path))
                if checker.check_path(straight):
                    return result("success", straight, planning_time=planning_time, straight_line=True)
            logger.debug("%s: OMPL status %r", settings.planner, status.asString())
            return result("no_plan_found", planning_time=planning_time,
                          reason=f"{settings.planner} found no certified path within its {settings.time_budget:g} s "
                                 f"budget ({checker.num_checks - checks_begin:,} collision checks)")

        raw = path.copy()
        raw[0], raw[-1] = q_start, q_goal
        simplification_time = 0.0
        if settings.simplify and len(raw) > 2:
            t_simplify = time.perf_counter()
            self._simplify(og.PathSimplifier(self._si), ompl_path, t_simplify + settings.simplify_time)
            simplification_time = time.perf_counter() - t_simplify
            path = self._path_array(ompl_path)
            if _joins(path, q_start, q_goal):
                path[0], path[-1] = q_start, q_goal
                if checker.check_path(path):
                    return result("success", path, planning_time=planning_time,
                                  simplification_time=simplification_time)
                logger.warning("%s: the simplified path failed its certification; trying the planner's "
                               "own path", settings.planner)
            else:
                logger.warning("%s: the simplifier moved the path's ends; trying the planner's own "
                               "path", settings.planner)
        if checker.check_path(raw):
            return result("success", raw, planning_time=planning_time,
                          simplification_time=simplification_time)
        logger.warning("%s: the planned path failed its certification", settings.planner)
        return result("path_invalid", planning_time=planning_time, simplification_time=simplification_time,
                      reason=f"{settings.planner}'s path failed its certification (OMPL's own motion checks "
                             f"passed it)")

    @staticmethod
    def _simplify(simplifier, ompl_path, deadline: float) -> None:
        """Rounds of vertex reduction and partial shortcuts (every new edge checked by the
        motion validator) until a round gains less than 0.01 % of the length, or ``deadline``."""
        simplifier.reduceVertices(ompl_path)
        while time.perf_counter() < deadline:
            before = ompl_path.length()
            changed = simplifier.reduceVertices(ompl_path)
            if time.perf_counter() >= deadline:
                break
            changed = simplifier.partialShortcutPath(ompl_path) or changed
            if not changed or ompl_path.length() > before * (1 - 1e-4):
                break


def _joins(path: np.ndarray, q_start: np.ndarray, q_goal: np.ndarray) -> bool:
    """Whether ``path`` (K, 8) has >= 2 states, starts at ``q_start`` and ends at ``q_goal``."""
    return (len(path) >= 2
            and bool(np.allclose(path[0], q_start, rtol=0, atol=ENDPOINT_TOLERANCE))
            and bool(np.allclose(path[-1], q_goal, rtol=0, atol=ENDPOINT_TOLERANCE)))


def plan(checker, q_start, q_goal, settings: PlannerSettings | None = None) -> PlanResult:
    """Plan one query with a fresh :class:`NumericPlanner` (see :meth:`NumericPlanner.plan`)."""
    return NumericPlanner(checker, settings).plan(q_start, q_goal)


__all__ = ["PlannerSettings", "NumericPlanner", "plan", "PLANNERS", "OPTIMIZING_PLANNERS", "ROADMAP_PLANNERS"]
