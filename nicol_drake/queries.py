"""Queries in a family scene: a collision-free start and goal side grasp, and whether the straight
line between them is blocked (not certified free). Needs the checker and the IK, so it sits above
both; the families themselves (:mod:`nicol_drake.scene.families`) know neither."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .robot.ik import SideGraspSampler
from .scene.families import FAMILY_BLOCKED_FRACTION, FamilyScene
from .validate import integer, number


@dataclass
class Query:
    """A start and a goal (8,) and whether the straight line between them is blocked."""

    q_start: np.ndarray
    q_goal: np.ndarray
    blocked: bool
    goal_redraws: int = 0


def straight_line_blocked(checker, q_a, q_b) -> bool:
    """Whether the straight segment is not certified free (the certified test)."""
    return not checker.check_path(np.array([q_a, q_b]))


class QuerySampler:
    """Start and goal side grasps in a family scene (IK: :class:`~nicol_drake.robot.ik.SideGraspSampler`).

    ``set_scene(family_scene)`` puts the scene into ``checker`` and the family's grasp regions
    into the IK; ``sample(rng, n)`` draws queries: see the module docstring.
    """

    def __init__(self, checker, ik_config=None, *, max_goal_redraws: int = 50):
        integer("max_goal_redraws", max_goal_redraws, low=0, numpy=False, error=InputError)
        self.checker = checker
        self.grasps = SideGraspSampler(checker, ik_config)
        self.max_goal_redraws = max_goal_redraws
        self.family_scene: FamilyScene | None = None
        self._sampler = None

    def set_scene(self, family_scene: FamilyScene) -> None:
        if not isinstance(family_scene, FamilyScene):
            raise InputError(f"family_scene: expected a FamilyScene, got {type(family_scene).__name__}")
        self.checker.set_scene(family_scene.scene)
        self.family_scene = family_scene
        self._sampler = self.grasps.with_targets(family_scene.targets())

    def sample(self, rng, n: int = 1, *, blocked_fraction: float | None = None) -> list[Query]:
        """``n`` queries; at least ``blocked_fraction`` of them blocked (as far as
        ``max_goal_redraws`` goal redraws per query find one)."""
        if self.family_scene is None:
            raise InputError("family_scene: call set_scene before sample")
        share = FAMILY_BLOCKED_FRACTION[self.family_scene.family] if blocked_fraction is None else blocked_fraction
        number("blocked_fraction", share, low=0, high=1, numpy=False, error=InputError)
        rng = np.random.default_rng(rng)
        out = []
        for _ in range(n):
            want_blocked = bool(rng.random() < share)
            start = self._sampler.sample(rng, 1)[0].q
            goal = self._sampler.sample(rng, 1)[0].q
            blocked = straight_line_blocked(self.checker, start, goal)
            redraws = 0
            while want_blocked and not blocked and redraws < self.max_goal_redraws:
                goal = self._sampler.sample(rng, 1)[0].q
                blocked = straight_line_blocked(self.checker, start, goal)
                redraws += 1
            out.append(Query(start, goal, blocked, redraws))
        return out




__all__ = ["Query", "QuerySampler", "straight_line_blocked"]
