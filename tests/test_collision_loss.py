"""The collision term of training: zero on free plans, positive through a cuboid, and a gradient
that moves a plan out of it."""

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.learning.collision_loss import SceneCollisionLoss
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

WALL = Scene((Cuboid("wall", (0.3, 0.04, 0.3), (0.5, -0.3, 0.95)),))
FAR = Scene((Cuboid("far", (0.1, 0.1, 0.1), (0.6, 0.4, 1.3)), Cuboid("far2", (0.1, 0.1, 0.1), (0.7, 0.4, 1.3))))


def _through_wall():
    a, b = HOME.copy(), HOME.copy()
    a[2], b[2] = -0.2, 0.8  # the upper arm swings forward, through the wall
    a[0], b[0] = 1.4, 1.4
    line = np.linspace(a, b, 17)
    return torch.tensor(line[1:], dtype=torch.float32)[None], torch.tensor(a, dtype=torch.float32)[None]


def test_penetration_is_positive_through_a_cuboid_and_zero_elsewhere():
    loss = SceneCollisionLoss({0: WALL, 3: FAR})
    plan, start = _through_wall()
    checker = CollisionChecker(WALL)
    assert not checker.check_path(np.vstack([start.numpy(), plan[0].numpy()]))
    through = loss(plan, start, torch.tensor([0]))
    elsewhere = loss(plan, start, torch.tensor([3]))  # the same motion in a scene it does not touch
    assert through.shape == (1,) and float(through) > 0 and float(elsewhere) == 0.0
    both = loss(plan.repeat(2, 1, 1), start.repeat(2, 1), torch.tensor([3, 0]))
    torch.testing.assert_close(both, torch.cat([elsewhere, through]))
    with pytest.raises(InputError, match="scene_index"):
        loss(plan, start, torch.tensor([1]))  # no scene 1
    with pytest.raises(InputError, match="scene_index"):
        loss(plan, start, torch.tensor([0, 0]))
    with pytest.raises(InputError, match="plans, start"):
        loss(plan[0], start, torch.tensor([0]))
    with pytest.raises(InputError, match="spheres"):
        SceneCollisionLoss({0: WALL}, spheres="middle")


def test_certified_plans_cost_nothing():
    """A certified plan keeps the links out of the cuboids, and the inner spheres lie inside the links."""
    from nicol_drake.data import representations as rep
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings

    plan, start = _through_wall()
    checker = CollisionChecker(WALL)
    res = NumericPlanner(checker, PlannerSettings(seed=0, time_budget=5.0)).plan(start[0].numpy(), plan[0, -1].numpy())
    assert res.success and res.certified
    starts, _, targets = rep.training_samples(res.keypoints, 16)
    loss = SceneCollisionLoss({0: WALL}, samples_per_segment=4)
    got = loss(torch.tensor(targets, dtype=torch.float32), torch.tensor(starts, dtype=torch.float32),
               torch.zeros(len(starts)))
    assert float(got.max()) == 0.0


def test_the_gradient_moves_a_plan_out_of_the_wall():
    loss = SceneCollisionLoss({0: WALL})
    plan, start = _through_wall()
    plan = plan.clone().requires_grad_(True)
    opt = torch.optim.Adam([plan], lr=0.02)
    first = float(loss(plan, start, torch.tensor([0])).detach())
    for _ in range(40):
        value = loss(plan, start, torch.tensor([0])).sum()
        opt.zero_grad()
        value.backward()
        opt.step()
    assert float(loss(plan, start, torch.tensor([0]))) < 0.2 * first


def test_the_training_loss_takes_the_term():
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel
    from nicol_drake.learning.train import TrainConfig, train

    torch.manual_seed(0)
    model = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)).train()
    plan, start = _through_wall()
    start, target = start.repeat(4, 1), plan.repeat(4, 1, 1)
    goal = target[:, -1]
    seen = []

    def term(plans, start, index):  # a stand-in: 0.5 per sample
        seen.append((plans.shape, start.shape, index.tolist(), plans.detach()))
        return 0.5 + 0.0 * plans.sum(dim=(1, 2))

    g = lambda: torch.Generator().manual_seed(1)  # noqa: E731
    plain = model.compute_loss(start, goal, target, generator=g())
    off = model.compute_loss(start, goal, target, generator=g(), collision=term, scene_index=torch.arange(4),
                             collision_weight=0.0)
    on = model.compute_loss(start, goal, target, generator=g(), collision=term, scene_index=torch.arange(4),
                            collision_weight=3.0, collision_samples=2)
    t = torch.randint(0, model.config.num_train_timesteps, (4,), generator=g())[:2]  # the loss's own draw
    abar = model.scheduler.alphas_cumprod[t]
    assert float(off.detach()) == float(plain.detach()) and len(seen) == 1
    torch.testing.assert_close(on - plain, 3.0 * (0.5 * abar).mean())
    shape, start_shape, index, plans = seen[0]
    assert shape == (2, 16, 8) and start_shape == (2, 8) and index == [0, 1]
    lower, upper = model.normalizer.unnormalize(-torch.ones(8)), model.normalizer.unnormalize(torch.ones(8))
    assert bool(((plans >= lower - 1e-5) & (plans <= upper + 1e-5)).all())  # the clipped estimate, in radians
    real = SceneCollisionLoss({0: WALL})
    on = model.compute_loss(start, goal, target, generator=g(), collision=real, scene_index=torch.zeros(4),
                            collision_weight=100.0)
    with pytest.raises(InputError, match="scene_index"):
        model.compute_loss(start, goal, target, collision=real, collision_weight=1.0)
    for bad in ({"collision_weight": -1.0}, {"collision_margin": float("nan")}, {"collision_samples": 0}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            TrainConfig(**bad)
    with pytest.raises(ConfigError, match="collision_weight"):
        train(model.config, TrainConfig(collision_weight=1.0, steps=1), [{}], None, "/nonexistent", "")


_LOSS = None


@settings(max_examples=25, deadline=None)
@given(q=st.lists(st.floats(-6.0, 6.0, allow_nan=False, width=32), min_size=8 * 17, max_size=8 * 17),
       scene=st.sampled_from([0, 3]))
def test_any_plan_gets_a_finite_non_negative_cost(q, scene):
    global _LOSS
    if _LOSS is None:
        _LOSS = SceneCollisionLoss({0: WALL, 3: FAR}, samples_per_segment=2)
    x = torch.tensor(q, dtype=torch.float32).reshape(1, 17, 8)
    value = _LOSS(x[:, 1:], x[:, 0], torch.tensor([scene]))
    assert value.shape == (1,) and bool(torch.isfinite(value).all()) and float(value) >= 0.0
