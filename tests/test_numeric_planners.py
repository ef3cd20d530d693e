"""Tests of nicol_drake.planning.numeric: OMPL planners over the Drake collision checker."""

import json
import subprocess
import sys

import numpy as np
import pytest

from nicol_drake import robot
from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.planning.numeric import PLANNERS, NumericPlanner, PlannerSettings, plan
from nicol_drake.planning.result import PlanResult
from nicol_drake.scene import Cuboid, Scene

#: A box in front of the arm, next to (not touching) HOME.
BOX_SCENE = Scene((Cuboid("box", (0.3, 0.1, 0.3), (0.55, -0.3, 1.1)),))
#: Two collision-free configurations near HOME whose straight segment passes through the box
#: (found by a seeded search near HOME; the fixture re-checks both facts).
BLOCKED_START = np.array([1.57, 0.242, -0.363, -0.195, -0.412, 0.426, -0.194, -0.049])
BLOCKED_GOAL = np.array([1.85, -0.027, 0.464, 0.463, 0.391, -0.702, -0.201, -0.202])
#: Planning pads the obstacles by 1 cm; paths are then verified without padding at 5 mm steps.
#: (Without a margin, paths that graze an obstacle between Drake's 0.05 rad edge samples can
#: fail a 0.005 rad re-check by a fraction of a millimetre.)
PADDING = 0.01


@pytest.fixture(scope="module")
def checker():
    """The planning checker (obstacles padded by PADDING), in BOX_SCENE."""
    return CollisionChecker(BOX_SCENE, padding=PADDING)


@pytest.fixture(scope="module")
def verifier():
    """An unpadded checker of BOX_SCENE for verifying paths."""
    return CollisionChecker(BOX_SCENE)


@pytest.fixture(scope="module")
def blocked_pair(checker):
    assert checker.check_config(BLOCKED_START) and checker.check_config(BLOCKED_GOAL)
    assert not checker.check_path_sampled([BLOCKED_START, BLOCKED_GOAL], 0.005)
    return BLOCKED_START.copy(), BLOCKED_GOAL.copy()


@pytest.fixture(scope="module")
def free_pair(checker):
    q_goal = robot.HOME + np.array([0.1, 0.1, -0.1, 0.1, 0.0, 0.1, 0.05, 0.0])
    assert checker.check_path_sampled([robot.HOME, q_goal], 0.005)
    return robot.HOME.copy(), q_goal


@pytest.fixture(scope="module")
def colliding_q(checker):
    q = robot.HOME.copy()
    q[1] = 1.8  # the palm pushed down into the table
    assert not checker.check_config(q)
    return q


def assert_joins(path, q_start, q_goal):
    assert path.ndim == 2 and path.shape[1] == 8 and len(path) >= 2
    assert np.array_equal(path[0], q_start) and np.array_equal(path[-1], q_goal)


def assert_failure(result, status):
    assert result.status == status and not result.success
    assert isinstance(result.keypoints, np.ndarray) and result.keypoints.shape == (0, 8)


# --- import ---------------------------------------------------------------------------------
def test_import_does_not_load_ompl():
    code = ("import sys, nicol_drake.planning.numeric; "
            "sys.exit(int('ompl' in sys.modules or 'pydrake' in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


# --- settings -------------------------------------------------------------------------------
def test_settings_defaults_and_from_dict():
    s = PlannerSettings()
    assert (s.planner, s.time_budget, s.simplify, s.seed, s.try_straight_line) == \
        ("rrtconnect", 1.0, True, None, True)
    t = PlannerSettings.from_dict({"planner": "PRMstar", "time_budget": 2, "seed": 3})
    assert t.planner == "prmstar" and t.time_budget == 2.0 and t.seed == 3
    assert PlannerSettings.from_dict(t.to_dict()) == t


def test_settings_unknown_key_is_config_error():
    with pytest.raises(ConfigError, match="time_limit"):
        PlannerSettings.from_dict({"planner": "rrtconnect", "time_limit": 1.0})


@pytest.mark.parametrize("kwargs, field", [
    ({"planner": "rrt_sharp"}, "planner"),
    ({"time_budget": 0.0}, "time_budget"),
    ({"time_budget": -1.0}, "time_budget"),
    ({"simplify_time": 0}, "simplify_time"),
    ({"seed": -1}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"simplify": "yes"}, "simplify"),
])
def test_settings_invalid_values_are_config_errors(kwargs, field):
    with pytest.raises(ConfigError, match=field) as info:
        PlannerSettings(**kwargs)
    value = next(iter(kwargs.values()))
    assert repr(value) in str(info.value) or str(value) in str(info.value)


# --- queries --------------------------------------------------------------------------------
def test_straight_line_query_has_two_points(checker, free_pair):
    q_start, q_goal = free_pair
    result = plan(checker, q_start, q_goal, PlannerSettings())
    assert result.success and result.statistics["straight_line"]
    assert result.keypoints.shape == (2, 8)
    assert_joins(result.keypoints, q_start, q_goal)
    assert result.times["planning"] == 0.0 and result.statistics["num_collision_checks"] > 0


@pytest.mark.parametrize("name", PLANNERS)
def test_blocked_query_every_planner(checker, verifier, blocked_pair, name):
    q_start, q_goal = blocked_pair
    # planned with 1 cm padding, every edge certified on that padded geometry; the independent
    # verifier then checks the unpadded model at 0.005 rad
    settings = PlannerSettings(planner=name, time_budget=2.0, seed=0)
    result = plan(checker, q_start, q_goal, settings)
    assert result.status == "success", result.status
    assert not result.statistics["straight_line"] and len(result.keypoints) >= 3
    assert_joins(result.keypoints, q_start, q_goal)
    assert verifier.check_path_sampled(result.keypoints, 0.005)
    assert checker.check_path(result.keypoints) and result.certified
    assert result.clearance_floor == checker.clearance_floor
    assert result.planner == name
    assert 0 < result.times["planning"] <= result.times["total"] < settings.time_budget + 1.0
    assert result.statistics["num_collision_checks"] > 0


def test_aorrtc_free_straight_line_without_shortcut(checker, free_pair):
    """ompl 2.0.1's AORRTC answers a free straight line with a [goal, goal] path and the status
    'Invalid goal'; the planner must still return a valid path from start to goal."""
    q_start, q_goal = free_pair
    settings = PlannerSettings(planner="aorrtc", time_budget=0.2, try_straight_line=False, seed=0)
    result = plan(checker, q_start, q_goal, settings)
    assert result.success
    assert_joins(result.keypoints, q_start, q_goal)
    assert checker.check_path_sampled(result.keypoints, 0.005)


def test_start_in_collision(checker, colliding_q):
    assert_failure(plan(checker, colliding_q, robot.HOME), "start_invalid")


def test_start_out_of_limits(checker):
    q = robot.HOME.copy()
    q[0] = robot.ARM_UPPER[0] + 0.1
    assert_failure(plan(checker, q, robot.HOME), "start_invalid")


def test_goal_out_of_limits(checker):
    q = robot.HOME.copy()
    q[5] = robot.ARM_LOWER[5] - 0.01
    assert_failure(plan(checker, robot.HOME, q), "goal_invalid")


def test_goal_in_collision(checker, colliding_q):
    assert_failure(plan(checker, robot.HOME, colliding_q), "goal_invalid")


@pytest.mark.parametrize("bad", [np.zeros(7), np.zeros((2, 8)), [np.nan] * 8])
def test_malformed_configuration_is_input_error(checker, bad):
    with pytest.raises(InputError, match="q_start"):
        plan(checker, bad, robot.HOME)
    with pytest.raises(InputError, match="q_goal"):
        plan(checker, robot.HOME, bad)


def test_no_plan_found_within_a_tiny_budget(checker, blocked_pair):
    settings = PlannerSettings(planner="informedrrtstar", time_budget=1e-4, seed=0)
    assert_failure(plan(checker, *blocked_pair, settings), "no_plan_found")


class _FailingDenseCheck:
    """A checker whose dense path re-check rejects every path of more than 2 points."""

    def __init__(self, checker):
        self._checker = checker

    def __getattr__(self, name):
        return getattr(self._checker, name)

    def check_path(self, path):
        return len(path) <= 2 and self._checker.check_path(path)


def test_path_failing_the_re_check_is_path_invalid(checker, blocked_pair):
    result = plan(_FailingDenseCheck(checker), *blocked_pair, PlannerSettings(seed=0))
    assert_failure(result, "path_invalid")


def test_result_to_dict_is_json(checker, free_pair):
    result = plan(checker, *free_pair)
    d = json.loads(json.dumps(result.to_dict()))
    assert d["status"] == "success" and d["success"] is True and len(d["keypoints"]) == 2
    assert d["statistics"]["straight_line"] is True and d["times"]["total"] > 0
    back = PlanResult.from_dict(d)
    assert back.status == result.status and np.array_equal(back.keypoints, result.keypoints)
    with pytest.raises(ConfigError):
        PlanResult.from_dict({**d, "extra": 1})


def test_prm_roadmap_is_kept_per_scene(checker, blocked_pair):
    q_start, q_goal = blocked_pair
    planner = NumericPlanner(checker, PlannerSettings(planner="prmstar", time_budget=0.2, seed=0))
    planner.plan(q_start, q_goal)
    size = planner.roadmap_size
    assert planner.roadmap_queries == 1 and size > 0
    planner.plan(q_goal, q_start)
    assert planner.roadmap_queries == 2 and planner.roadmap_size >= size
    try:
        checker.set_scene(Scene(BOX_SCENE.cuboids + (Cuboid("extra", (0.1, 0.1, 0.1), (0.3, 0.3, 0.9)),)))
        planner.plan(q_start, q_goal)
        assert planner.roadmap_queries == 1
    finally:
        checker.set_scene(BOX_SCENE)
    planner.reset()
    assert planner.roadmap_size == 0 and planner.roadmap_queries == 0


def test_seeded_rrtconnect_is_repeatable(checker, blocked_pair):
    settings = PlannerSettings(planner="rrtconnect", seed=3)
    first = plan(checker, *blocked_pair, settings)
    second = plan(checker, *blocked_pair, settings)
    assert first.success and second.success
    assert np.array_equal(first.path, second.path)
