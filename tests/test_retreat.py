"""Retreat configurations: the hand moved along a direction, orientation kept, segment certified."""

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import InputError
from nicol_drake.planning.retreat import retreat_configuration
from nicol_drake.robot import HOME
from nicol_drake.robot.ik import HAND_FRAME
from nicol_drake.scene import Cuboid, Scene


def _hand(checker, q):
    plant = checker.model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return plant.GetFrameByName(HAND_FRAME).CalcPoseInWorld(context)


def test_the_hand_moves_back_with_its_orientation_and_the_segment_is_certified():
    checker = CollisionChecker()
    q_r, d = retreat_configuration(checker, HOME, distances=(0.1,))
    assert d == 0.1
    X, X_r = _hand(checker, HOME), _hand(checker, q_r)
    np.testing.assert_allclose(X_r.translation() - X.translation(), [-0.1, 0.0, 0.0], atol=1e-3)
    assert X_r.rotation().multiply(X.rotation().inverse()).ToAngleAxis().angle() < 0.01
    assert checker.certify_path(np.array([HOME, q_r])).certified


def test_a_retreat_into_an_obstacle_is_refused():
    """Down through a box under the hand there is no retreat (the IK solutions collide, or the
    segment is not certified); up, away from it, there is."""
    p = _hand(CollisionChecker(), HOME).translation()
    box = Scene((Cuboid("box", (0.2, 0.2, 0.04), (p[0], p[1], p[2] - 0.12)),))
    checker = CollisionChecker(box)
    assert checker.check_config(HOME)
    assert retreat_configuration(checker, HOME, direction=(0.0, 0.0, -1.0), distances=(0.12, 0.15)) == (None, None)
    q_r, d = retreat_configuration(checker, HOME, direction=(0.0, 0.0, 1.0), distances=(0.05,))
    assert d == 0.05 and q_r is not None


def test_bad_retreat_inputs_name_the_field():
    checker = CollisionChecker()
    with pytest.raises(InputError, match="direction"):
        retreat_configuration(checker, HOME, direction=(0, 0, 0))
    with pytest.raises(InputError, match="distances"):
        retreat_configuration(checker, HOME, distances=(-0.1,))
    with pytest.raises(InputError, match="q"):
        retreat_configuration(checker, np.full(8, np.nan))


def test_a_hand_under_a_board_is_covered_and_one_beside_it_is_not():
    from nicol_drake.planning.retreat import hand_covered, hand_point

    p = hand_point(CollisionChecker(), HOME)
    assert not hand_covered(CollisionChecker(), HOME)
    above = Scene((Cuboid("board", (0.3, 0.3, 0.02), (p[0], p[1], p[2] + 0.2), (0.0, 0.0, 0.4)),))
    assert hand_covered(CollisionChecker(above), HOME)
    assert not hand_covered(CollisionChecker(above), HOME, height=0.1)       # the board is 0.19 m up
    beside = Scene((Cuboid("board", (0.3, 0.3, 0.02), (p[0] + 0.3, p[1], p[2] + 0.2)),))
    below = Scene((Cuboid("board", (0.3, 0.3, 0.02), (p[0], p[1], p[2] - 0.2)),))
    assert not hand_covered(CollisionChecker(beside), HOME) and not hand_covered(CollisionChecker(below), HOME)
    tilted = Scene((Cuboid("board", (0.02, 0.02, 0.6), (p[0] + 0.1, p[1], p[2] + 0.2), (0.0, -0.7, 0.0)),))
    assert hand_covered(CollisionChecker(tilted), HOME)     # a thin pole leaning over the hand
    covered = CollisionChecker(above)
    context = covered.model.plant.CreateDefaultContext()    # a context given is used (and reused)
    assert hand_covered(covered, HOME, context=context) and hand_covered(covered, HOME, context=context)
    np.testing.assert_allclose(hand_point(covered, HOME, context), p)
    for bad in (0.0, -1.0, float("nan"), True, "up"):
        with pytest.raises(InputError, match="height"):
            hand_covered(CollisionChecker(above), HOME, height=bad)


def test_hand_covered_agrees_with_the_sampled_ray():
    """Against points along the vertical ray (every 0.5 mm): random boxes, any orientation; the
    two may differ only where the ray passes within 2 mm of a box's surface."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from nicol_drake.planning.retreat import hand_covered, hand_point

    checker = CollisionChecker()
    p = hand_point(checker, HOME)
    f = st.floats(-1.0, 1.0)

    @settings(max_examples=40, deadline=None)
    @given(offset=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.4, 0.8)),
           size=st.tuples(st.floats(0.01, 0.5), st.floats(0.01, 0.5), st.floats(0.01, 0.5)), rpy=st.tuples(f, f, f))
    def check(offset, size, rpy):
        box = Cuboid("b", size, tuple(p + np.array(offset)), rpy)
        checker.set_scene(Scene((box,)))
        R, c, half = box.rotation(), np.asarray(box.translation), 0.5 * np.asarray(size)
        pts = (p + np.linspace(0.0, 0.5, 1001)[:, None] * np.array([0.0, 0.0, 1.0]) - c) @ R  # in the box frame
        gap = np.max(np.abs(pts) - half, axis=1)  # < 0 inside
        if np.min(np.abs(gap)) < 2e-3 and not (gap < -2e-3).any():
            return  # grazing: either answer is right to the sampling's resolution
        assert hand_covered(checker, HOME) == bool((gap <= 0).any())

    check()


def test_points_above_equals_the_brute_force_test():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from nicol_drake.planning.retreat import points_above
    from nicol_drake.scene import PointSet

    rng = np.random.default_rng(0)
    xyz = rng.uniform([0.3, -0.8, 0.8], [0.8, 0.0, 1.4], (3000, 3))
    ps = PointSet(xyz, 0.01)

    @settings(max_examples=200, deadline=None)
    @given(x=st.floats(0.2, 0.9), y=st.floats(-0.9, 0.1), z=st.floats(0.7, 1.5), h=st.floats(0.01, 0.8))
    def check(x, y, z, h):
        p = np.array([x, y, z])
        d = xyz - p
        brute = bool(np.any((np.hypot(d[:, 0], d[:, 1]) <= 0.01) & (d[:, 2] >= -0.01) & (d[:, 2] <= h + 0.01)))
        assert points_above(ps, p, h) == brute

    check()
    # a point exactly above: found; one just outside the column: not
    assert points_above(PointSet(np.array([[0.5, -0.5, 1.2]]), 0.01), np.array([0.5, -0.5, 1.0]), 0.5)
    assert not points_above(PointSet(np.array([[0.5111, -0.5, 1.2]]), 0.01), np.array([0.5, -0.5, 1.0]), 0.5)
