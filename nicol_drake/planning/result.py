"""The planner contract: :class:`Planner` (``plan(q_start, q_goal) -> PlanResult``) and the one
:class:`PlanResult` every planner of the project returns (numeric, diffusion, hybrid, direct)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..collision import interpolate_path
from ..errors import ConfigError, InputError
from ..robot.model import ARM_JOINT_NAMES, ARM_LOWER, ARM_UPPER

#: Statuses of a planning query. ``invalid_input`` is only used for batch queries that could
#: not be read (``nicol-drake plan --queries``); a planner raises for such input instead.
STATUSES = ("success", "start_invalid", "goal_invalid", "no_plan_found", "path_invalid")
#: Keys every result's ``times`` has (seconds; 0 when that stage did not run).
TIME_KEYS = ("inference", "collision", "repair", "retreat", "numeric", "planning", "simplification", "smoothing",
             "total")


def _empty() -> np.ndarray:
    return np.zeros((0, 8))


@dataclass
class PlanResult:
    """Outcome of ``planner.plan(q_start, q_goal)``, whichever planner answered.

    Attributes:
        status: one of :data:`STATUSES`.
        keypoints: (K, 8) waypoints from ``q_start`` to ``q_goal`` (K >= 2; exactly the start and
            goal at the ends); empty (0, 8) on failure. The motion is the polyline through them.
        path: (M, 8) the polyline sampled at most ``path_step`` rad apart (for plots and
            controllers that want dense waypoints); computed from ``keypoints`` when not given.
        planner: which planner made the plan: ``direct`` (the free straight line), ``diffusion``,
            or a numeric planner's name (``rrtconnect``, ...). A hybrid names the one it used.
        times: seconds, every key of :data:`TIME_KEYS`: ``inference`` (network), ``collision``
            (checks outside OMPL), ``repair`` (test-time repair), ``retreat`` (the retreat
            configurations' IK and checks, ``DiffusionSettings.retreat``), ``numeric`` (the numeric
            planner's whole call), ``planning`` / ``simplification`` (OMPL's solve and path
            simplifier, inside ``numeric``), ``smoothing`` (shortcuts), ``total``.
        statistics: what the planner counted, by name: ``rounds`` and ``in_batch_success_rate``
            (diffusion: continuation rounds used; share of the batch that reached the goal
            certified, NaN on a success with ``selection="first"``, which certifies only until
            the first certified candidate), ``num_collision_checks`` and ``straight_line``
            (numeric planners).
        certified: True when ``keypoints`` is certified: clearance >= ``clearance_floor`` (m) at
            every point of every straight segment between them (on the segments of
            ``local_floors``, their floor instead), for the project's collision model
            (:meth:`nicol_drake.collision.CollisionChecker.certify_paths`). Every success is.
        clearance_floor: the floor of that certificate (m).
        candidates: the diffusion batch's candidates, ``(keypoints (k, 8), round, certified)`` each,
            for plots; empty for other planners; not part of :meth:`to_dict`.
        reason: on a failure, why, in words a user can act on: the joint outside its limits, or
            the deepest colliding pair and its penetration (:func:`endpoint_reason`); the stage
            that found no plan and the budget it spent. Empty on a success.
        local_floors: ``{segment index: floor (m)}`` for the segments certified with a floor below
            ``clearance_floor``: the departure (index 0) and approach (the last index) of ends
            closer than the floor (:mod:`nicol_drake.planning.near_contact`); empty when every
            segment keeps ``clearance_floor``.
    """

    status: str
    keypoints: np.ndarray = field(default_factory=_empty)
    path: np.ndarray | None = None
    planner: str = ""
    times: dict = field(default_factory=dict)
    statistics: dict = field(default_factory=dict)
    certified: bool = False
    clearance_floor: float = 0.0
    candidates: list = field(default_factory=list, repr=False)
    reason: str = ""
    local_floors: dict = field(default_factory=dict)

    #: Largest step (rad) between consecutive samples of :attr:`path` when it is computed.
    path_step = 0.05

    def __post_init__(self):
        if self.status not in STATUSES:
            raise InputError(f"status: expected one of {list(STATUSES)}, got {self.status!r}")
        self.keypoints = np.asarray(self.keypoints, float).reshape(-1, 8)
        if self.path is None:
            if len(self.keypoints):
                self.path = interpolate_path(self.keypoints, self.path_step)
            else:
                self.path = _empty()
        self.path = np.asarray(self.path, float).reshape(-1, 8)
        unknown = set(self.times) - set(TIME_KEYS)
        if unknown:
            raise InputError(f"times: unknown key(s) {sorted(unknown)}; expected {list(TIME_KEYS)}")
        for k in TIME_KEYS:
            self.times[k] = float(self.times.get(k, 0.0))
        floors = {}
        for k, v in dict(self.local_floors or {}).items():
            i, f = int(k), float(v)
            if not (0 <= i < max(len(self.keypoints) - 1, 1)) or not (f > 0 and math.isfinite(f)):
                raise InputError(f"local_floors: segment {k!r} with floor {v!r} is not a segment of the "
                                 f"{len(self.keypoints)} keypoints with a floor > 0")
            floors[i] = f
        self.local_floors = floors

    def segment_floors(self):
        """(K-1,) the floor (m) each segment of :attr:`keypoints` is certified with, or ``None``
        when all keep :attr:`clearance_floor` (no local floors)."""
        if not self.local_floors or len(self.keypoints) < 2:
            return None
        out = np.full(len(self.keypoints) - 1, float(self.clearance_floor))
        for i, f in self.local_floors.items():
            out[i] = f
        return out

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def length(self) -> float:
        """Joint-space length (rad) of the polyline through :attr:`keypoints` (0 when empty)."""
        k = self.keypoints
        return float(np.linalg.norm(np.diff(k, axis=0), axis=1).sum()) if len(k) > 1 else 0.0

    def to_dict(self) -> dict:
        """A JSON-able dict (arrays as nested lists, ``nan`` as ``None``); :meth:`from_dict`
        reads it back."""
        def plain(v):
            if isinstance(v, (bool, np.bool_)):
                return bool(v)
            if isinstance(v, (int, np.integer)):
                return int(v)
            if isinstance(v, (float, np.floating)):
                return None if math.isnan(v) else float(v)
            return v

        return {"status": self.status, "success": self.success, "planner": self.planner,
                "keypoints": self.keypoints.tolist(), "path": self.path.tolist(), "length": self.length,
                "times": {k: float(v) for k, v in self.times.items()},
                "statistics": {k: plain(v) for k, v in self.statistics.items()},
                "certified": bool(self.certified), "clearance_floor": float(self.clearance_floor),
                "reason": self.reason,
                "local_floors": [[int(i), float(f)] for i, f in sorted(self.local_floors.items())]}

    @classmethod
    def from_dict(cls, d) -> "PlanResult":
        """Inverse of :meth:`to_dict`; unknown keys raise :class:`ConfigError`."""
        if not isinstance(d, dict):
            raise InputError(f"plan result: expected a mapping, got {type(d).__name__}")
        d = {k: v for k, v in d.items() if k not in ("success", "length")}
        known = {"status", "keypoints", "path", "planner", "times", "statistics", "certified", "clearance_floor",
                 "reason", "local_floors"}
        unknown = set(d) - known
        if unknown:
            raise ConfigError(f"plan result: unknown key(s) {sorted(map(str, unknown))}")
        stats = dict(d.get("statistics") or {})
        if stats.get("in_batch_success_rate", 0.0) is None:
            stats["in_batch_success_rate"] = float("nan")
        floors = d.get("local_floors") or []
        try:
            floors = {int(i): float(f) for i, f in (floors.items() if isinstance(floors, dict) else floors)}
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"plan result: local_floors: expected [[segment, floor], ...], got {floors!r}") from exc
        return cls(**{**d, "statistics": stats, "local_floors": floors})


def endpoint_reason(checker, q, which: str) -> str:
    """Why ``q`` (the ``which`` end: ``"start"`` or ``"goal"``) is not a valid configuration in
    ``checker``'s scene: the joints outside their limits, or the deepest colliding pairs and
    their penetration."""
    q = np.asarray(q, float)
    out = [f"{ARM_JOINT_NAMES[j]} = {q[j]:.4f} rad outside [{ARM_LOWER[j]:.4f}, {ARM_UPPER[j]:.4f}]"
           for j in range(len(q)) if not ARM_LOWER[j] <= q[j] <= ARM_UPPER[j]]
    if out:
        return f"the {which} is outside the joint limits: " + "; ".join(out)
    pairs = checker.collisions(q)
    if not pairs:
        return f"the {which} is not collision-free by the checker (padding {checker.padding:g} m)"
    first = pairs[0]
    more = f" (and {len(pairs) - 1} more pair{'s' * (len(pairs) > 2)})" if len(pairs) > 1 else ""
    return f"the {which} collides: {first['a']} with {first['b']}, {1e3 * first['depth']:.1f} mm deep{more}"


@runtime_checkable
class Planner(Protocol):
    """Any planner of the project: bound to a :class:`~nicol_drake.collision.CollisionChecker`
    (``checker``, whose scene it plans in), with a ``name``, and
    ``plan(q_start (8,), q_goal (8,)) -> PlanResult``.

    ``plan`` raises :class:`~nicol_drake.errors.InputError` for a configuration of the wrong
    shape or with NaN; every expected failure (start or goal invalid, no plan) is a status.
    """

    name: str
    checker: object

    def plan(self, q_start, q_goal) -> PlanResult: ...  # pragma: no cover
