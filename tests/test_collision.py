import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.collision import CollisionChecker, home_is_free, interpolate_path, path_length
from nicol_drake.errors import InputError
from nicol_drake.robot import ARM_LOWER, ARM_UPPER, HOME, build_robot_diagram
from nicol_drake.scene import Cuboid, Scene


def test_home_is_free(checker):
    checker.set_scene(None)
    assert checker.check_config(HOME)
    assert checker.clearance(HOME) > 0


def test_palm_into_table_collides(checker):
    checker.set_scene(None)
    # joint 1 lowers the stretched arm: at 1.2 rad the palm is 16 cm above the table, at 0.8 in it
    q = HOME.copy()
    q[0] = 1.2
    assert checker.check_config(q)
    q[0] = 0.8
    assert not checker.check_config(q)
    assert ("plate_link", "r_palm") in checker.colliding_pairs(q)


def test_palm_into_cuboid_collides(checker):
    model = build_robot_diagram()
    p = model.forward_kinematics(HOME, "r_palm").translation()
    scene = Scene((Cuboid("target", (0.08, 0.08, 0.08), tuple(p)),))
    checker.set_scene(scene)
    try:
        assert not checker.check_config(HOME)
        assert checker.clearance(HOME) < 0
    finally:
        checker.set_scene(None)
    assert checker.check_config(HOME)


def test_batched_equals_single(checker, rng):
    scene = Scene((Cuboid("a", (0.2, 0.3, 0.3), (0.5, -0.4, 0.95)), Cuboid("b", (0.1, 0.1, 0.4), (0.4, 0.1, 1.0))))
    checker.set_scene(scene)
    try:
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(1000, 8))
        batched = checker.check_configs(Q)
        single = np.array([checker.check_config(q) for q in Q])
        np.testing.assert_array_equal(batched, single)
        assert 0 < batched.mean() < 1
    finally:
        checker.set_scene(None)


def test_scene_built_into_diagram_agrees_with_added_shapes(rng):
    scene = Scene((Cuboid("a", (0.3, 0.3, 0.3), (0.5, -0.4, 0.95), (0, 0, 0.4)),))
    baked = CollisionChecker(scene)
    from pydrake.planning import SceneGraphCollisionChecker

    model = build_robot_diagram(scene)
    reference = SceneGraphCollisionChecker(model=model.diagram, robot_model_instances=[model.instance],
                                           edge_step_size=0.05)
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(300, 8))
    np.testing.assert_array_equal(baked.check_configs(Q),
                                  np.array([bool(reference.CheckConfigCollisionFree(q)) for q in Q]))


def test_scene_slots_answer_as_cuboids_built_into_the_diagram(rng):
    """A checker moves its pool of box slots from scene to scene; Drake then answers, in every
    context, as a model with the cuboids built in (collision-free verdicts and clearances)."""
    from nicol_drake.scene import sample_scene

    checker = CollisionChecker(threads=2, tier="drake")  # Drake answers every query
    many = Scene(tuple(Cuboid(f"c{k}", (0.06, 0.06, 0.06), (0.35 + 0.06 * (k % 5), -0.5 + 0.12 * (k // 5), 1.0),
                              (0, 0, 0.1 * k)) for k in range(11)))
    scenes = [sample_scene(rng, is_valid=home_is_free), Scene((Cuboid("a", (0.3, 0.3, 0.3), (0.5, -0.4, 0.95), (0, 0, 0.4)),)), None,
              many, sample_scene(rng, is_valid=home_is_free)]
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(120, 8))
    for scene in scenes + scenes[:2]:
        checker.set_scene(scene)
        want = CollisionChecker(scene, threads=1, tier="drake")
        want.REBUILD_ABOVE = -1  # the cuboids in the plant itself
        want.set_scene(None), want.set_scene(scene)
        assert want._plant_scene is scene or scene is None
        np.testing.assert_array_equal(checker.check_configs(Q), want.check_configs(Q))
        for q in Q[:12]:
            assert checker.clearance(q) == pytest.approx(want.clearance(q), abs=1e-9)
        used = len(scene.cuboids) if scene is not None else 0
        assert len(checker._slots) >= max(used, 8) and sum(s is not None for s in checker._slot_shapes) == used
    assert len(checker._slots) == 16  # grown once, for the scene of 11


def test_out_of_limits_is_invalid(checker):
    q = HOME.copy()
    q[0] = ARM_UPPER[0] + 0.1
    assert not checker.check_config(q)
    assert not checker.check_configs(q[None])[0]


def test_paths(checker):
    checker.set_scene(None)
    a, b = HOME.copy(), HOME.copy()
    b[0] = 0.8  # into the table
    assert checker.check_path([HOME, HOME + 0.05])
    assert not checker.check_path([a, b])
    res = checker.check_paths([[HOME, HOME + 0.05], [a, b]])
    assert res.tolist() == [True, False]
    assert checker.first_invalid([a, b]) > 0
    assert checker.check_edges([HOME, a], [HOME + 0.05, b]).tolist() == [True, False]


def test_coarse_to_fine_path_check_is_exact(checker, rng):
    scene = Scene((Cuboid("a", (0.2, 0.3, 0.3), (0.5, -0.4, 0.95)), Cuboid("b", (0.1, 0.1, 0.4), (0.4, 0.1, 1.0))))
    checker.set_scene(scene)
    try:
        paths = [rng.uniform(ARM_LOWER, ARM_UPPER, size=(int(rng.integers(2, 5)), 8)) * 0.5 for _ in range(60)]
        paths += [[HOME, HOME + 0.05], [HOME]]
        all_at_once = checker.check_paths_sampled(paths, 0.05, strides=(1,))
        before = checker.num_checks
        progressive = checker.check_paths_sampled(paths, 0.05)
        progressive_checks = checker.num_checks - before
        np.testing.assert_array_equal(progressive, all_at_once)
        assert 0 < all_at_once.mean() < 1
        assert progressive_checks < sum(len(interpolate_path(p, 0.05)) for p in paths)
        with pytest.raises(InputError, match="strides"):
            checker.check_paths_sampled(paths, 0.05, strides=(4, 2))
    finally:
        checker.set_scene(None)


def test_interpolation_spacing():
    path = np.array([np.zeros(8), np.full(8, 0.3), np.full(8, 0.3)])
    dense = interpolate_path(path, 0.05)
    steps = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    assert steps.max() <= 0.05 + 1e-12
    np.testing.assert_allclose(dense[0], path[0])
    np.testing.assert_allclose(dense[-1], path[-1])
    assert path_length(dense) == pytest.approx(path_length(path))
    with pytest.raises(InputError, match="step"):
        interpolate_path(path, 0.0)
    with pytest.raises(InputError, match="path"):
        interpolate_path(np.zeros((3, 7)))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 6), min_size=1, max_size=5), st.integers(0, 2 ** 31 - 1),
       st.floats(0.01, 0.5))
def test_stacked_interpolation_equals_one_path_at_a_time(lengths, seed, step):
    """The screen's stacked interpolation gives the samples interpolate_path gives each path, in
    order, with repeated vertices and one-vertex paths among them."""
    from nicol_drake.collision import interpolate_path
    from nicol_drake.collision.paths import interpolate_stacked

    rng = np.random.default_rng(seed)
    paths = []
    for k in lengths:
        p = rng.uniform(-1, 1, (k, 8))
        if k > 2:
            p[1] = p[0]  # a repeated vertex
        paths.append(p)
    samples, offsets = interpolate_stacked(paths, step)
    expected = [interpolate_path(p, step) for p in paths]
    assert offsets.tolist() == np.concatenate([[0], np.cumsum([len(e) for e in expected])]).tolist()
    np.testing.assert_allclose(samples, np.vstack(expected), atol=1e-12, rtol=0)


def test_building_a_checker_prints_no_drake_info_line():
    code = "from nicol_drake.collision import CollisionChecker; CollisionChecker(); CollisionChecker(threads=1)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Allocating contexts" not in out.stderr + out.stdout
