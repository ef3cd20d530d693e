import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker, home_is_free
from nicol_drake.errors import ConfigError
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.robot.ik import HAND_FRAME, SideGraspConfig, SideGraspSampler
from nicol_drake.scene import sample_scene


def test_side_grasp_solutions_meet_tolerances(rng):
    scene = sample_scene(np.random.default_rng(1), is_valid=home_is_free)
    checker = CollisionChecker(scene)
    sampler = SideGraspSampler(checker)
    sols = sampler.sample(rng, 10)
    for s in sols:
        X = checker.model.forward_kinematics(s.q, HAND_FRAME)
        assert np.linalg.norm(X.translation() - s.target) <= 1e-3
        angle = X.rotation().multiply(sampler.R_WH.inverse()).ToAngleAxis().angle()
        assert angle <= 0.01
        assert np.all(s.q >= ARM_LOWER) and np.all(s.q <= ARM_UPPER)
        assert checker.check_config(s.q)
    # consistent, not scattered: solutions stay near the nominal posture's branch
    Q = np.array([s.q for s in sols])
    assert np.all(Q[:, 0] > 0.5)


def test_config_validation():
    with pytest.raises(ConfigError, match="unknown key"):
        SideGraspConfig.from_dict({"tolerance": 1})
    with pytest.raises(ConfigError, match="position_tolerance"):
        SideGraspConfig(position_tolerance=0)
