"""Failures that say why: the colliding pair and its depth, the joint outside its limits, the
stage and budget that found no plan."""

import json

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.spheres import SphereModel
from nicol_drake.planning import PlannerSpec, make_planner
from nicol_drake.planning.result import PlanResult, endpoint_reason
from nicol_drake.robot import ARM_UPPER, HOME
from nicol_drake.scene import Cuboid, PointSet, Scene

GRASP = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


@pytest.fixture(scope="module")
def mug_scene():
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    return Scene((Cuboid("mug", (0.06, 0.06, 0.06), tuple(palm)), Cuboid("far", (0.1, 0.1, 0.1), (0.5, -0.8, 0.85))))


def test_collisions_name_the_cuboid_the_points_and_the_depth(mug_scene):
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    scene = mug_scene.with_points(PointSet(palm[None] + [0.0, 0.0, 0.03], 0.01, label="cloud.ply"))
    for tier in ("two-tier", "drake"):
        pairs = CollisionChecker(scene, threads=1, tier=tier).collisions(GRASP)
        names = {p["b"] if p["a"].startswith("r_") else p["a"] for p in pairs}
        assert {"cuboid 'mug'", "points 'cloud.ply'"} <= names and "cuboid 'far'" not in names
        assert all(p["depth"] > 0 for p in pairs) and pairs == sorted(pairs, key=lambda p: -p["depth"])
    assert CollisionChecker(scene, threads=1).collisions(HOME) == []


@pytest.mark.parametrize("name", ["hybrid", "diffusion", "rrtconnect"])
def test_an_end_in_collision_says_which_pair(mug_scene, name):
    planner = make_planner(PlannerSpec.from_dict({"name": name}), CollisionChecker(mug_scene, threads=1))
    r = planner.plan(HOME, GRASP)
    assert r.status == "goal_invalid" and r.planner == name
    assert "the goal collides" in r.reason and "cuboid 'mug'" in r.reason and "mm deep" in r.reason
    r = planner.plan(GRASP, HOME)
    assert r.status == "start_invalid" and "the start collides" in r.reason


def test_an_end_outside_the_limits_names_the_joint():
    q = HOME.copy()
    q[3] = ARM_UPPER[3] + 0.1
    text = endpoint_reason(CollisionChecker(threads=1), q, "goal")
    assert "outside the joint limits" in text and "r_joint4" in text


def test_no_plan_found_names_the_stages_and_the_budget():
    # around a wall, with one candidate and a 1 ms backup: no plan, deterministically (seeded)
    start = np.array([1.423, 0.212, -0.654, 0.038, -0.109, 0.039, -0.128, 0.552])
    checker = CollisionChecker(Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),)), threads=1)
    assert not checker.check_path(np.vstack([start, GRASP]))
    spec = PlannerSpec.from_dict({"name": "hybrid", "numeric": {"time_budget": 0.001, "seed": 0},
                                  "backup_time_budget": 0.001,
                                  "diffusion": {"batch_size": 1, "first_batch": 1, "max_rounds": 1, "attempts": 1,
                                                "retreat": 0.0, "student": None}})
    r = make_planner(spec, checker).plan(start, GRASP)
    assert r.status == "no_plan_found", r.status
    assert r.reason.startswith("the network: no candidate of 1 round(s) of 1") and "then the backup:" in r.reason
    assert "0.001 s budget" in r.reason


def test_the_reason_travels_with_the_result():
    r = PlanResult(status="no_plan_found", reason="rrtconnect found no certified path within its 1 s budget")
    d = r.to_dict()
    assert json.loads(json.dumps(d))["reason"] == r.reason and PlanResult.from_dict(d).reason == r.reason
