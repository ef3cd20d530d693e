"""Ends closer than the clearance floor: plan them with a local floor on a short segment.

A grasp touches its object, so a query's start or goal may be collision-free yet closer than the
checker's ``clearance_floor`` to an obstacle (a "near-contact" end). No certified motion can leave
such a configuration at the full floor. The rule here:

* An end ``q_e`` whose exact clearance ``c_e`` (Drake's, per moving body, the quantity the
  certification compares with the floor) is in ``(0, clearance_floor)`` gets a **local floor**
  ``f_e = LOCAL_FLOOR_SHARE * c_e``.
* A **departure** (for the goal: an approach) configuration ``q_e'`` is found a short straight
  joint-space step away, along the ascent of ``c_e`` (finite differences of the exact clearance;
  then a few seeded directions in the ascent's half-space), with clearance of at least
  ``DEPARTURE_CLEARANCE`` times the full floor (two full floors where a step finds it, else
  1.25), such that the segment ``q_e -> q_e'`` is certified
  by the same conservative advancement with the local floor ``f_e`` (clearance >= ``f_e`` at every
  point of it).
* The planner plans ``q_s' -> q_g'`` at the full floor; the result is ``q_s, q_s', ..., q_g',
  q_g`` and says which floor held where: :attr:`~nicol_drake.planning.PlanResult.local_floors`
  maps the first (last) segment to ``f_s`` (``f_g``); every other segment keeps the full floor.
  Timing certifies the spline with the same floors (the pieces next to those segments included).

An end that is in collision stays ``start_invalid`` / ``goal_invalid`` with the pair named
(:func:`~nicol_drake.planning.result.endpoint_reason`); an end with no departure is
``no_plan_found`` with the end's clearance in the reason.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..robot import ARM_LOWER, ARM_UPPER, validate_q
from .result import PlanResult

#: The local floor of a near-contact end, as a share of the end's own clearance: the departure
#: segment may come closer than the end itself, but never below this share of its clearance.
LOCAL_FLOOR_SHARE = 0.5
#: The departure configuration's clearance, in full floors (room for the planner to leave it):
#: the first value over every direction and step, then the next.
DEPARTURE_CLEARANCE = (2.0, 1.25)
#: Joint-space lengths (rad) of the departure steps tried, shortest first.
DEPARTURE_STEPS = (0.005, 0.01, 0.02, 0.04, 0.08)
#: Seeded directions tried after the ascent direction, each in the ascent's half-space.
RANDOM_DIRECTIONS = 16
#: Finite-difference step (rad) of the clearance's ascent direction.
GRADIENT_STEP = 1e-4


@dataclass(frozen=True)
class Departure:
    """A near-contact end's way out: ``q_end -> q_out``, certified with ``local_floor``."""

    q_end: np.ndarray
    q_out: np.ndarray
    clearance: float  # the end's exact clearance (m)
    local_floor: float  # m
    out_clearance: float  # q_out's exact clearance (m)


def exact_clearance(checker, q) -> float:
    """The smallest of Drake's exact clearances per moving body at ``q`` (with the scene's point
    balls): the quantity certification compares with the floor (m; <= 0 in collision)."""
    dk, _ = checker.drake_body_clearance(np.asarray(q, float))
    return float(dk.min())


def below_floor(checker, q) -> float | None:
    """``q``'s exact clearance when it is collision-free but closer than the checker's
    ``clearance_floor``; ``None`` when it keeps the floor (proven by the sphere tier's bound where
    it can, else by Drake) or is not collision-free."""
    floor = checker.clearance_floor
    spheres = getattr(checker, "spheres", None)
    if spheres is not None:
        bound = spheres.body_clearance(np.asarray(q, float)[None], np.full((1, 8), 2 * floor + 1e-3))
        if bound.min() > floor + 1e-9:
            return None
    if not checker.check_config(q):
        return None
    c = exact_clearance(checker, q)
    return c if 0.0 < c <= floor + 1e-9 else None


def _ascent(checker, q, c0: float) -> np.ndarray:
    """Unit direction (8,) along which the exact clearance grows (forward differences)."""
    g = np.zeros(8)
    for j in range(8):
        dq = np.zeros(8)
        step = GRADIENT_STEP if q[j] + GRADIENT_STEP <= ARM_UPPER[j] else -GRADIENT_STEP
        dq[j] = step
        g[j] = (exact_clearance(checker, q + dq) - c0) / step
    n = np.linalg.norm(g)
    return g / n if n > 0 else g


def departure_directions(checker, q, clearance: float, n: int, seed: int) -> list[np.ndarray]:
    """Unit joint-space directions to leave ``q`` (exact clearance ``clearance``) along: the
    ascent of the exact clearance first, then ``n`` seeded ones mirrored into its half-space."""
    up = _ascent(checker, q, clearance)
    directions = [up] if np.linalg.norm(up) > 0 else []
    rng = np.random.default_rng(seed)
    for _ in range(n):
        d = rng.normal(size=8)
        if directions:
            d = d - min(0.0, float(d @ up)) * 2 * up  # into the ascent's half-space
        directions.append(d / np.linalg.norm(d))
    return directions


def find_departure(checker, q, clearance: float, *, seed: int = 0) -> Departure | None:
    """A :class:`Departure` from the near-contact end ``q`` (exact clearance ``clearance``), or
    ``None`` when no step of :data:`DEPARTURE_STEPS` along the tried directions gives one."""
    q = validate_q(q, "q")
    floor = checker.clearance_floor
    local = LOCAL_FLOOR_SHARE * clearance
    directions = departure_directions(checker, q, clearance, RANDOM_DIRECTIONS, seed)
    seen = {}  # (direction, step) -> clearance of q_out (None: outside the limits or colliding)
    for required in DEPARTURE_CLEARANCE:
        for k, d in enumerate(directions):
            for step in DEPARTURE_STEPS:
                q_out = q + step * d
                if (k, step) not in seen:
                    ok = np.all(q_out >= ARM_LOWER) and np.all(q_out <= ARM_UPPER) and checker.check_config(q_out)
                    seen[(k, step)] = exact_clearance(checker, q_out) if ok else None
                c_out = seen[(k, step)]
                if c_out is None or c_out < required * floor:
                    continue
                with checker.local_floor(local):
                    certified = checker.certify_path(np.vstack([q, q_out])).certified
                if certified:
                    return Departure(q, q_out, clearance, local, c_out)
    return None


class NearContactPlanner:
    """Any project planner, with near-contact ends planned by the rule of this module.

    Ends that keep the floor (almost every query) go straight to the wrapped planner: the cost
    is one sphere-tier bound per end. Attributes not defined here are the wrapped planner's (read
    and set).
    """

    def __init__(self, planner):
        self._inner = planner

    @property
    def inner(self):
        """The wrapped planner."""
        return self._inner

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def checker(self):
        return self._inner.checker

    def __getattr__(self, item):  # the wrapped planner's settings, statistics, ...
        if item == "_inner":
            raise AttributeError(item)
        return getattr(self._inner, item)

    def __setattr__(self, item, value):  # settings changed on the wrapper reach the planner
        if item == "_inner":
            object.__setattr__(self, item, value)
        else:
            setattr(self._inner, item, value)

    def plan(self, q_start, q_goal) -> PlanResult:
        q_start, q_goal = validate_q(q_start, "q_start"), validate_q(q_goal, "q_goal")
        checker = self.checker
        t0 = time.perf_counter()
        near = {}
        for which, q in (("start", q_start), ("goal", q_goal)):
            c = below_floor(checker, q)
            if c is not None:
                near[which] = c
        if not near:
            return self._inner.plan(q_start, q_goal)
        departures = {}
        for which, q in (("start", q_start), ("goal", q_goal)):
            if which not in near:
                continue
            dep = find_departure(checker, q, near[which], seed=0 if which == "start" else 1)
            if dep is None:
                return self._no_departure(which, q, near[which], time.perf_counter() - t0)
            departures[which] = dep
        t_dep = time.perf_counter() - t0
        a = departures["start"].q_out if "start" in departures else q_start
        b = departures["goal"].q_out if "goal" in departures else q_goal
        inner = self._inner.plan(a, b)
        inner.times["collision"] += t_dep
        inner.times["total"] += t_dep
        if not inner.success:
            ends = " and ".join(f"the {w} ({1e3 * d.clearance:.2f} mm from the nearest obstacle)"
                                for w, d in departures.items())
            inner.reason = (f"{inner.reason}; planned from the departure of near-contact " + ends).lstrip("; ")
            return inner
        kp = inner.keypoints
        parts = ([q_start[None]] if "start" in departures else []) + [kp] + ([q_goal[None]] if "goal" in departures else [])
        keypoints = np.vstack(parts)
        floors = {}
        if "start" in departures:
            floors[0] = departures["start"].local_floor
        if "goal" in departures:
            floors[len(keypoints) - 2] = departures["goal"].local_floor
        return PlanResult("success", keypoints, planner=inner.planner, times=inner.times,
                          statistics={**inner.statistics, "near_contact_ends": len(departures)},
                          certified=inner.certified, clearance_floor=inner.clearance_floor,
                          candidates=inner.candidates, local_floors=floors)

    def _no_departure(self, which, q, clearance, seconds) -> PlanResult:
        checker = self.checker
        reason = (f"the {which} is {1e3 * clearance:.2f} mm from the nearest obstacle, below the "
                  f"{1e3 * checker.clearance_floor:g} mm floor, and no departure step of up to "
                  f"{max(DEPARTURE_STEPS):g} rad reached {min(DEPARTURE_CLEARANCE):g} floors of clearance while "
                  f"keeping {LOCAL_FLOOR_SHARE:g} x its own on the way")
        return PlanResult("no_plan_found", planner=self.name, times={"collision": seconds, "total": seconds},
                          clearance_floor=checker.clearance_floor, reason=reason)


__all__ = ["NearContactPlanner", "Departure", "find_departure", "departure_directions", "below_floor", "exact_clearance",
           "LOCAL_FLOOR_SHARE", "DEPARTURE_CLEARANCE", "DEPARTURE_STEPS"]
