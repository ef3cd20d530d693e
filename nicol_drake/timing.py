"""Time parameterisation of keypoint paths with TOPPRA, into a Drake trajectory.

A planner's keypoints (K, 8) are joined by straight segments, and those segments are what the
planner checked. A cubic spline through the keypoints alone strays about 0.08 rad from them, so
:func:`time_parameterize` first inserts knots every ``knot_step`` rad along each segment: the
C2 cubic spline through the dense knots (Drake's
``PiecewisePolynomial.CubicWithContinuousSecondDerivatives``, parameterised by joint-space chord
length ``s``, end tangents along the first and last segments) stays on the straight parts and
only rounds the corners a little. The spline is sampled along ``s`` so that consecutive samples
are at most ``deviation_step`` rad apart; each sample's distance to the polyline gives the maximum
deviation. The spline itself -- every ``s``, not samples -- is certified with the
:class:`~nicol_drake.collision.CollisionChecker` (joint limits and a clearance of at least its
``clearance_floor``: :meth:`~nicol_drake.collision.CollisionChecker.certify_trajectory`). While a
certification fails, or the deviation is above
``max_deviation``, the knot step is halved (up to ``max_tries`` geometric paths); when the
keypoint polyline itself is not certified, no knot step can help and the result is
``"collision"`` at once. (The spline rounds the corners a little, so a plan that is certified
with no room to spare can fail here: plan with a little padding, see
:class:`~nicol_drake.collision.CollisionChecker`, and time it without.)

The accepted path is time-parameterised by the ``toppra`` package (``TOPPRA`` with joint
velocity and acceleration constraints, constant path acceleration between its grid points, at
rest at both ends). The result is exact in Drake: the time scaling ``s(t)`` is piecewise
quadratic and stored as a cubic Hermite ``PiecewisePolynomial`` through toppra's grid, and the
trajectory is a ``PathParameterizedTrajectory(path, s(t))`` whose derivatives follow by the
chain rule. The timed trajectory visits exactly the certified path ``q(s)``, so it is certified
too.

Expected failures come back as a :class:`TimedPlan` status (:data:`TIMING_STATUSES`): toppra
found no parameterisation (it returns ``None``) or raised, or the path still collides after the
last try. Misuse (wrong shape, NaN, non-positive limits) raises
:class:`~nicol_drake.errors.InputError`.

Example::

    timed = time_parameterize(result.path, checker=checker)
    if timed.success:
        q, v, a = timed.sample(np.linspace(0, timed.duration, 100))
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .collision import interpolate_path
from .errors import ConfigError, InputError
from .robot import ACCELERATION_LIMITS, NUM_JOINTS, VELOCITY_LIMITS, validate_configs
from .validate import integer, number

logger = logging.getLogger(__name__)

#: ``"success"``; ``"toppra_failed"``: toppra returned ``None`` or raised; ``"collision"``: the
#: smoothed path left the joint limits or collided at every knot step tried.
TIMING_STATUSES = ("success", "toppra_failed", "collision")

#: Keypoints closer than this (rad) are merged before timing.
DUPLICATE_TOLERANCE = 1e-9


def _limits(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape == ():
        arr = np.full(NUM_JOINTS, float(arr))
    if arr.shape != (NUM_JOINTS,):
        raise InputError(f"{name}: expected {NUM_JOINTS} values, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InputError(f"{name}: expected finite values > 0, got {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class TimingSettings:
    """How :func:`time_parameterize` times a path.

    Limits:
        velocity_limits: (8,) rad/s, symmetric (default :data:`nicol_drake.robot.VELOCITY_LIMITS`).
        acceleration_limits: (8,) rad/s^2, symmetric (default
            :data:`nicol_drake.robot.ACCELERATION_LIMITS`).

    Geometry:
        knot_step: spacing (rad) of the knots inserted along each straight segment on the first
            try; halved on each further try.
        max_deviation: target (rad) for the largest distance between the smoothed path and the
            keypoint polyline; ``None`` for no target. A collision-free path that misses the
            target after the last try is still returned (with a warning), since the dense
            check, not the deviation, is what guarantees it is free.
        deviation_step: largest joint-space distance (rad) between consecutive samples of the
            spline where its deviation from the polyline is measured (a checker of configurations
            only, without ``certify_trajectory``, checks these samples: sampled, not certified).
        max_tries: geometric paths tried (knot steps ``knot_step / 2**i``).

    toppra:
        grid_subdivisions: toppra grid points per knot interval. The joint accelerations are
            quadratic in ``s`` between grid points and toppra bounds them at the grid points
            only; the overshoot between them falls as ``1 / grid_subdivisions**2`` (about 27 %
            with 2, 5 % with 4, 0.8 % with 8, whatever the knot step).
        max_gridpoints: upper bound on toppra's grid (fewer subdivisions on long, dense paths).

    After toppra the trajectory is sampled at quarters of every grid interval and, where a
    sample exceeds a limit, slowed down uniformly in time (by ``sqrt`` of the acceleration
    overshoot or the velocity overshoot, whichever is larger), so the sampled limits hold.
    """

    velocity_limits: np.ndarray = field(default_factory=lambda: VELOCITY_LIMITS.copy())
    acceleration_limits: np.ndarray = field(default_factory=lambda: ACCELERATION_LIMITS.copy())
    knot_step: float = 0.05
    max_deviation: float | None = 0.02
    deviation_step: float = 0.01
    max_tries: int = 4
    grid_subdivisions: int = 8
    max_gridpoints: int = 4000

    def __post_init__(self):
        try:
            for name in ("velocity_limits", "acceleration_limits"):
                arr = _limits(getattr(self, name), name)
                arr.setflags(write=False)
                object.__setattr__(self, name, arr)
        except InputError as exc:
            raise ConfigError(str(exc)) from exc
        for name in ("knot_step", "deviation_step"):
            object.__setattr__(self, name, number(name, getattr(self, name), low=0, low_open=True))
        if self.max_deviation is not None:
            if not (isinstance(self.max_deviation, (int, float, np.floating)) and self.max_deviation > 0):
                raise ConfigError(f"max_deviation: expected a number > 0 or None, got {self.max_deviation!r}")
            object.__setattr__(self, "max_deviation", float(self.max_deviation))
        for name in ("max_tries", "grid_subdivisions", "max_gridpoints"):
            object.__setattr__(self, name, integer(name, getattr(self, name), low=1))


@dataclass(eq=False)
class TimedPlan:
    """The outcome of :func:`time_parameterize`.

    Attributes:
        status: one of :data:`TIMING_STATUSES`.
        keypoints: (K, 8) the input path (consecutive duplicates merged).
        trajectory: on success a Drake ``Trajectory`` of the 8 joint positions over
            ``[0, duration]`` (a ``PathParameterizedTrajectory``; ``EvalDerivative(t, 1)`` and
            ``(t, 2)`` are the velocities and accelerations); ``None`` otherwise.
        duration: seconds (0 for a single configuration, ``nan`` on failure).
        max_deviation: largest distance (rad) of the smoothed path from the keypoint polyline,
            over the dense samples (``nan`` when toppra was not reached).
        collision_free: whether the smoothed path ``q(s)`` is certified (clearance >= the
            checker's ``clearance_floor`` for every ``s``, inside the joint limits:
            :meth:`~nicol_drake.collision.CollisionChecker.certify_trajectory`); ``None`` without
            a checker. The timed trajectory visits exactly that path.
        certified: ``collision_free is True``; clearance_floor: the floor of that proof (m; the
            lowest of the local floors when the path has some).
        piece_floors: (pieces,) the floor each piece of the spline was certified with, when the
            path had local floors (near-contact ends); ``None`` when all keep the checker's.
        knot_step: knot spacing (rad) of the accepted path (or the last one tried).
        num_tries: geometric paths built.
        num_knots: knots of the accepted path.
        time_stretch: uniform slow-down applied after toppra so the sampled limits hold (1 when
            none was needed; ``nan`` when toppra was not reached or failed).
        toppra_time: seconds in toppra.
        compute_time: seconds for the whole call (checks included).
        message: why it failed, empty on success.
    """

    status: str
    keypoints: np.ndarray
    trajectory: object | None = None
    duration: float = float("nan")
    max_deviation: float = float("nan")
    collision_free: bool | None = None
    knot_step: float = float("nan")
    num_tries: int = 0
    num_knots: int = 0
    time_stretch: float = float("nan")
    toppra_time: float = 0.0
    compute_time: float = 0.0
    message: str = ""
    certified: bool = False
    clearance_floor: float = 0.0
    piece_floors: np.ndarray | None = None

    def __post_init__(self):
        if self.status not in TIMING_STATUSES:
            raise InputError(f"status: expected one of {list(TIMING_STATUSES)}, got {self.status!r}")

    @property
    def success(self) -> bool:
        return self.status == "success"

    def _require(self):
        if self.trajectory is None:
            raise InputError(f"timed plan: no trajectory (status {self.status!r})")
        return self.trajectory

    def position(self, t: float) -> np.ndarray:
        """q (8,) at time ``t`` (clamped to ``[0, duration]``)."""
        traj = self._require()
        return np.asarray(traj.value(_clamp(t, traj))).reshape(-1)

    def velocity(self, t: float) -> np.ndarray:
        """v (8,) at time ``t``; zero outside ``[0, duration]``."""
        traj = self._require()
        if not traj.start_time() <= t <= traj.end_time() or self.duration == 0:
            return np.zeros(NUM_JOINTS)
        return np.asarray(traj.EvalDerivative(t, 1)).reshape(-1)

    def acceleration(self, t: float) -> np.ndarray:
        """a (8,) at time ``t``; zero outside ``[0, duration]``."""
        traj = self._require()
        if not traj.start_time() <= t <= traj.end_time() or self.duration == 0:
            return np.zeros(NUM_JOINTS)
        return np.asarray(traj.EvalDerivative(t, 2)).reshape(-1)

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a), each (N, 8), at ``times`` (N,) (clamped; v = a = 0 outside)."""
        traj = self._require()
        times = np.atleast_1d(np.asarray(times, dtype=float))
        if self.duration == 0:
            q = np.repeat(self.keypoints[:1], len(times), axis=0)
            return q, np.zeros_like(q), np.zeros_like(q)
        inside = (times >= traj.start_time()) & (times <= traj.end_time())
        tc = np.clip(times, traj.start_time(), traj.end_time())
        scaling = traj.time_scaling()
        path = traj.path()
        s = scaling.vector_values(tc)[0]
        sd = scaling.MakeDerivative(1).vector_values(tc)[0] * inside
        sdd = scaling.MakeDerivative(2).vector_values(tc)[0] * inside
        dq = path.MakeDerivative(1).vector_values(s)
        ddq = path.MakeDerivative(2).vector_values(s)
        q = path.vector_values(s).T
        v = (dq * sd).T
        a = (ddq * sd**2 + dq * sdd).T
        return q, v, a


def _clamp(t: float, traj) -> float:
    return float(min(max(t, traj.start_time()), traj.end_time()))


def _distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """(N,) Euclidean distance of each point (N, 8) to the polyline (K, 8), K >= 2."""
    A = polyline[:-1]
    D = np.diff(polyline, axis=0)
    dd = np.einsum("sj,sj->s", D, D)
    rel = points[:, None, :] - A[None, :, :]  # (N, S, 8)
    t = np.clip(np.einsum("nsj,sj->ns", rel, D) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    diff = rel - t[..., None] * D[None]
    return np.sqrt(np.einsum("nsj,nsj->ns", diff, diff).min(axis=1))


def _spline_through(knots: np.ndarray):
    """Drake C2 cubic ``q(s)`` through ``knots`` (M, 8) at their cumulative chord lengths."""
    from pydrake.trajectories import PiecewisePolynomial

    seg = np.linalg.norm(np.diff(knots, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    start_tangent = (knots[1] - knots[0]) / seg[0]
    end_tangent = (knots[-1] - knots[-2]) / seg[-1]
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        s, knots.T, start_tangent.reshape(-1, 1), end_tangent.reshape(-1, 1))


def _dense_samples(path, deviation_step: float) -> np.ndarray:
    """Samples (N, 8) of ``path`` along ``s`` with consecutive samples <= ``deviation_step`` apart."""
    s0, s1 = path.start_time(), path.end_time()
    ds = 0.9 * deviation_step  # |dq/ds| is about 1 (chord-length parameter); halved while too coarse
    for _ in range(12):
        n = max(2, int(math.ceil((s1 - s0) / ds)) + 1)
        samples = path.vector_values(np.linspace(s0, s1, n)).T
        if np.linalg.norm(np.diff(samples, axis=0), axis=1).max() <= deviation_step:
            return samples
        ds /= 2
    raise RuntimeError("timing: could not sample the path densely enough")  # pragma: no cover


class _ToppraPath:
    """A Drake ``PiecewisePolynomial`` q(s) seen as a toppra geometric path."""

    def __init__(self, path):
        self._derivatives = [path, path.MakeDerivative(1), path.MakeDerivative(2)]
        self._interval = np.array([path.start_time(), path.end_time()])

    @property
    def dof(self) -> int:
        return NUM_JOINTS

    @property
    def path_interval(self) -> np.ndarray:
        return self._interval

    @property
    def waypoints(self):
        return None

    def __call__(self, path_positions, order: int = 0) -> np.ndarray:
        traj = self._derivatives[order]
        if np.isscalar(path_positions) or np.ndim(path_positions) == 0:
            return np.asarray(traj.value(float(path_positions))).reshape(-1)
        return traj.vector_values(np.asarray(path_positions, dtype=float)).T

    eval = __call__

    def evald(self, ss):
        return self(ss, 1)

    def evaldd(self, ss):
        return self(ss, 2)


def _toppra_grid(path, settings: TimingSettings) -> np.ndarray:
    """Grid points: every knot, each knot interval split into ``grid_subdivisions`` pieces."""
    knots_s = np.asarray(path.get_segment_times(), dtype=float)
    intervals = len(knots_s) - 1
    m = max(1, min(settings.grid_subdivisions, (settings.max_gridpoints - 1) // max(intervals, 1)))
    fractions = np.arange(m) / m
    grid = (knots_s[:-1, None] + np.diff(knots_s)[:, None] * fractions[None, :]).reshape(-1)
    return np.concatenate([grid, knots_s[-1:]])


def _scaling(t_grid: np.ndarray, s_grid: np.ndarray, sd: np.ndarray):
    from pydrake.trajectories import PiecewisePolynomial

    # Constant path acceleration per interval: s(t) is quadratic there, and the cubic Hermite
    # interpolant with the right values and slopes at both ends is that quadratic.
    return PiecewisePolynomial.CubicHermite(t_grid, s_grid.reshape(1, -1), sd.reshape(1, -1))


def _limit_ratios(path, t_grid, s_grid, sd, settings: TimingSettings) -> tuple[float, float]:
    """Largest |v| / v_max and |a| / a_max at quarters of every grid interval."""
    ds = np.diff(s_grid)
    dt = np.diff(t_grid)
    u = (sd[1:] ** 2 - sd[:-1] ** 2) / (2 * ds)
    tau = np.array([0.0, 0.25, 0.5, 0.75])[None, :] * dt[:, None]
    s = (s_grid[:-1, None] + sd[:-1, None] * tau + 0.5 * u[:, None] * tau**2).reshape(-1)
    sdot = (sd[:-1, None] + u[:, None] * tau).reshape(-1)
    sddot = np.repeat(u, tau.shape[1])
    s = np.append(s, s_grid[-1])
    sdot = np.append(sdot, sd[-1])
    sddot = np.append(sddot, u[-1])
    dq = path.MakeDerivative(1).vector_values(s)
    ddq = path.MakeDerivative(2).vector_values(s)
    v = dq * sdot
    a = ddq * sdot**2 + dq * sddot
    return (float((np.abs(v) / settings.velocity_limits[:, None]).max()),
            float((np.abs(a) / settings.acceleration_limits[:, None]).max()))


def import_toppra():
    """Import toppra (about 0.5-1 s the first time: scipy and its solvers), with its INFO chatter
    (solver choice, durations per call) lowered to warnings; returns the module."""
    import toppra as ta

    toppra_logger = logging.getLogger("toppra")
    if toppra_logger.level == logging.NOTSET:
        toppra_logger.setLevel(logging.WARNING)
    return ta


def _run_toppra(path, settings: TimingSettings):
    """``(s_of_t, stretch, message)``: the time scaling as a Drake trajectory and the uniform
    slow-down applied after toppra (>= 1), or ``(None, nan, why)``."""
    ta = import_toppra()

    vlim = np.column_stack([-settings.velocity_limits, settings.velocity_limits])
    alim = np.column_stack([-settings.acceleration_limits, settings.acceleration_limits])
    constraints = [ta.constraint.JointVelocityConstraint(vlim),
                   ta.constraint.JointAccelerationConstraint(alim)]
    try:
        instance = ta.algorithm.TOPPRA(constraints, _ToppraPath(path), gridpoints=_toppra_grid(path, settings),
                                       parametrizer="ParametrizeConstAccel")
        output = instance.compute_trajectory(0.0, 0.0)
    except Exception as exc:  # toppra's solvers raise a variety of errors on degenerate input
        logger.warning("toppra raised %s: %s", type(exc).__name__, exc)
        return None, float("nan"), f"toppra raised {type(exc).__name__}: {exc}"
    if output is None:
        code = instance.problem_data.return_code
        return None, float("nan"), f"toppra found no parameterisation (return code {code})"
    s_grid = np.asarray(instance.problem_data.gridpoints, dtype=float)
    sd = np.asarray(instance.problem_data.sd_vec, dtype=float)
    if sd.shape != s_grid.shape or not np.all(np.isfinite(sd)) or np.any(sd < -1e-9):
        return None, float("nan"), "toppra returned invalid path velocities"
    sd = np.maximum(sd, 0.0)
    mean_speed = sd[:-1] + sd[1:]
    if np.any(mean_speed <= 0):
        return None, float("nan"), "toppra returned a zero path velocity inside the path"
    t_grid = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s_grid) / mean_speed)])
    v_ratio, a_ratio = _limit_ratios(path, t_grid, s_grid, sd, settings)
    stretch = max(1.0, v_ratio, math.sqrt(a_ratio))
    if stretch > 1.0:
        # t -> stretch * t: velocities / stretch, accelerations / stretch**2.
        stretch *= 1.0 + 1e-9
        t_grid, sd = t_grid * stretch, sd / stretch
    return _scaling(t_grid, s_grid, sd), stretch, ""


def _constant_trajectory(q: np.ndarray):
    from pydrake.trajectories import PiecewisePolynomial

    return PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([q, q]))


def _polyline_ok(checker, keypoints, step: float, seg_floors=None) -> bool:
    """The keypoint polyline certified (a CollisionChecker; each segment with its floor of
    ``seg_floors`` when given), or its samples at ``step`` valid (a checker of configurations
    only)."""
    if not hasattr(checker, "certify_paths"):
        return bool(checker.check_path_sampled(keypoints, step))
    if seg_floors is None:
        return bool(checker.check_path(keypoints))
    for i, f in enumerate(seg_floors):
        with checker.local_floor(float(f)):
            if not checker.check_path(keypoints[i:i + 2]):
                return False
    return True


def _segment_floors(floors, keep: np.ndarray, checker) -> np.ndarray | None:
    """Per segment of the merged keypoints, the lowest of ``floors`` (one per segment of the
    given path) over the segments it merges; ``None`` without floors."""
    if floors is None:
        return None
    arr = np.asarray(floors, dtype=float).reshape(-1)
    if arr.shape != (len(keep) - 1,):
        raise InputError(f"floors: expected one per segment ({len(keep) - 1}), got shape {arr.shape}")
    top = float(getattr(checker, "clearance_floor", np.inf))
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or np.any(arr > top):
        raise InputError(f"floors: expected values in (0, {top:g}] m (the checker's clearance_floor), got "
                         f"{arr.tolist()}")
    kept = np.flatnonzero(keep)
    return np.array([arr[kept[j]:kept[j + 1]].min() for j in range(len(kept) - 1)])


def _piece_floors(keypoints: np.ndarray, step: float, seg_floors: np.ndarray) -> np.ndarray:
    """The floor of each spline piece (knot interval of ``interpolate_path(keypoints, step)``):
    its segment's, lowered to a neighbouring piece's (the spline rounds the corner between them)."""
    seg = np.linalg.norm(np.diff(keypoints, axis=0), axis=1)
    n = np.maximum(1, np.ceil(seg / step - 1e-12).astype(int))
    pf = seg_floors[np.repeat(np.arange(len(seg)), n)]
    out = pf.copy()
    out[1:] = np.minimum(out[1:], pf[:-1])
    out[:-1] = np.minimum(out[:-1], pf[1:])
    return out


def time_parameterize(path, settings: TimingSettings | None = None, *, checker=None, floors=None) -> TimedPlan:
    """Time ``path`` (K, 8) under the joint limits of ``settings``; check it with ``checker``.

    Args:
        path: keypoints (K >= 1, 8), joined by straight segments.
        settings: :class:`TimingSettings` (default: the robot's conservative limits).
        checker: a :class:`~nicol_drake.collision.CollisionChecker` (its current scene), or
            ``None`` to skip the collision check.
        floors: (K-1,) the clearance floor (m) each segment is certified with, for a plan with
            near-contact ends (``PlanResult.segment_floors()``); ``None``: the checker's floor
            everywhere. Each spline piece is certified with its segment's floor, lowered to a
            neighbour's where the spline rounds the corner between them.

    Returns:
        a :class:`TimedPlan`; its status says whether it succeeded.

    Raises:
        InputError: ``path`` is not (K, 8) with K >= 1, or holds NaN/inf.
    """
    t_begin = time.perf_counter()
    settings = settings or TimingSettings()
    if not isinstance(settings, TimingSettings):
        raise InputError(f"settings: expected TimingSettings, got {type(settings).__name__}")
    keypoints = validate_configs(path, "path")
    if len(keypoints) == 0:
        raise InputError("path: expected at least one configuration, got 0")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(keypoints, axis=0), axis=1) > DUPLICATE_TOLERANCE])
    seg_floors = _segment_floors(floors, keep, checker) if checker is not None else None
    keypoints = keypoints[keep].copy()
    keypoints.setflags(write=False)
    lowest = float(getattr(checker, "clearance_floor", 0.0))
    if seg_floors is not None and len(seg_floors):
        lowest = min(lowest, float(seg_floors.min()))

    def done(status, **kw) -> TimedPlan:
        plan = TimedPlan(status=status, keypoints=keypoints, compute_time=time.perf_counter() - t_begin,
                         clearance_floor=lowest, **kw)
        logger.debug("timing: %s, duration %.3f s, deviation %.4f rad, %d tries, %.1f ms", plan.status,
                     plan.duration, plan.max_deviation, plan.num_tries, 1e3 * plan.compute_time)
        return plan

    if len(keypoints) == 1:
        free = None if checker is None else bool(checker.check_config(keypoints[0]))
        if free is False:
            return done("collision", collision_free=False, max_deviation=0.0, num_tries=1, num_knots=1,
                        message="the single configuration is invalid (joint limits or collision)")
        # a motion that stays put is certified when its one configuration keeps the floor
        certified = bool(free) and hasattr(checker, "drake_body_clearance") and \
            float(checker.drake_body_clearance(keypoints[0])[0].min()) > checker.clearance_floor
        return done("success", trajectory=_constant_trajectory(keypoints[0]), duration=0.0, max_deviation=0.0, time_stretch=1.0,
                    collision_free=free, certified=certified, num_tries=1, num_knots=1)

    path_s = None
    free = None
    deviation = float("nan")
    step = settings.knot_step
    tries = 0
    knots = keypoints
    piece_floors = None
    for tries in range(1, settings.max_tries + 1):
        step = settings.knot_step / 2 ** (tries - 1)
        knots = interpolate_path(keypoints, step)
        path_s = _spline_through(knots)
        samples = _dense_samples(path_s, settings.deviation_step)
        deviation = float(_distance_to_polyline(samples, keypoints).max())
        certified = False
        if seg_floors is not None:
            piece_floors = _piece_floors(keypoints, step, seg_floors)
        if checker is None:
            free = None
        elif hasattr(checker, "certify_trajectory"):
            free = certified = checker.certify_trajectory(path_s, floors=piece_floors).certified
        else:  # a checker of configurations only: the samples are checked, nothing is proven
            free = bool(checker.check_configs(samples).all())
        close = settings.max_deviation is None or deviation <= settings.max_deviation
        if free is not False and close:
            break
        if free is False and tries == 1 and not _polyline_ok(checker, keypoints, settings.deviation_step, seg_floors):
            return done("collision", collision_free=False, max_deviation=deviation, knot_step=step, num_tries=tries,
                        num_knots=len(knots), message="the keypoint polyline itself is not certified (joint "
                                                      "limits, collision or closer than the clearance floor); "
                                                      "more knots cannot help")
        logger.debug("timing: knot step %.4f rad: deviation %.4f rad, collision-free %s; tightening",
                     step, deviation, free)
    if free is False:
        return done("collision", collision_free=False, max_deviation=deviation, knot_step=step, num_tries=tries,
                    num_knots=len(knots), message=f"the smoothed path is not certified at any knot step down "
                                                  f"to {step:.4g} rad (joint limits, collision or closer "
                                                  f"than the clearance floor)")
    if settings.max_deviation is not None and deviation > settings.max_deviation:
        logger.warning("timing: deviation %.4f rad above the target %.4f rad after %d tries (path checked %s)",
                       deviation, settings.max_deviation, tries, "free" if free else "without a checker")

    t_toppra = time.perf_counter()
    s_of_t, stretch, message = _run_toppra(path_s, settings)
    toppra_time = time.perf_counter() - t_toppra
    common = dict(max_deviation=deviation, collision_free=free, certified=certified, knot_step=step, num_tries=tries,
                  num_knots=len(knots), toppra_time=toppra_time, time_stretch=stretch, piece_floors=piece_floors)
    if s_of_t is None:
        return done("toppra_failed", message=message, **common)
    from pydrake.trajectories import PathParameterizedTrajectory

    trajectory = PathParameterizedTrajectory(path_s, s_of_t)
    return done("success", trajectory=trajectory, duration=float(s_of_t.end_time()), **common)


#: Path step (rad of the chord-length parameter) of the braking profile's grid.
BRAKE_STEP = 1e-3
#: Below this path velocity (1/s) a trajectory counts as at rest: there is nothing to brake.
REST_SPEED = 1e-9


def brake(trajectory, tau: float, settings: TimingSettings | None = None, *, checker=None,
          piece_floors=None) -> TimedPlan | None:
    """Stop as soon as the limits allow while staying on ``trajectory``'s path, from time ``tau``.

    ``trajectory`` is a timed plan's ``PathParameterizedTrajectory`` ``q(s(t))`` (a
    :class:`TimedPlan`'s, or an earlier brake's). The brake keeps its path ``q(s)`` and replaces
    the time scaling after ``tau``: from ``(s(tau), s'(tau))`` the path velocity falls with the
    largest deceleration the joint acceleration limits allow (forward over a grid of
    :data:`BRAKE_STEP` in ``s``, constant path acceleration per grid interval, as toppra's
    trajectories), to rest at some ``s_stop``. So position and velocity are continuous at
    ``tau`` (the acceleration jumps, within the limits) and the brake visits a piece of the
    path the trajectory already visits. The profile is built at 90 % of the acceleration limits,
    then at 97 % and 99.5 % where a stronger braking of the trajectory ahead (at a corner) leaves
    the weaker one no admissible path acceleration; each is checked at quarters of every
    interval against the limits themselves. When none passes, the rest of ``trajectory``
    itself is the brake (it ends at rest and keeps the limits).

    With a ``checker`` that can certify trajectories, the spline pieces the brake visits are
    certified against its current scene (``certified``; the scene may have changed since the
    trajectory was certified); the brake is returned either way -- a moving arm cannot do better
    than stop on its path -- and the caller decides what an uncertified brake means.
    ``piece_floors`` are the floors the path's pieces were certified with (``TimedPlan.piece_floors``
    of a plan with near-contact ends); the brake's pieces keep theirs.

    Returns:
        a :class:`TimedPlan` (status ``"success"``, time 0 = ``tau``, keypoints the brake's two
        ends), or ``None`` when the trajectory is at rest at ``tau`` (ended, or not moving).
    """
    from pydrake.trajectories import PathParameterizedTrajectory

    t_begin = time.perf_counter()
    settings = settings or TimingSettings()
    path, scaling = trajectory.path(), trajectory.time_scaling()
    t0, t1 = scaling.start_time(), scaling.end_time()
    if not math.isfinite(tau):
        raise InputError(f"tau: expected a finite time, got {tau!r}")
    if tau >= t1:
        return None
    tau = max(float(tau), t0)
    s0 = float(scaling.value(tau)[0, 0])
    sd0 = float(scaling.EvalDerivative(tau, 1)[0, 0])
    s_end = path.end_time()
    if sd0 <= REST_SPEED or s_end - s0 <= 0:
        return None
    result = None
    for margin in (0.9, 0.97, 0.995):
        grid = _brake_profile(path, s0, sd0, s_end, margin * settings.acceleration_limits)
        if grid is None:
            continue
        t_grid, s_grid, sd = grid
        v_ratio, a_ratio = _limit_ratios(path, t_grid, s_grid, sd, settings)
        if v_ratio <= 1.0 + 1e-9 and a_ratio <= 1.0 + 1e-9:
            result = PathParameterizedTrajectory(path, _scaling(t_grid, s_grid, sd)), s_grid[-1]
            break
    message = ""
    if result is None:  # the rest of the trajectory: on the path, at rest at its end, within the limits
        # the old scaling's own breaks after tau: the Hermite pieces reproduce its quadratics
        breaks = np.asarray(scaling.get_segment_times(), dtype=float)
        t_abs = np.concatenate([[tau], breaks[breaks > tau + 1e-12]])
        s_rest = scaling.vector_values(t_abs)[0]
        sd_rest = np.maximum(scaling.MakeDerivative(1).vector_values(t_abs)[0], 0.0)
        result = PathParameterizedTrajectory(path, _scaling(t_abs - tau, s_rest, sd_rest)), s_end
        message = "no faster stop met the limits: the brake is the rest of the trajectory"
    traj, s_stop = result
    q_ends = np.vstack([np.asarray(path.value(s0)).ravel(), np.asarray(path.value(s_stop)).ravel()])
    free = certified = None
    if checker is not None and hasattr(checker, "certify_trajectory"):
        first, last = path.get_segment_index(s0), path.get_segment_index(min(s_stop, s_end))
        floors = None if piece_floors is None else np.asarray(piece_floors, float)[first:last + 1]
        free = certified = bool(checker.certify_trajectory(path.slice(first, last - first + 1), floors=floors).certified)
        lowest = float(checker.clearance_floor if floors is None else floors.min())
    else:
        floors, lowest = None, float(getattr(checker, "clearance_floor", 0.0))
    return TimedPlan(status="success", keypoints=q_ends, trajectory=traj, duration=float(traj.end_time()),
                     max_deviation=0.0, collision_free=free, certified=bool(certified), time_stretch=1.0,
                     num_tries=1, num_knots=2, compute_time=time.perf_counter() - t_begin, message=message,
                     clearance_floor=lowest, piece_floors=None if floors is None else np.asarray(piece_floors, float))


def _admissible(b: np.ndarray, c: np.ndarray, x: float, k: np.ndarray, accel: np.ndarray):
    """``(lo, hi)``: the path accelerations ``u`` with ``|c x + (b + k) u| <= accel`` for every
    joint (``k`` is the extra coefficient of ``u`` where ``x`` itself depends on ``u``), or
    ``None`` when there is none."""
    g = b + k
    moving = np.abs(g) > 1e-12
    if np.any(~moving & (np.abs(c * x) > accel)):
        return None
    gm = np.where(moving, g, 1.0)
    lo_j = np.where(g > 0, -accel - c * x, accel - c * x) / gm
    hi_j = np.where(g > 0, accel - c * x, -accel - c * x) / gm
    lo, hi = float(np.max(lo_j[moving], initial=-np.inf)), float(np.min(hi_j[moving], initial=np.inf))
    return (lo, hi) if lo <= hi else None


def _brake_profile(path, s0: float, sd0: float, s_end: float, accel: np.ndarray):
    """``(t_grid, s_grid, sd)`` of the fastest stop from ``(s0, sd0)`` under joint
    accelerations ``accel`` (8,), or ``None`` when the path ends first or a grid interval has no
    admissible path acceleration. The path acceleration of each interval keeps the joint
    accelerations within ``accel`` at both of its ends."""
    n = max(2, int(math.ceil((s_end - s0) / BRAKE_STEP)) + 1)
    s = np.linspace(s0, s_end, n)
    dq = path.MakeDerivative(1).vector_values(s).T  # (n, 8)
    ddq = path.MakeDerivative(2).vector_values(s).T
    zero = np.zeros(NUM_JOINTS)
    s_out, x_out = [s0], [sd0 * sd0]  # x = path velocity squared
    x = sd0 * sd0
    for i in range(n - 1):
        ds = s[i + 1] - s[i]
        here = _admissible(dq[i], ddq[i], x, zero, accel)
        # at the interval's end x' = x + 2 u ds, so c' x' + b' u = c' x + (b' + 2 c' ds) u
        there = _admissible(dq[i + 1], ddq[i + 1], x, 2.0 * ds * ddq[i + 1], accel)
        if here is None or there is None:
            return None
        lo, hi = max(here[0], there[0]), min(here[1], there[1])
        if not (lo <= hi) or not math.isfinite(lo):
            return None
        x_next = x + 2.0 * lo * ds
        if x_next <= 0.0:  # at rest inside this interval (its end constraint holds a fortiori
            s_out.append(s[i] + x / (-2.0 * lo))  # for the linear x in between, up to O(ds^2))
            x_out.append(0.0)
            break
        s_out.append(s[i + 1])
        x_out.append(x_next)
        x = x_next
    else:
        return None
    s_grid = np.array(s_out)
    sd = np.sqrt(np.maximum(np.array(x_out), 0.0))
    t_grid = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s_grid) / (sd[:-1] + sd[1:]))])
    return t_grid, s_grid, sd


__all__ = ["TimingSettings", "TimedPlan", "time_parameterize", "brake", "import_toppra", "TIMING_STATUSES"]
