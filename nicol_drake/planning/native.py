"""A compiled RRTConnect: the planner ``native_rrtconnect``.

The two trees, the nearest-neighbour search (a linear scan: the trees of these queries stay at
a few hundred nodes), extension and connection run in one numba function, and so does the check
of every edge: conservative advancement in the sphere tier (``collision.kernels.advance_one``),
the same proof the checker's two-tier certification starts with. An edge the sphere tier cannot
certify by itself (its bound falls to the floor although Drake's exact distance might not) is
refused inside the compiled loop, so the search needs no call back into Python; what it returns is
certified at the checker's floor by construction, and certified again by the checker (both
tiers) before it is returned, as every plan of the project is.

Where the sphere tier cannot leave an end (its bound at the start or goal is at or below the
floor: about one end in ten of the side grasps, next to their objects), a short departure step is
found first in Python and certified by the checker's two tiers, as
:mod:`~nicol_drake.planning.near_contact` does for ends below the floor; the compiled search then
joins the departures. The path is shortened by a compiled vertex reduction (each new segment
certified by the sphere tier), then by ``corner_rounds`` rounds of the hybrid's certified corner
cuts. A query the compiled search does not solve within its budget is
``no_plan_found`` with the reason (the hybrid's backup, or OMPL's planners, are the way on).

The result's ``times``: ``planning`` and ``numeric`` (the compiled search), ``collision`` (the
checker's checks outside it: ends, straight line, departures, the final certificate),
``smoothing`` and ``total``.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from ..collision.kernels import advance_one, scratch, unpack
from ..collision.spheres import CLEARANCE_CAP
from ..robot import ARM_LOWER, ARM_UPPER, validate_q
from ..validate import integer, number, seed as validate_seed
from .near_contact import departure_directions, exact_clearance
from .numeric import MAX_TIME_BUDGET
from .result import PlanResult, endpoint_reason
from .retreat import retreat_configuration
from .smoothing import corner_cuts

logger = logging.getLogger(__name__)

#: Status codes of the compiled search.
FOUND, BUDGET, FULL = 1, 0, 2

jit = nb.njit(cache=True, nogil=True)


@jit
def _dist2(a, b):
    d = 0.0
    for j in range(8):
        x = a[j] - b[j]
        d += x * x
    return d


@jit
def _nearest(nodes, n, q):
    best, best_d = 0, 1e300
    for i in range(n):
        d = _dist2(nodes[i], q)
        if d < best_d:
            best, best_d = i, d
    return best, best_d


@jit
def _steer(a, b, step, out):
    """``out``: ``b`` when it is within ``step`` of ``a``, else the point ``step`` from ``a``
    towards ``b``; returns whether ``b`` was reached."""
    d = np.sqrt(_dist2(a, b))
    if d <= step:
        out[:] = b
        return True
    s = step / d
    for j in range(8):
        out[j] = a[j] + s * (b[j] - a[j])
    return False


@jit
def _edge(q1, q2, rho, floor, max_steps, M, cap, S, b):
    """The segment ``q1 -> q2`` certified by the sphere tier alone (conservative advancement)."""
    bmax = 0.0
    for k in range(8):
        b[k] = 0.0
    for i in range(8):
        dq = abs(q2[i] - q1[i])
        for k in range(8):
            b[k] += dq * rho[i, k]
    for k in range(8):
        bmax = max(bmax, b[k])
    if bmax <= 0.0:
        return True
    t, status, steps = advance_one(q1, q2, 0.0, floor, b, max_steps, M, cap, S)
    return status == 1


@jit
def _branch(nodes, parent, i, out, n_out):
    """Append the chain ``i, parent(i), ..., root`` of a tree to ``out`` from ``n_out``."""
    while i >= 0:
        out[n_out] = nodes[i]
        n_out += 1
        i = parent[i]
    return n_out


@jit
def rrt_connect(q_start, q_goal, lower, upper, rho, floor, max_steps, F, I, cap, step, max_nodes, max_iters, seed):
    """RRTConnect from ``q_start`` to ``q_goal`` with every edge certified by the sphere tier.
    Returns ``(path (n, 8), status, iterations, nodes)``: status :data:`FOUND`, :data:`BUDGET`
    (``max_iters`` spent) or :data:`FULL` (a tree reached ``max_nodes``)."""
    M = unpack(F, I)
    S = scratch(M)
    np.random.seed(seed)
    b = np.empty(8)
    A = np.empty((max_nodes, 8))
    B = np.empty((max_nodes, 8))
    pa = np.empty(max_nodes, np.int64)
    pb = np.empty(max_nodes, np.int64)
    A[0] = q_start
    B[0] = q_goal
    pa[0] = -1
    pb[0] = -1
    na, nb_ = 1, 1
    a_is_start = True
    q = np.empty(8)
    qn = np.empty(8)
    for it in range(max_iters):
        for j in range(8):
            q[j] = lower[j] + np.random.random() * (upper[j] - lower[j])
        i, _ = _nearest(A, na, q)
        _steer(A[i], q, step, qn)
        if _edge(A[i], qn, rho, floor, max_steps, M, cap, S, b):
            if na >= max_nodes:
                return np.empty((0, 8)), FULL, it + 1, na + nb_
            A[na] = qn
            pa[na] = i
            na += 1
            target = A[na - 1]
            while True:  # connect: extend the other tree towards the new node while it can
                k, _ = _nearest(B, nb_, target)
                reached = _steer(B[k], target, step, qn)
                if not _edge(B[k], qn, rho, floor, max_steps, M, cap, S, b):
                    break
                if nb_ >= max_nodes:
                    return np.empty((0, 8)), FULL, it + 1, na + nb_
                B[nb_] = qn
                pb[nb_] = k
                nb_ += 1
                if reached:
                    out = np.empty((na + nb_, 8))
                    n_a = _branch(A, pa, na - 1, out, 0)  # new node ... A's root
                    n = _branch(B, pb, pb[nb_ - 1], out, n_a)  # (the joint node once) ... B's root
                    path = out[:n]
                    # A's branch runs from the joint node to A's root: reversed when A is the start's
                    if a_is_start:
                        front = path[:n_a][::-1].copy()
                        back = path[n_a:].copy()
                    else:
                        front = path[n_a:][::-1].copy()
                        back = path[:n_a].copy()
                    res = np.empty((front.shape[0] + back.shape[0], 8))
                    res[:front.shape[0]] = front
                    res[front.shape[0]:] = back
                    return res, FOUND, it + 1, na + nb_
        A, B = B, A
        pa, pb = pb, pa
        na, nb_ = nb_, na
        a_is_start = not a_is_start
    return np.empty((0, 8)), BUDGET, max_iters, na + nb_


@jit
def reduce_vertices(path, rho, floor, max_steps, F, I, cap):
    """Greedy vertex reduction of ``path`` (K, 8): from each kept vertex, the farthest later
    vertex whose straight segment the sphere tier certifies (a vertex with none keeps its next).
    Every new segment is certified by the sphere tier; the ends stay."""
    M = unpack(F, I)
    S = scratch(M)
    b = np.empty(8)
    n = path.shape[0]
    keep = np.empty(n, np.int64)
    keep[0] = 0
    m, i = 1, 0
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not _edge(path[i], path[j], rho, floor, max_steps, M, cap, S, b):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return path[keep[:m]].copy()


@dataclass(frozen=True)
class NativeSettings:
    """``native_rrtconnect``'s settings.

    Attributes:
        time_budget: seconds for the compiled search (restarts of ``iterations`` each until spent).
        iterations: iterations of one compiled search (a restart begins new trees).
        step: the longest edge an extension adds (rad, joint space).
        max_nodes: nodes per tree at most.
        seed: the first search's seed (the n-th restart uses ``seed + n``): the same query gives
            the same plan.
        smooth: shorten the path (the compiled vertex reduction and corner cuts) before returning it.
        corner_rounds: rounds of the hybrid's certified corner cuts after the vertex reduction (one:
            0.57x RRTConnect + simplify's length at about its time; four: 0.47x at 1.3x its time).
    """

    time_budget: float = 1.0
    iterations: int = 2000
    step: float = 1.0
    max_nodes: int = 4000
    seed: int = 0
    smooth: bool = True
    corner_rounds: int = 1

    def __post_init__(self):
        number("time_budget", self.time_budget, low=0, low_open=True, high=MAX_TIME_BUDGET, numpy=False, unit="(s)")
        integer("iterations", self.iterations, low=1, high=10_000_000, numpy=False)
        number("step", self.step, low=0, low_open=True, high=10, numpy=False, unit="(rad)")
        integer("max_nodes", self.max_nodes, low=2, high=1_000_000, numpy=False)
        integer("corner_rounds", self.corner_rounds, low=0, high=100, numpy=False)
        validate_seed("seed", self.seed)


#: How far (rad) a departure from an end the sphere tier cannot leave is looked for.
DEPARTURE_STEPS = (0.01, 0.02, 0.04, 0.08, 0.16, 0.32)
DEPARTURE_DIRECTIONS = 24
#: Then the hand's retreat (m) towards the robot (:func:`~nicol_drake.planning.retreat.retreat_configuration`).
RETREAT_DISTANCES = (0.05, 0.1, 0.15)


_warm = False


def _warm_up(checker) -> None:
    """Compile (a new machine: seconds, cached beside this file) or load the search once, when the
    first planner is built, not inside a query's budget."""
    global _warm
    if _warm:
        return
    tier = checker.spheres
    q = np.array(ARM_LOWER + 0.5 * (ARM_UPPER - ARM_LOWER))
    rrt_connect(q, q + 0.01, ARM_LOWER, ARM_UPPER, np.ascontiguousarray(tier.reach_matrix, dtype=float), 0.001, 4,
                *tier.buffers, CLEARANCE_CAP, 0.3, 8, 1, 0)
    _warm = True


class NativeRRTConnect:
    """The compiled RRTConnect (see the module docstring), bound to a checker."""

    name = "native_rrtconnect"

    def __init__(self, checker, settings: NativeSettings | None = None):
        self.checker = checker
        self.settings = settings or NativeSettings()
        _warm_up(checker)

    def _sphere_clear(self, q) -> bool:
        spheres = self.checker.spheres
        bound = spheres.body_clearance(np.asarray(q, float)[None], np.full((1, 8), CLEARANCE_CAP))
        return bool(bound.min() > self.checker.clearance_floor + 1e-9)

    def _departure(self, q, seed: int):
        """``q`` itself when the sphere tier can leave it, else a nearby configuration it can,
        joined to ``q`` by a segment the checker certifies (both tiers); ``None`` when none."""
        if self._sphere_clear(q):
            return q
        directions = departure_directions(self.checker, q, exact_clearance(self.checker, q), DEPARTURE_DIRECTIONS,
                                          seed)
        for step in DEPARTURE_STEPS:
            for d in directions:
                q_out = np.clip(q + step * d, ARM_LOWER, ARM_UPPER)
                if self._sphere_clear(q_out) and self.checker.check_edge(q, q_out):
                    return q_out
        for distance in RETREAT_DISTANCES:  # the hand drawn back towards the robot, as it came in
            q_out, _ = retreat_configuration(self.checker, q, distances=(distance,))
            if q_out is not None and self._sphere_clear(q_out):
                return q_out
        return None

    def plan(self, q_start, q_goal) -> PlanResult:
        checker, settings = self.checker, self.settings
        q_start, q_goal = validate_q(q_start, "q_start"), validate_q(q_goal, "q_goal")
        t0 = time.perf_counter()
        times = {"planning": 0.0, "collision": 0.0, "smoothing": 0.0}

        def result(status, keypoints=None, reason="", **stats) -> PlanResult:
            total = time.perf_counter() - t0
            return PlanResult(status, np.zeros((0, 8)) if keypoints is None else keypoints, planner=self.name,
                              times={**times, "numeric": times["planning"], "total": total}, reason=reason,
                              statistics=stats, certified=status == "success", clearance_floor=checker.clearance_floor)

        t = time.perf_counter()
        if not checker.check_config(q_start):
            return result("start_invalid", reason=endpoint_reason(checker, q_start, "start"))
        if not checker.check_config(q_goal):
            return result("goal_invalid", reason=endpoint_reason(checker, q_goal, "goal"))
        straight = np.vstack([q_start, q_goal])
        if np.array_equal(q_start, q_goal) or checker.check_path(straight):
            times["collision"] += time.perf_counter() - t
            return result("success", straight, straight_line=True)
        a, b = self._departure(q_start, settings.seed), self._departure(q_goal, settings.seed + 1)
        times["collision"] += time.perf_counter() - t
        for end, dep in (("start", a), ("goal", b)):
            if dep is None:
                return result("no_plan_found", reason=f"{self.name}: the sphere tier cannot leave the {end} and no "
                                                      f"certified departure (up to {max(DEPARTURE_STEPS):g} rad, or a "
                                                      f"retreat of the hand) was found; plan it with rrtconnect or "
                                                      f"the hybrid")
        tier = checker.spheres
        rho = np.ascontiguousarray(tier.reach_matrix, dtype=float)
        path, status, iterations, nodes, restarts = None, BUDGET, 0, 0, 0
        t = time.perf_counter()
        while time.perf_counter() - t < settings.time_budget:
            path, status, it, n = rrt_connect(a, b, ARM_LOWER, ARM_UPPER, rho, float(checker.clearance_floor), 400,
                                              *tier.buffers, CLEARANCE_CAP, float(settings.step),
                                              int(settings.max_nodes), int(settings.iterations),
                                              int(settings.seed + restarts) % (2**32))
            iterations, nodes, restarts = iterations + it, max(nodes, n), restarts + 1
            if status == FOUND:
                break
        times["planning"] = time.perf_counter() - t
        stats = {"iterations": iterations, "nodes": nodes, "restarts": restarts, "straight_line": False}
        if status != FOUND:
            return result("no_plan_found", reason=f"{self.name} found no path within its {settings.time_budget:g} s "
                                                  f"budget ({restarts} searches, {iterations:,} iterations)", **stats)
        keypoints = np.vstack([q_start[None]] * (a is not q_start) + [path] + [q_goal[None]] * (b is not q_goal))
        keypoints = keypoints[np.concatenate([[True], np.linalg.norm(np.diff(keypoints, axis=0), axis=1) > 1e-12])]
        t = time.perf_counter()
        if settings.smooth:
            # compiled vertex reduction on the sphere tier (the departures' segments stay as they
            # are: it reduces between them), then the checker's corner cuts
            lo, hi = int(a is not q_start), len(keypoints) - int(b is not q_goal)
            inner = reduce_vertices(np.ascontiguousarray(keypoints[lo:hi]), rho, float(checker.clearance_floor), 400,
                                    *tier.buffers, CLEARANCE_CAP)
            keypoints = np.vstack([keypoints[:lo], inner, keypoints[hi:]])
            if settings.corner_rounds:
                keypoints = corner_cuts(checker, keypoints, rounds=settings.corner_rounds, fractions=(0.5, 0.2),
                                        drake_steps=1, min_gain=0.003, freeze=True)
        times["smoothing"] = time.perf_counter() - t
        t = time.perf_counter()
        certified = checker.check_path(keypoints)  # both tiers: the project's certificate
        times["collision"] += time.perf_counter() - t
        if not certified:  # the sphere tier's proof implies this one: a failure here is a bug
            logger.error("%s: a path certified by the sphere tier failed the checker's certification", self.name)
            return result("path_invalid", reason="the compiled search's path failed the checker's certification",
                          **stats)
        return result("success", keypoints, **stats)


__all__ = ["NativeRRTConnect", "NativeSettings", "rrt_connect", "reduce_vertices"]
