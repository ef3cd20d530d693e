"""Certified motions: conservative advancement along paths and trajectories.

A certified path keeps at least the checker's ``clearance_floor`` from every obstacle and between
every checked pair of the robot's bodies at every point of every segment, for the project's
collision model (the primitives of ``nicol.urdf`` and the scene's cuboids, plus ``padding``).
:class:`CertifyMixin` holds the algorithm; :class:`~nicol_drake.collision.CollisionChecker` is
built from it.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError, InputError
from ..robot.model import validate_configs, validate_q, within_limits
from ..validate import integer, number
from .paths import interpolate_stacked
from .spheres import CLEARANCE_CAP, SphereModel

#: Outcomes of a path's certification.
CERT_STATUSES = ("certified", "collision", "near_contact", "joint_limits", "undecided")
#: Coarse screening step (rad) of candidate paths before certification: a sample that the sphere
#: tier proves colliding ends a path's certification at once.
SCREEN_STEP = 0.05


@dataclass
class PathCertificate:
    """What :meth:`CollisionChecker.certify_path` proved about one path.

    Attributes:
        status: one of :data:`CERT_STATUSES`: ``certified`` (clearance >= ``floor`` everywhere on
            every segment), ``collision`` (a configuration on the path collides, by Drake or by
            an inner sphere), ``near_contact`` (Drake's exact clearance fell below ``floor`` at
            ``q_fail`` without a collision), ``joint_limits`` (a vertex outside the limits),
            ``undecided`` (the step budget ran out; not certified).
        floor: the clearance floor (m) of the proof.
        q_fail: where the proof stopped (``None`` when certified).
        sphere_steps / drake_steps: clearance evaluations of each tier.
    """

    status: str
    floor: float
    q_fail: np.ndarray | None = None
    sphere_steps: int = 0
    drake_steps: int = 0

    @property
    def certified(self) -> bool:
        return self.status == "certified"


class CertifyMixin:
    """The certified checks of :class:`~nicol_drake.collision.CollisionChecker`."""

    @property
    def reach_matrix(self) -> np.ndarray:
        """(8, 8) the bound ``rho[i, k]`` (m) of the certified checks
        (:attr:`nicol_drake.collision.spheres.SphereModel.reach_matrix`)."""

        return self.spheres.reach_matrix if self.spheres is not None else SphereModel.load().reach_matrix


    def _exact_step(self, q, bound, floor: float | None = None) -> tuple[str, float]:
        """One step of the advancement on Drake's exact distances at ``q`` with the per-body bound
        ``bound`` (8,): ``("", dt)`` with ``dt = min_k (d_k - floor) / b_k``, or
        ``("near_contact" | "collision", 0)`` when the clearance is at most the floor (default
        :attr:`clearance_floor`)."""
        floor = self.clearance_floor if floor is None else floor
        dk, free = self.drake_body_clearance(q)
        if dk.min() <= floor:
            return ("near_contact" if free else "collision"), 0.0
        moving = bound > 0
        return "", float(np.min((dk[moving] - floor) / bound[moving]))


    # --- certified paths -----------------------------------------------------------------
    #: Work allowed per segment (or spline piece) before its certification gives up as
    #: ``undecided`` (not certified): conservative advancement crawls where a motion slides along
    #: an obstacle just above the floor, and such a motion is rejected rather than proven slowly.
    SPHERE_STEPS = 2000
    DRAKE_STEPS = 64  # Drake's steps where the sphere tier is stuck (with tier="drake": SPHERE_STEPS)
    #: :meth:`check_edge` screens an edge (:meth:`_screen`) before advancing along it; the answer
    #: is the same either way (``experiments/bench_data.py --screen`` compares rates and plans).
    SCREEN_EDGES = True

    def _screen(self, paths) -> np.ndarray:
        """Per path (K, 8), sampled every :data:`SCREEN_STEP`: 0 where the sphere tier proves a
        sample colliding, 1 all proven free, -1 else (one batched call)."""
        samples, offsets = interpolate_stacked(paths, SCREEN_STEP)
        return self.spheres.classify_paths(samples, offsets)

    def certify_paths(self, paths, *, screen: bool = True, drake_steps: int | None = None) -> list[PathCertificate]:
        """Certify each path (K, 8) of ``paths``: see the module docstring.

        With ``screen`` (default), each path is first sampled every :data:`SCREEN_STEP` rad and
        a sample the sphere tier proves colliding ends it at once (a fast exit for batches of
        mostly colliding candidates; a sample it cannot decide is left to the certification).
        Then all segments advance together in the sphere tier; where a segment's bound reaches
        the floor, Drake's exact clearance takes over for that step, and the segment goes back
        to the sphere tier after it. :attr:`SPHERE_STEPS` and :attr:`DRAKE_STEPS` cap the work per
        segment; a segment that needs more is ``undecided`` (not certified). ``drake_steps`` lowers
        Drake's cap for this call (a cheaper call for optional work such as smoothing: a segment
        that grazes an obstacle for longer comes back ``undecided``); a certificate is the same
        proof whatever the cap.
        """
        integer("drake_steps", drake_steps, low=1, none_ok=True, numpy=False)
        return self._certify(paths, screen=screen, drake_budget=drake_steps)

    def _certify(self, paths, *, screen: bool = True, stop_first: bool = False,
                 drake_budget: int | None = None) -> list[PathCertificate]:
        """:meth:`certify_paths`, with two ways to stop sooner for :meth:`first_certified`:
        ``stop_first`` stops as soon as the first certified path in the given order is known
        (every path before it failed; the paths after it are left ``undecided``), and
        ``drake_budget`` caps Drake's steps per segment below :attr:`DRAKE_STEPS`."""
        floor = self.clearance_floor
        paths = [validate_configs(p, f"paths[{i}]") for i, p in enumerate(paths)]
        certs = [PathCertificate("certified", floor) for _ in paths]
        # vertices: limits and (exact) collisions
        for i, p in enumerate(paths):
            if len(p) == 0:
                raise InputError(f"paths[{i}]: expected at least one configuration, got 0")
            bad = np.flatnonzero(~within_limits(p))
            if bad.size:
                certs[i] = PathCertificate("joint_limits", floor, p[bad[0]].copy())
        live = [i for i, c in enumerate(certs) if c.certified]
        if live:
            verts = np.vstack([paths[i] for i in live])
            owner = np.concatenate([np.full(len(paths[i]), i) for i in live])
            ok = self.check_configs(verts)
            for r in np.flatnonzero(~ok):
                i = int(owner[r])
                if certs[i].certified:
                    certs[i] = PathCertificate("collision", floor, verts[r].copy())
        live = [i for i, c in enumerate(certs) if c.certified]
        if screen and self.spheres is not None and live:
            for i, v in zip(live, self._screen([paths[i] for i in live])):
                if v == 0:
                    certs[i] = PathCertificate("collision", floor, None)
        live = [i for i, c in enumerate(certs) if c.certified]
        # segments of the live paths
        seg_owner, A, B = [], [], []
        for i in live:
            p = paths[i]
            for k in range(len(p) - 1):
                if np.any(p[k + 1] != p[k]):
                    seg_owner.append(i)
                    A.append(p[k])
                    B.append(p[k + 1])
        if not A:
            return certs
        seg_owner = np.array(seg_owner)
        A, B = np.array(A), np.array(B)
        bounds = np.abs(B - A) @ self.reach_matrix  # (n, 8) per moving body
        t = np.zeros(len(A))
        active = np.ones(len(A), bool)
        drake_steps = np.zeros(len(A), int)
        sphere_steps = np.zeros(len(A), int)
        if drake_budget is None:
            drake_budget = self.DRAKE_STEPS if self.spheres is not None else self.SPHERE_STEPS
        with_drake = np.full(len(A), self.spheres is None)
        while active.any():
            if stop_first and self._first_known(certs, seg_owner, active):
                break
            idx = np.flatnonzero(active & ~with_drake)
            if self.spheres is not None and idx.size:
                t_new, status, steps = self.spheres.advance(A[idx], B[idx], t[idx], floor,
                                                            max_steps=self.SPHERE_STEPS, bounds=bounds[idx])
                t[idx] = t_new
                sphere_steps[idx] += steps
                for i, n in zip(seg_owner[idx], steps):
                    certs[i].sphere_steps += int(n)
                done = status == 1
                active[idx[done]] = False
                for j in idx[~done & (sphere_steps[idx] >= self.SPHERE_STEPS)]:
                    i = int(seg_owner[j])
                    if certs[i].certified:
                        certs[i] = PathCertificate("undecided", floor, A[j] + t[j] * (B[j] - A[j]),
                                                   certs[i].sphere_steps, certs[i].drake_steps)
                with_drake[idx[~done]] = True
            for j in np.flatnonzero(active & with_drake):  # stuck in the sphere tier (or no sphere tier): Drake's exact step
                i = int(seg_owner[j])
                if not certs[i].certified:
                    active[j] = False
                    continue
                q = A[j] + t[j] * (B[j] - A[j])
                if drake_steps[j] >= drake_budget:  # it needs one more than it may take
                    failure, dt = "undecided", 0.0
                else:
                    failure, dt = self._exact_step(q, bounds[j])
                    certs[i].drake_steps += 1
                    drake_steps[j] += 1
                if failure:
                    certs[i] = PathCertificate(failure, floor, q, certs[i].sphere_steps, certs[i].drake_steps)
                    active[seg_owner == i] = False
                    continue
                t[j] += dt
                with_drake[j] = self.spheres is None  # back to the sphere tier after each step
                if t[j] >= 1.0:
                    active[j] = False
            # a path that failed stops all of its segments
            failed = np.array([not certs[i].certified for i in seg_owner])
            active &= ~failed
        if stop_first and active.any():  # the paths cut short are not certified
            for i in set(seg_owner[active].tolist()):
                if certs[i].certified:
                    certs[i] = PathCertificate("undecided", floor, None, certs[i].sphere_steps, certs[i].drake_steps)
        return certs

    @staticmethod
    def _first_known(certs, seg_owner, active) -> bool:
        """Whether the first path (in order) that is not failed has no segment left to advance,
        i.e. it is certified and every path before it failed."""
        for i, c in enumerate(certs):
            if c.certified:
                return not active[seg_owner == i].any()
        return False

    #: Drake's steps per segment in :meth:`first_certified`'s first pass (grazing candidates wait).
    FIRST_PASS_DRAKE_STEPS = 8

    def first_certified(self, paths, *, chunk: int = 4) -> int:
        """Index of a path of ``paths`` that :meth:`certify_paths` certifies, the first in the given
        order that is certified cheaply, or -1 when none is certified. Callers order the paths by
        preference (shortest first, farthest shortcut first).

        The paths are screened (the sphere tier's proven collisions every :data:`SCREEN_STEP` rad,
        in batched calls: the first ``chunk`` paths, then the rest) and the rest certified
        ``chunk`` at a time in order, each chunk stopping as soon as its first certified path is
        known. In this first pass a segment gets
        :attr:`FIRST_PASS_DRAKE_STEPS` of Drake's exact steps (where the sphere tier's bound is
        too loose, i.e. the path grazes an obstacle); paths that ran out of them are certified
        again, in order, with the full :attr:`DRAKE_STEPS`, when no path passed the first pass.
        A returned index is certified exactly as :meth:`certify_paths` certifies."""
        integer("chunk", chunk, low=1, numpy=False)
        paths = [validate_configs(p, f"paths[{i}]") for i, p in enumerate(paths)]
        if not paths:
            return -1
        order = np.arange(len(paths))
        if self.spheres is None:  # Drake alone: no screen, one pass with the full budget
            return self._first_in_order(paths, order, None, chunk)[0]
        hit, deferred = self._first_in_order(paths, order, min(self.FIRST_PASS_DRAKE_STEPS, self.DRAKE_STEPS), chunk,
                                             screen=True)
        if hit < 0 and deferred:
            hit = self._first_in_order(paths, np.array(deferred, int), None, chunk)[0]
        return hit

    def _first_in_order(self, paths, todo, budget, chunk: int, screen: bool = False) -> tuple[int, list[int]]:
        """One pass of :meth:`first_certified` over ``todo`` (indices into ``paths``) with
        ``budget`` Drake steps a segment (None: :attr:`DRAKE_STEPS`): the first certified index or
        -1, and the indices that ran out of the budget.
        With ``screen``, the first chunk is screened (:meth:`_screen`) alone before it is
        certified, and the rest in one call only when the first chunk has no certified path: where
        an early path wins, the paths after it cost nothing, and where most paths collide (vertex
        reduction, far to near), two screening calls serve them all."""
        deferred = []
        for block in ([todo[:chunk], todo[chunk:]] if screen else [todo]):
            if screen and len(block):
                block = block[self._screen([paths[i] for i in block]) != 0]
            for k in range(0, len(block), chunk):
                part = block[k:k + chunk]
                for i, c in zip(part, self._certify([paths[i] for i in part], screen=False, stop_first=True,
                                                    drake_budget=budget)):
                    if c.certified:
                        return int(i), deferred
                    if budget is not None and c.status == "undecided" and c.drake_steps >= budget:
                        deferred.append(int(i))
        return -1, deferred

    def _piece_floors(self, floors, n: int) -> np.ndarray:
        """(n,) floors: :attr:`clearance_floor` each, or ``floors`` checked (in (0, clearance_floor])."""
        if floors is None:
            return np.full(n, self.clearance_floor)
        arr = np.asarray(floors, dtype=float).reshape(-1)
        if arr.shape != (n,):
            raise InputError(f"floors: expected {n} values (one per piece or segment), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or np.any(arr > self.clearance_floor):
            raise InputError(f"floors: expected values in (0, {self.clearance_floor:g}] m, got min {arr.min()!r} "
                             f"and max {arr.max()!r}")
        return arr

    def certify_trajectory(self, trajectory, floors=None) -> PathCertificate:
        """Certify a piecewise-cubic Drake trajectory ``q(s)`` (e.g. the spline that
        :func:`nicol_drake.timing.time_parameterize` times): inside the joint limits (each cubic's
        extremes) and clearance >= ``clearance_floor`` for every ``s``; with ``floors`` (one per
        piece, each in ``(0, clearance_floor]``), clearance >= ``floors[k]`` on piece ``k``
        instead (the local floors of near-contact ends, :mod:`nicol_drake.planning.near_contact`;
        the certificate's ``floor`` is then the lowest of them).

        On each piece ``[s_a, s_b]``, ``|dq_i/ds|`` is a quadratic whose largest value ``M_i`` is
        found exactly, so no point of body ``k`` moves faster than ``b_k = sum_i M_i rho[i, k]``
        per unit ``s``; advancement then steps ``s += min_k (d_k - floor) / b_k`` as for segments. A timed trajectory
        ``q(s(t))`` visits exactly these configurations, so this certifies it too."""

        breaks = np.asarray(trajectory.get_segment_times(), float)
        for k in range(len(breaks) - 1):
            if trajectory.getSegmentPolynomialDegree(k) > 3:
                raise InputError("trajectory: expected pieces of degree <= 3")
        piece_floor = self._piece_floors(floors, len(breaks) - 1)
        floor = float(piece_floor.min())
        a, b = breaks[:-1], breaks[1:]
        h = b - a
        d1 = trajectory.MakeDerivative(1)
        f0 = d1.vector_values(a).T
        fm = d1.vector_values((a + b) / 2).T
        f1 = d1.vector_values(b).T
        gamma = 2 * (f1 - 2 * fm + f0)
        beta = f1 - f0 - gamma
        # largest |dq/du| (u in [0, 1]) per piece and joint: the ends or the parabola's vertex
        speed = np.maximum(np.abs(f0), np.abs(f1))
        with np.errstate(divide="ignore", invalid="ignore"):
            u_star = np.where(np.abs(gamma) > 1e-15, -beta / (2 * gamma), -1.0)
        inside = (u_star > 0) & (u_star < 1)
        speed = np.where(inside, np.maximum(speed, np.abs(f0 + beta * u_star + gamma * u_star ** 2)), speed)
        speed = speed * (1 + 1e-9) + 1e-12
        # joint limits: the cubic's values at the ends and where dq/ds = 0
        cands = [a[:, None] + 0 * f0, b[:, None] + 0 * f0]
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = beta ** 2 - 4 * gamma * f0
            for sign in (1.0, -1.0):
                u = np.where(np.abs(gamma) > 1e-15, (-beta + sign * np.sqrt(np.maximum(disc, 0))) / (2 * gamma),
                             np.where(np.abs(beta) > 1e-15, -f0 / beta, -1.0))
                u = np.where((disc >= 0) & (u > 0) & (u < 1), u, 0.0)
                cands.append(a[:, None] + u * h[:, None])
        for s_vals in cands:  # (pieces, 8): the parameter to look at, per joint
            q = trajectory.vector_values(np.unique(s_vals.ravel())).T
            bad = np.flatnonzero(~within_limits(q))
            if bad.size:
                return PathCertificate("joint_limits", floor, q[bad[0]].copy())
        # per unit u of each piece and moving body (ds = h du, |dq/du| = h |dq/ds|)
        bounds = (speed @ self.reach_matrix) * h[:, None]
        t = np.zeros(len(a))
        active = bounds.max(axis=1) > 0
        cert = PathCertificate("certified", floor)
        start = trajectory.vector_values(a[:1]).T
        if not self.check_configs(start)[0]:
            return PathCertificate("collision", floor, start[0])
        with_drake = np.full(len(a), self.spheres is None)
        drake_budget = self.DRAKE_STEPS if self.spheres is not None else self.SPHERE_STEPS
        piece_steps = np.zeros(len(a), int)
        piece_sphere = np.zeros(len(a), int)
        for _ in range(100000):
            idx = np.flatnonzero(active & ~with_drake)
            if idx.size:
                Q = trajectory.vector_values(a[idx] + t[idx] * h[idx]).T
                fl = piece_floor[idx][:, None]
                caps = fl + bounds[idx] * (1.0 - t[idx])[:, None] * (1 + 1e-9) + 1e-9
                dk = self.spheres.body_clearance(Q, np.minimum(caps, CLEARANCE_CAP))
                cert.sphere_steps += int(idx.size)
                ok = dk.min(axis=1) > fl[:, 0] + 1e-9
                with np.errstate(divide="ignore", invalid="ignore"):
                    steps = np.where(bounds[idx] > 0, (dk - fl) / bounds[idx], np.inf).min(axis=1)
                t[idx[ok]] += steps[ok]
                with_drake[idx[~ok]] = True
                piece_sphere[idx] += 1
                slow = idx[piece_sphere[idx] >= self.SPHERE_STEPS]
                if slow.size:
                    q = trajectory.value(a[slow[0]] + t[slow[0]] * h[slow[0]]).ravel()
                    return PathCertificate("undecided", floor, q, cert.sphere_steps, cert.drake_steps)
            for j in np.flatnonzero(active & with_drake):
                q = trajectory.value(a[j] + t[j] * h[j]).ravel()
                failure, dt = self._exact_step(q, bounds[j], float(piece_floor[j]))
                cert.drake_steps += 1
                piece_steps[j] += 1
                if not failure and piece_steps[j] >= drake_budget:
                    failure = "undecided"
                if failure:
                    return PathCertificate(failure, floor, q, cert.sphere_steps, cert.drake_steps)
                t[j] += dt
                with_drake[j] = self.spheres is None
            active &= t < 1.0
            if not active.any():
                return cert
        return PathCertificate("undecided", floor, None, cert.sphere_steps, cert.drake_steps)  # pragma: no cover

    def certify_path(self, path, **kw) -> PathCertificate:
        """The :class:`PathCertificate` of one path (K, 8)."""
        return self.certify_paths([path], **kw)[0]

    def check_path(self, path) -> bool:
        """True when ``path`` (K, 8) is certified (see :meth:`certify_paths`)."""
        return bool(self.check_paths([path])[0])

    def check_paths(self, paths) -> np.ndarray:
        """bool (P,): each path certified."""
        return np.array([c.certified for c in self.certify_paths(paths)], bool)

    def check_edge(self, q1, q2) -> bool:
        """True when the straight segment ``q1 -> q2`` is certified (see :meth:`certify_paths`)."""
        q1, q2 = validate_q(q1, "q1"), validate_q(q2, "q2")
        if self.spheres is not None and within_limits(np.vstack([q1, q2])).all():
            # fast path: advancement from t = 0 to 1 in the sphere tier alone proves the whole
            # segment, its ends included (clearance >= floor at t = 0, then on every step)
            if np.array_equal(q1, q2):
                return self.check_config(q1)
            # screen first: most edges a sampling planner tries collide, and a sample every
            # SCREEN_STEP that the sphere tier proves colliding rejects the edge at a fraction of
            # advancement's cost (the certification below would reject it on the same sample)
            self.num_checks += 1
            if self.SCREEN_EDGES and self._screen([np.vstack([q1, q2])])[0] == 0:
                return False
            _, status, _ = self.spheres.advance(q1[None], q2[None], np.zeros(1), self.clearance_floor)
            if status[0] == 1:
                return True
            return self.certify_paths([np.vstack([q1, q2])], screen=not self.SCREEN_EDGES)[0].certified
        return self.certify_paths([np.vstack([q1, q2])])[0].certified

    def check_edges(self, Q1, Q2) -> np.ndarray:
        """bool (N,): edges ``Q1[i] -> Q2[i]`` certified."""
        Q1, Q2 = validate_configs(Q1, "Q1"), validate_configs(Q2, "Q2")
        if Q1.shape != Q2.shape:
            raise InputError(f"Q2: shape {Q2.shape} differs from Q1's {Q1.shape}")
        return self.check_paths([np.vstack([a, b]) for a, b in zip(Q1, Q2)])


    @contextmanager
    def raised_floor(self, floor: float):
        """Within the block every certificate of this checker (and of the planners on it) keeps
        a clearance >= ``floor`` (m) instead of :attr:`clearance_floor`; restored on leaving,
        also after an exception. ``floor`` must be finite and at least the checker's own floor,
        so what is certified inside is certified outside too."""
        expected = f"a finite number >= the checker's clearance_floor ({self.clearance_floor})"
        new = number("floor", floor, numpy=False, what=expected)
        if new < self.clearance_floor:
            raise ConfigError(f"floor: expected {expected}, got {floor!r}")
        with self._floor(new):
            yield self

    @contextmanager
    def local_floor(self, floor: float):
        """Within the block certificates keep a clearance >= ``floor`` (m), in ``(0,
        clearance_floor]``: the local floor of a near-contact end's departure or approach
        segment (:mod:`nicol_drake.planning.near_contact`). A certificate made inside says its
        floor (``PathCertificate.floor``); it does not prove the checker's own floor. Restored on
        leaving, also after an exception."""
        expected = f"a number in (0, the checker's clearance_floor ({self.clearance_floor})]"
        new = number("floor", floor, low=0, low_open=True, numpy=False, what=expected)
        if new > self.clearance_floor:
            raise ConfigError(f"floor: expected {expected}, got {floor!r}")
        with self._floor(new):
            yield self

    @contextmanager
    def _floor(self, new: float):
        own, settings = self.clearance_floor, self.settings
        self.clearance_floor, self.settings = new, replace(settings, clearance_floor=new)
        try:
            yield self
        finally:
            self.clearance_floor, self.settings = own, settings
