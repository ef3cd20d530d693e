"""The result of a planning query, whichever planner answered it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

STATUSES = ("success", "start_invalid", "goal_invalid", "no_plan_found", "path_invalid")


def _empty() -> np.ndarray:
    return np.zeros((0, 8))


@dataclass
class PlanResult:
    """Outcome of ``plan(q_start, q_goal)``.

    Attributes:
        status: one of :data:`STATUSES`.
        keypoints: (K, 8) from ``q_start`` to ``q_goal`` (empty on failure).
        path: (M, 8) the dense path that was checked (keypoints interpolated at the check step).
        planner: which planner produced the plan (``diffusion``, ``rrtconnect``, ...).
        in_batch_success_rate: share of the diffusion batch that reached the goal collision-free
            (``nan`` when no diffusion ran).
        rounds: diffusion planning rounds used (0 when none ran).
        times: seconds: ``inference``, ``collision``, ``numeric``, ``smoothing``, ``total``.
        certified: True when ``keypoints`` is certified: clearance >= ``clearance_floor`` (m) at
            every point of every straight segment between them, for the project's collision model
            (see :meth:`nicol_drake.collision.CollisionChecker.certify_paths`). Every success is.
        clearance_floor: the floor of that certificate (m).
    """

    status: str
    keypoints: np.ndarray = field(default_factory=_empty)
    path: np.ndarray = field(default_factory=_empty)
    planner: str = ""
    in_batch_success_rate: float = float("nan")
    rounds: int = 0
    times: dict = field(default_factory=dict)
    certified: bool = False
    clearance_floor: float = 0.0

    def __post_init__(self):
        if self.status not in STATUSES:
            raise InputError(f"status: expected one of {list(STATUSES)}, got {self.status!r}")
        self.keypoints = np.asarray(self.keypoints, float).reshape(-1, 8)
        self.path = np.asarray(self.path, float).reshape(-1, 8)
        for k in ("inference", "collision", "numeric", "smoothing", "total"):
            self.times.setdefault(k, 0.0)

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def length(self) -> float:
        k = self.keypoints
        return float(np.linalg.norm(np.diff(k, axis=0), axis=1).sum()) if len(k) > 1 else 0.0

    def to_dict(self) -> dict:
        rate = self.in_batch_success_rate
        return {"status": self.status, "planner": self.planner, "keypoints": self.keypoints.tolist(),
                "path": self.path.tolist(), "length": self.length,
                "in_batch_success_rate": None if rate != rate else float(rate), "rounds": self.rounds,
                "times": {k: float(v) for k, v in self.times.items()},
                "certified": bool(self.certified), "clearance_floor": float(self.clearance_floor)}
