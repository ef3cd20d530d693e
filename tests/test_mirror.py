"""NICOL's mirror symmetry: the map between the arms, the left arm's limits, reflected scenes."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.errors import InputError
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.robot.mirror import (
    LEFT_LOWER,
    LEFT_REST,
    LEFT_UPPER,
    MIRROR_S,
    REFLECT,
    mirror_points,
    mirror_q,
)
from nicol_drake.scene import Cuboid, PointSet, Scene

#: The link frames the reflection maps onto each other; those of link3, link4 and link6 are not
#: (their joints' y offsets have the other sign in the left arm's frames, cancelling along the chain).
LINKS = ("link2", "link5", "forearm", "palm_axis", "palm")


def test_the_welded_left_arm_sits_where_the_reflected_right_arm_does():
    from nicol_drake.robot import build_robot_diagram

    model = build_robot_diagram()
    plant = model.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, model.instance, mirror_q(LEFT_REST))
    for link in LINKS:
        right = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(f"r_{link}")).translation()
        left = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName(f"l_{link}")).translation()
        np.testing.assert_allclose(left, REFLECT @ right, atol=1e-9, err_msg=link)
    for frame in ("tool0", "laser"):
        right = plant.GetFrameByName(f"r_{frame}").CalcPoseInWorld(ctx).translation()
        left = plant.GetFrameByName(f"l_{frame}").CalcPoseInWorld(ctx).translation()
        np.testing.assert_allclose(left, REFLECT @ right, atol=1e-9, err_msg=frame)
    # and not at any other configuration of the right arm
    plant.SetPositions(ctx, model.instance, mirror_q(LEFT_REST) + [0, 0.3, 0, 0, 0, 0, 0, 0])
    right = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("r_palm")).translation()
    left = plant.EvalBodyPoseInWorld(ctx, plant.GetBodyByName("l_palm")).translation()
    assert np.linalg.norm(left - REFLECT @ right) > 0.05


def test_left_limits_are_the_right_ones_mirrored():
    np.testing.assert_allclose(LEFT_LOWER, [-2.5, *ARM_LOWER[1:]])
    np.testing.assert_allclose(LEFT_UPPER, [0.0, *ARM_UPPER[1:]])
    assert np.all(LEFT_LOWER <= LEFT_REST) and np.all(LEFT_REST <= LEFT_UPPER)
    assert set(MIRROR_S) == {-1.0, 1.0}


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=8, max_size=8))
def test_mirror_q_is_its_own_inverse_and_maps_limits(q):
    q = np.array(q)
    np.testing.assert_array_equal(mirror_q(mirror_q(q)), q)
    inside = np.all((q >= ARM_LOWER) & (q <= ARM_UPPER))
    assert inside == np.all((mirror_q(q) >= LEFT_LOWER) & (mirror_q(q) <= LEFT_UPPER))
    np.testing.assert_array_equal(mirror_q(np.vstack([q, q]))[1], mirror_q(q))


@pytest.mark.parametrize("bad, match", [
    (np.zeros(7), r"shape \(8,\)"), (np.zeros((2, 3, 8)), "shape"), ([np.nan] * 8, "NaN"), ("abc", "q"),
    ([[1, 2], [3]], "q"),
])
def test_mirror_q_names_bad_input(bad, match):
    with pytest.raises(InputError, match=match):
        mirror_q(bad)


def test_a_mirrored_scene_is_the_reflection_and_mirrors_back():
    box = Cuboid("box", (0.1, 0.2, 0.3), (0.5, -0.3, 0.95), (0.2, -0.4, 0.7))
    m = box.mirrored()
    ours = {tuple(np.round(c, 9)) for c in m.corners()}
    reflected = {tuple(np.round(REFLECT @ c, 9)) for c in box.corners()}
    assert ours == reflected
    cloud = PointSet(np.array([[0.5, -0.2, 1.0], [0.6, 0.1, 0.9]]), 0.004, label="cloud")
    scene = Scene((box,), (cloud,))
    back = scene.mirrored().mirrored()
    assert back.cuboids == scene.cuboids
    np.testing.assert_array_equal(back.points[0].xyz, cloud.xyz)
    assert scene.mirrored().points[0].radius == 0.004
    np.testing.assert_array_equal(scene.mirrored().points[0].xyz, mirror_points(cloud.xyz))
    np.testing.assert_array_equal(scene.mirrored().points[0].xyz[:, 1], [0.2, -0.1])
