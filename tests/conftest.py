import numpy as np
import pytest


@pytest.fixture(scope="session")
def checker():
    from nicol_drake.collision import CollisionChecker

    return CollisionChecker()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
