"""The compiled RRTConnect (``native_rrtconnect``): certified plans, seeded, statuses."""

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.paths import interpolate_path
from nicol_drake.errors import ConfigError
from nicol_drake.planning import PlannerSpec, make_planner
from nicol_drake.planning.native import NativeRRTConnect, NativeSettings
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

#: A wall between HOME and a side grasp behind it (the straight line collides).
WALL = Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),))
BEHIND = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


@pytest.fixture(scope="module")
def checker():
    return CollisionChecker(WALL)


def _truth_free(scene, keypoints) -> bool:
    return bool(CollisionChecker(scene, tier="drake").check_configs(interpolate_path(keypoints, 0.0005)).all())


def test_it_plans_around_a_wall_certified_and_seeded(checker):
    checker.set_scene(WALL)
    assert not checker.check_path(np.vstack([HOME, BEHIND]))
    planner = make_planner(PlannerSpec.from_dict({"name": "native_rrtconnect", "near_contact": False}), checker)
    r = planner.plan(HOME, BEHIND)
    assert r.success and r.certified and r.planner == "native_rrtconnect"
    np.testing.assert_array_equal(r.keypoints[0], HOME)
    np.testing.assert_array_equal(r.keypoints[-1], BEHIND)
    assert checker.check_path(r.keypoints) and _truth_free(WALL, r.keypoints)
    assert r.times["planning"] > 0 and r.times["total"] >= r.times["planning"]
    again = planner.plan(HOME, BEHIND)
    np.testing.assert_array_equal(again.keypoints, r.keypoints)  # a seed gives the same plan
    other = NativeRRTConnect(checker, NativeSettings(seed=5, smooth=False)).plan(HOME, BEHIND)
    assert other.success and not np.array_equal(other.keypoints, r.keypoints)


def test_statuses(checker):
    checker.set_scene(WALL)
    planner = NativeRRTConnect(checker)
    assert planner.plan(HOME, HOME + 0.05).statistics["straight_line"]  # the free straight line
    inside = np.array([1.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    p = checker.model.plant
    ctx = p.CreateDefaultContext()
    p.SetPositions(ctx, inside)
    palm = p.GetFrameByName("r_palm").CalcPoseInWorld(ctx).translation()
    checker.set_scene(Scene((Cuboid("on_hand", (0.1, 0.1, 0.1), tuple(palm)),)))
    r = planner.plan(inside, HOME)
    assert r.status == "start_invalid" and "collides" in r.reason
    assert planner.plan(HOME, inside).status == "goal_invalid"
    checker.set_scene(WALL)


def test_a_shelf_compartment(checker):
    """A narrow passage: a seeded shelf query from HOME-side to a grasp inside a compartment."""
    import dataclasses

    from nicol_drake.collision import home_is_free
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SceneSamplingConfig, sample_family_scene

    rng = np.random.default_rng([9, 7, 5])
    fs = sample_family_scene(rng, dataclasses.replace(SceneSamplingConfig(), family="shelf"), is_valid=home_is_free)
    sampler = QuerySampler(CollisionChecker())
    sampler.set_scene(fs)
    q = sampler.sample(rng, 1, blocked_fraction=1.0)[0]
    checker.set_scene(fs.scene)
    r = NativeRRTConnect(checker, NativeSettings(time_budget=5.0)).plan(q.q_start, q.q_goal)
    assert r.success and checker.check_path(r.keypoints) and _truth_free(fs.scene, r.keypoints)
    checker.set_scene(WALL)


def test_settings_are_validated():
    for bad in ({"time_budget": 0}, {"iterations": 0}, {"step": -1.0}, {"max_nodes": 1}, {"seed": -1}):
        with pytest.raises(ConfigError):
            NativeSettings(**bad)
