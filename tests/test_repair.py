"""Test-time repair moves a colliding candidate to a certified free one."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.collision import CollisionChecker
from nicol_drake.learning.sphere_cost import SphereCost
from nicol_drake.planning.repair import RepairSettings, repair
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

WALL = Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),))
WALL_GOAL = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


def test_the_torch_sphere_kinematics_match_the_sphere_model():
    checker = CollisionChecker(WALL)
    cost = SphereCost(checker.spheres)
    _, centres, _ = checker.spheres.model.world_spheres(WALL_GOAL)
    got = cost.sphere_centres(torch.tensor(WALL_GOAL[None], dtype=torch.float32))[0].numpy()
    np.testing.assert_allclose(got, centres, atol=1e-5)


def test_repair_moves_a_colliding_candidate_to_a_certified_one():
    checker = CollisionChecker(WALL)
    candidate = np.array([HOME, (HOME + WALL_GOAL) / 2, WALL_GOAL])
    assert checker.certify_path(candidate).status == "collision"
    (repaired,) = repair(checker.spheres, [candidate], RepairSettings(steps=20))
    np.testing.assert_array_equal(repaired[0], HOME)
    np.testing.assert_array_equal(repaired[-1], WALL_GOAL)
    assert checker.certify_path(repaired).certified
    assert repair(checker.spheres, [candidate], RepairSettings(steps=0))[0].tolist() == candidate.tolist()


def test_candidates_repaired_together_move_as_they_would_alone():
    """One batched repair of several candidates equals repairing each alone (to float rounding):
    keypoint counts differ, a two-point candidate gets its midpoint, the ends stay."""
    checker = CollisionChecker(WALL)
    rng = np.random.default_rng(4)
    a = np.array([HOME, (HOME + WALL_GOAL) / 2, WALL_GOAL])
    b = np.vstack([HOME, HOME + (WALL_GOAL - HOME) * np.array([[0.3], [0.6]]) + rng.normal(0, 0.05, (2, 8)), WALL_GOAL])
    c = np.array([HOME, WALL_GOAL])
    settings = RepairSettings(steps=20)
    together = repair(checker.spheres, [a, b, c], settings)
    for cand, got in zip((a, b, c), together):
        (alone,) = repair(checker.spheres, [cand], settings)
        assert got.shape == alone.shape
        np.testing.assert_allclose(got, alone, atol=1e-4, rtol=0)
        np.testing.assert_array_equal(got[0], cand[0])
        np.testing.assert_array_equal(got[-1], cand[-1])
    assert len(together[2]) == 3 and not np.allclose(together[0], a)


def test_the_cost_over_near_pairs_equals_the_cost_over_all_pairs():
    """With a cutoff beyond every distance the near pairs are all the checked pairs and their cost
    is the dense cost; with a tight one, the pairs left out are the ones too far to penetrate."""
    checker = CollisionChecker(WALL)
    cost = SphereCost(checker.spheres)
    rng = np.random.default_rng(2)
    Q = torch.tensor(np.vstack([WALL_GOAL, HOME, WALL_GOAL + rng.normal(0, 0.3, (6, 8))]), dtype=torch.float32)
    dense = cost.penetration(Q, 0.02).sum()
    assert dense > 0
    everything = cost.near_pairs(Q, 100.0)
    assert len(everything[0]) == int(cost.mask.sum()) * len(Q)
    torch.testing.assert_close(cost.pair_penetration(Q, everything, 0.02), dense, rtol=1e-5, atol=1e-6)
    near = cost.near_pairs(Q, 0.02)
    assert 0 < len(near[0]) < len(everything[0])
    torch.testing.assert_close(cost.pair_penetration(Q, near, 0.02), dense, rtol=1e-5, atol=1e-6)


def test_sphere_cost_needs_a_tier_or_a_model():
    from nicol_drake.collision.spheres import SphereModel
    from nicol_drake.errors import InputError

    checker = CollisionChecker(WALL)
    with pytest.raises(InputError, match="sphere tier or a sphere model"):
        SphereCost()
    with pytest.raises(InputError, match="sphere tier or a sphere model"):
        SphereCost(checker.spheres, model=SphereModel.load())
    with pytest.raises(InputError, match="spheres"):
        SphereCost(model=SphereModel.load(), spheres="middle")
    inner = SphereCost(model=SphereModel.load(), spheres="inner")
    assert inner.radius.shape[0] == len(SphereModel.load().inner_radius) and not hasattr(inner, "R")
