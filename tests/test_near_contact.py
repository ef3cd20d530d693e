"""Ends closer than the clearance floor: planned with a local floor on their departure segment."""

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.paths import interpolate_path
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.planning import PlannerSpec, PlanResult, make_planner
from nicol_drake.planning.near_contact import LOCAL_FLOOR_SHARE, below_floor, exact_clearance
from nicol_drake.robot import HOME, build_robot_diagram
from nicol_drake.scene import Cuboid, Scene
from nicol_drake.timing import time_parameterize

#: The end configuration the box is put next to (a short free motion from HOME).
Q_END = HOME + np.array([-0.15, 0.25, -0.2, 0.1, 0.0, 0.1, 0.1, 0.0])
TARGET = 0.0005  # m: the end's clearance, half the default floor


def _box_next_to_hand(checker, target=TARGET):
    """A scene with one box beside the palm at ``Q_END``, ``target`` m from the arm (bisection on
    the box's distance along +y)."""
    p = build_robot_diagram().forward_kinematics(Q_END, "r_palm").translation()
    lo, hi = 0.0, 0.3
    scene = None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        scene = Scene((Cuboid("beside", (0.06, 0.06, 0.3), (p[0], p[1] + 0.03 + mid, p[2])),))
        checker.set_scene(scene)
        c = exact_clearance(checker, Q_END)
        if abs(c - target) < 2e-5:
            return scene, c
        lo, hi = (mid, hi) if c < target else (lo, mid)
    raise AssertionError("no box position gives the target clearance")  # pragma: no cover


@pytest.fixture(scope="module")
def near():
    checker = CollisionChecker()
    scene, c = _box_next_to_hand(checker)
    return checker, scene, c


def _truth_free(scene, keypoints, step=0.0005):
    truth = CollisionChecker(scene, tier="drake")
    return bool(truth.check_configs(interpolate_path(keypoints, step)).all())


def test_below_floor_finds_near_contact_ends_only(near):
    checker, scene, c = near
    checker.set_scene(scene)
    assert 0 < c < checker.clearance_floor
    assert below_floor(checker, Q_END) == pytest.approx(c)
    assert below_floor(checker, HOME) is None  # clear of the floor
    inside = Scene((Cuboid("on_hand", (0.1, 0.1, 0.1),
                           tuple(build_robot_diagram().forward_kinematics(Q_END, "r_palm").translation())),))
    checker.set_scene(inside)
    assert below_floor(checker, Q_END) is None  # in collision: not near contact
    checker.set_scene(scene)


@pytest.mark.parametrize("which", ["goal", "start"])
def test_near_contact_end_is_planned_with_a_local_floor(near, which):
    checker, scene, c = near
    checker.set_scene(scene)
    q_start, q_goal = (HOME, Q_END) if which == "goal" else (Q_END, HOME)
    plain = make_planner(PlannerSpec("rrtconnect", near_contact=False), checker).plan(q_start, q_goal)
    assert plain.status == "no_plan_found"  # no certified motion leaves it at the full floor
    r = make_planner(PlannerSpec("rrtconnect"), checker).plan(q_start, q_goal)
    assert r.success and r.certified
    np.testing.assert_array_equal(r.keypoints[0], q_start)
    np.testing.assert_array_equal(r.keypoints[-1], q_goal)
    segment = len(r.keypoints) - 2 if which == "goal" else 0
    assert list(r.local_floors) == [segment]
    assert r.local_floors[segment] == pytest.approx(LOCAL_FLOOR_SHARE * c)
    floors = r.segment_floors()
    assert floors[segment] < checker.clearance_floor and np.all(np.delete(floors, segment) == checker.clearance_floor)
    # each segment keeps its floor: the local one on the departure, the full one elsewhere
    for i in range(len(r.keypoints) - 1):
        with checker.local_floor(floors[i]):
            assert checker.check_path(r.keypoints[i:i + 2])
    assert not checker.check_path(r.keypoints[segment:segment + 2])  # not at the full floor
    assert _truth_free(scene, r.keypoints)
    # timing certifies the spline with the same floors; without them it cannot
    timed = time_parameterize(r.keypoints, checker=checker, floors=floors)
    assert timed.success and timed.certified and timed.clearance_floor == pytest.approx(floors.min())
    assert time_parameterize(r.keypoints, checker=checker).status == "collision"


def test_hybrid_plans_a_near_contact_goal(near):
    checker, scene, _ = near
    checker.set_scene(scene)
    r = make_planner(PlannerSpec("hybrid"), checker).plan(HOME, Q_END)
    assert r.success and r.local_floors and _truth_free(scene, r.keypoints)
    assert r.statistics["near_contact_ends"] == 1


def test_local_floors_round_trip_and_bad_values():
    kp = np.vstack([HOME, HOME + 0.1, HOME + 0.2])
    r = PlanResult("success", kp, certified=True, clearance_floor=0.001, local_floors={1: 0.0003})
    back = PlanResult.from_dict(r.to_dict())
    assert back.local_floors == {1: 0.0003}
    np.testing.assert_allclose(back.segment_floors(), [0.001, 0.0003])
    assert PlanResult("success", kp).segment_floors() is None
    with pytest.raises(InputError, match="local_floors"):
        PlanResult("success", kp, local_floors={5: 0.0003})
    with pytest.raises(InputError, match="local_floors"):
        PlanResult("success", kp, local_floors={0: -1.0})
    with pytest.raises(ConfigError, match="local_floors"):
        PlanResult.from_dict({**r.to_dict(), "local_floors": "x"})


def test_floors_are_validated(near):
    checker, scene, _ = near
    with pytest.raises(ConfigError, match="floor"):
        with checker.local_floor(0.01):  # above the checker's floor
            pass
    with pytest.raises(ConfigError, match="floor"):
        with checker.local_floor(0.0):
            pass
    path = np.vstack([HOME, HOME + 0.1])
    with pytest.raises(InputError, match="floors"):
        time_parameterize(path, checker=checker, floors=[0.0005, 0.0005])
    with pytest.raises(InputError, match="floors"):
        time_parameterize(path, checker=checker, floors=[0.5])
    with pytest.raises(InputError, match="floors"):
        time_parameterize(path, checker=checker, floors=[float("nan")])
    assert checker.clearance_floor == 0.001  # restored


def test_planner_system_times_a_near_contact_goal(near):
    from nicol_drake.systems import PlannerSystem

    checker, scene, _ = near
    system = PlannerSystem(planner=PlannerSpec("rrtconnect"), checker=checker)
    context = system.CreateDefaultContext()
    system.state_input_port.FixValue(context, np.concatenate([HOME, np.zeros(8)]))
    system.goal_input_port.FixValue(context, Q_END)
    system.scene_input_port.FixValue(context, scene)
    system.ExecuteInitializationEvents(context)
    plan = system.plan_output_port.Eval(context)
    assert plan.success and plan.certified and plan.result.local_floors
    assert plan.timed.piece_floors is not None and plan.timed.piece_floors.min() < checker.clearance_floor
