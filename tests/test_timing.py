import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker, interpolate_path
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.robot import ACCELERATION_LIMITS, HOME, VELOCITY_LIMITS
from nicol_drake.scene import Cuboid, Scene
from nicol_drake.timing import TimedPlan, TimingSettings, _distance_to_polyline, time_parameterize

# Two sharp corners, 3.2 rad in all.
CORNER_PATH = np.array([HOME, HOME + [0.0, 1.0, -0.7, 0.3, 0, 0.2, 0, 0],
                        HOME + [-0.5, 0.4, 0.2, -0.3, 0.3, 0.0, 0.2, 0.1]])
WALL = Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),))
#: A side grasp behind WALL as seen from HOME (the straight line from HOME collides).
WALL_GOAL = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


def _dense_times(timed, step=0.002):
    """Times at which consecutive positions are well under ``step`` rad apart."""
    peak = float(np.max(np.linalg.norm(VELOCITY_LIMITS)))
    n = int(np.ceil(timed.duration * peak / step)) + 2
    return np.linspace(0.0, timed.duration, n)


def _assert_within_limits(timed, settings=None, tolerance=0.01):
    settings = settings or TimingSettings()
    q, v, a = timed.sample(_dense_times(timed))
    assert np.all(np.abs(v) <= (1 + tolerance) * settings.velocity_limits)
    assert np.all(np.abs(a) <= (1 + tolerance) * settings.acceleration_limits)
    return q, v, a


def test_straight_segment_is_exact_and_within_limits():
    path = np.array([HOME, HOME + [0.3, -0.2, 0.1, 0, 0, 0, 0.2, 0]])
    timed = time_parameterize(path)
    assert timed.success and timed.trajectory is not None
    assert timed.max_deviation < 1e-9
    q, v, a = _assert_within_limits(timed)
    np.testing.assert_allclose(q[0], path[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], path[-1], atol=1e-9)
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-9)
    # bang-bang at the limits is the fastest: the duration is no shorter than either bound
    dq = np.abs(path[1] - path[0])
    assert timed.duration >= np.max(2 * np.sqrt(dq / ACCELERATION_LIMITS)) - 1e-6
    assert timed.duration >= np.max(dq / VELOCITY_LIMITS)
    # a limit is actually reached (time-optimal, not just feasible)
    assert np.max(np.abs(a) / ACCELERATION_LIMITS) > 0.99


def test_corner_path_stays_close_to_polyline_and_within_limits():
    settings = TimingSettings(max_deviation=0.02)
    timed = time_parameterize(CORNER_PATH, settings)
    assert timed.success
    assert 0 < timed.max_deviation <= 0.02
    q, v, _ = _assert_within_limits(timed, settings)
    np.testing.assert_allclose(q[0], CORNER_PATH[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], CORNER_PATH[-1], atol=1e-9)
    # the reported deviation is that of the timed trajectory itself
    assert _distance_to_polyline(q, CORNER_PATH).max() <= timed.max_deviation + 1e-4
    # sample() agrees with Drake's own derivatives of the trajectory
    t = 0.37 * timed.duration
    np.testing.assert_allclose(timed.trajectory.EvalDerivative(t, 1).ravel(), timed.velocity(t), atol=1e-12)
    np.testing.assert_allclose(timed.sample([t])[1][0], timed.velocity(t), atol=1e-9)
    np.testing.assert_allclose(timed.sample([t])[2][0], timed.acceleration(t), atol=1e-9)


def test_custom_limits_are_respected():
    settings = TimingSettings(velocity_limits=0.5, acceleration_limits=np.full(8, 1.0))
    timed = time_parameterize(CORNER_PATH, settings)
    assert timed.success
    _assert_within_limits(timed, settings)
    assert timed.duration > time_parameterize(CORNER_PATH).duration


def test_timed_planner_path_is_collision_free_under_a_dense_check():
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings

    planning = CollisionChecker(WALL, edge_step=0.02, padding=0.01)
    checker = CollisionChecker(WALL)
    result = NumericPlanner(planning, PlannerSettings(seed=0, time_budget=2.0)).plan(HOME, WALL_GOAL)
    assert result.success and not result.statistics["straight_line"] and result.certified
    timed = time_parameterize(result.path, checker=checker)
    assert timed.success and timed.collision_free and timed.certified
    q, _, _ = timed.sample(_dense_times(timed, 0.005))
    assert np.linalg.norm(np.diff(q, axis=0), axis=1).max() <= 0.005
    assert checker.check_configs(q).all()
    assert timed.max_deviation <= 0.02


class _CorridorChecker:
    """Accepts only configurations within ``width`` rad of a polyline."""

    scene = None

    def __init__(self, polyline, width):
        self.polyline, self.width = polyline, width

    def check_configs(self, Q):
        return _distance_to_polyline(np.asarray(Q), self.polyline) <= self.width

    def check_path_sampled(self, path, step):
        return bool(self.check_configs(interpolate_path(path, step)).all())

    def check_config(self, q):
        return bool(self.check_configs(np.atleast_2d(q))[0])


def test_knots_are_tightened_until_the_check_passes():
    first = time_parameterize(CORNER_PATH, TimingSettings(max_deviation=None, max_tries=1))
    width = first.max_deviation / 3
    timed = time_parameterize(CORNER_PATH, TimingSettings(max_deviation=None),
                              checker=_CorridorChecker(CORNER_PATH, width))
    assert timed.success and timed.collision_free
    assert timed.num_tries > 1 and timed.knot_step < 0.05
    assert timed.max_deviation <= width


def test_collision_is_a_status_not_none():
    # too narrow a corridor for any knot step tried
    timed = time_parameterize(CORNER_PATH, TimingSettings(max_deviation=None, max_tries=2),
                              checker=_CorridorChecker(CORNER_PATH, 1e-6))
    assert isinstance(timed, TimedPlan)
    assert timed.status == "collision" and not timed.success
    assert timed.trajectory is None and timed.collision_free is False
    assert timed.num_tries == 2
    # a polyline that itself fails the check: no point in more knots
    elsewhere = CORNER_PATH + 0.5
    timed = time_parameterize(CORNER_PATH, checker=_CorridorChecker(elsewhere, 0.01))
    assert timed.status == "collision" and timed.num_tries == 1
    assert "polyline itself" in timed.message


def test_toppra_failure_is_a_status(monkeypatch):
    import toppra

    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_trajectory", lambda self, *a, **k: None)
    timed = time_parameterize(CORNER_PATH)
    assert timed.status == "toppra_failed" and timed.trajectory is None
    assert "no parameterisation" in timed.message

    def boom(self, *a, **k):
        raise RuntimeError("solver exploded")

    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_trajectory", boom)
    timed = time_parameterize(CORNER_PATH)
    assert timed.status == "toppra_failed" and "solver exploded" in timed.message
    with pytest.raises(InputError, match="toppra_failed"):
        timed.position(0.0)


def test_single_configuration_and_duplicates():
    timed = time_parameterize(np.array([HOME, HOME]))
    assert timed.success and timed.duration == 0.0 and len(timed.keypoints) == 1
    q, v, a = timed.sample([0.0, 1.0])
    np.testing.assert_allclose(q, [HOME, HOME])
    assert not v.any() and not a.any()
    timed = time_parameterize(np.array([HOME, HOME, HOME + 0.1]))
    assert timed.success and len(timed.keypoints) == 2


def test_bad_input_raises():
    with pytest.raises(InputError, match="path"):
        time_parameterize(np.zeros((3, 7)))
    with pytest.raises(InputError, match="NaN"):
        time_parameterize(np.array([HOME, np.full(8, np.nan)]))
    with pytest.raises(InputError, match="at least one"):
        time_parameterize(np.zeros((0, 8)))
    with pytest.raises(ConfigError, match="velocity_limits"):
        TimingSettings(velocity_limits=np.zeros(8))
    with pytest.raises(ConfigError, match="acceleration_limits"):
        TimingSettings(acceleration_limits=np.ones(3))
    with pytest.raises(ConfigError, match="knot_step"):
        TimingSettings(knot_step=0)
    with pytest.raises(InputError, match="settings"):
        time_parameterize(CORNER_PATH, {"knot_step": 0.1})


# --- braking along a timed path (the splice of a re-plan) -----------------------------------


def _brake_checks(timed, tau, settings=None):
    """Brake ``timed`` at ``tau`` and assert what a splice needs; returns the brake."""
    from nicol_drake.timing import brake

    settings = settings or TimingSettings()
    b = brake(timed.trajectory, tau, settings)
    assert b is not None and b.success and b.duration > 0
    q0, v0, _ = timed.sample([tau])
    np.testing.assert_allclose(b.position(0.0), q0[0], atol=1e-12)  # continuous position
    np.testing.assert_allclose(b.velocity(0.0), v0[0], atol=1e-9)  # and velocity
    np.testing.assert_allclose(b.velocity(b.duration), 0.0, atol=1e-6)  # at rest at the end
    q, v, a = b.sample(np.linspace(0.0, b.duration, 4000))
    # the limits as timing keeps them: checked at quarters of each grid interval, so a dense sample
    # of a timed trajectory (and of a brake that is the rest of one) may pass them by ~2e-6
    assert np.all(np.abs(v) <= (1 + 1e-5) * settings.velocity_limits)
    assert np.all(np.abs(a) <= (1 + 1e-5) * settings.acceleration_limits)
    # on the path the trajectory was going to visit: each brake sample is a configuration of the
    # rest of the trajectory (dense samples of it, within their spacing)
    rest = timed.sample(np.linspace(tau, timed.duration, 20000))[0]
    gap = np.linalg.norm(q[:, None, :] - rest[None, ::20, :], axis=2).min(axis=1)
    assert gap.max() < 0.02
    return b


def test_brake_is_continuous_within_the_limits_and_stops_sooner():
    timed = time_parameterize(CORNER_PATH)
    for frac in (0.05, 0.2, 0.35, 0.5, 0.7, 0.9):
        tau = frac * timed.duration
        b = _brake_checks(timed, tau)
        assert b.duration <= timed.duration - tau + 1e-9
    # in full motion (the middle of the first segment) it stops well before the trajectory would
    mid = 0.25 * timed.duration
    assert _brake_checks(timed, mid).duration < 0.6 * (timed.duration - mid)


def test_brake_at_rest_is_none_and_bad_time_is_an_error():
    from nicol_drake.timing import brake

    timed = time_parameterize(CORNER_PATH)
    assert brake(timed.trajectory, timed.duration) is None
    assert brake(timed.trajectory, timed.duration + 1.0) is None
    assert brake(timed.trajectory, 0.0) is None  # the trajectory starts at rest
    with pytest.raises(InputError, match="tau"):
        brake(timed.trajectory, float("nan"))


def test_brake_of_a_brake_and_custom_limits():
    settings = TimingSettings(velocity_limits=0.5, acceleration_limits=1.0)
    timed = time_parameterize(CORNER_PATH, settings)
    first = _brake_checks(timed, 0.3 * timed.duration, settings)
    # a second re-plan during the first brake brakes along the same path again
    _brake_checks(first, 0.3 * first.duration, settings)


def test_brake_is_certified_against_the_checker_scene():
    from nicol_drake.robot import build_robot_diagram
    from nicol_drake.timing import brake

    checker = CollisionChecker()
    checker.set_scene(None)
    path = np.array([HOME, HOME + [0.3, -0.2, 0.1, 0, 0, 0, 0.2, 0]])
    timed = time_parameterize(path, checker=checker)
    tau = 0.4 * timed.duration
    b = brake(timed.trajectory, tau, checker=checker)
    assert b.certified and b.collision_free
    # a box where the palm is while braking: the same brake is no longer certified
    q_mid = b.position(0.5 * b.duration)
    p = build_robot_diagram().forward_kinematics(q_mid, "r_palm").translation()
    checker.set_scene(Scene((Cuboid("in_the_way", (0.06, 0.06, 0.06), tuple(p)),)))
    b2 = brake(timed.trajectory, tau, checker=checker)
    assert not b2.certified and b2.collision_free is False
    checker.set_scene(None)


def test_brake_on_random_paths_and_times():
    from hypothesis import example, given, settings
    from hypothesis import strategies as st

    offsets = st.lists(st.floats(-0.6, 0.6), min_size=8, max_size=8)

    @settings(max_examples=15, deadline=None)
    @given(a=offsets, b=offsets, frac=st.floats(0.01, 0.99))
    @example(a=[0.0, 0.0, 0.375, 0.375, 0.0, 0.0, 0.0, 0.5], b=[0.0, 0.5, 0.5, -0.5, 0.0, 0.0, 0.0, 0.0],
             frac=0.234375)  # the rest of the trajectory as the brake: 2.4e-6 over between the quarters
    def check(a, b, frac):
        path = np.array([HOME, HOME + np.array(a), HOME + np.array(a) + np.array(b)])
        if np.linalg.norm(np.diff(path, axis=0), axis=1).min() < 1e-3:
            return
        timed = time_parameterize(path)
        assert timed.success
        tau = frac * timed.duration
        if np.linalg.norm(timed.velocity(tau)) < 1e-6:
            return
        _brake_checks(timed, tau)

    check()
