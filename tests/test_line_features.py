"""The query's straight line as a model condition (nicol_drake.collision.line_features, ModelConfig.line_points):
the features, the model, growing one from a start/goal model, the dataset and the planner."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.collision.line_features import FD_STEP, feature_dim, line_features
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

WALL = Scene((Cuboid("wall", (0.3, 0.04, 0.3), (0.5, -0.3, 0.95)),))


@pytest.fixture(scope="module")
def wall():
    from nicol_drake.collision.spheres import SphereTier

    tier = SphereTier(threads=1)
    tier.set_scene(WALL)
    a, b = HOME.copy(), HOME.copy()
    a[0] = b[0] = 1.4
    a[2], b[2] = -0.2, 0.8  # the upper arm swings through the wall
    return tier, a, b


def test_features_say_which_body_is_blocked_and_which_way_is_out(wall):
    tier, a, b = wall
    f = line_features(tier, a[None], b[None], 5, 0.1)
    assert f.shape == (1, feature_dim(5)) == (1, 5 * 8 * 9) and f.dtype == np.float32
    per = f.reshape(5, 8, 9)
    prox = per[..., 0]
    assert (prox >= 0).all() and prox.max() > 1.0  # some body's spheres penetrate the wall on the way
    assert prox[0].max() < prox.max() and prox[-1].max() < prox.max()  # the ends are free
    k, body = np.unravel_index(np.argmax(prox), prox.shape)
    q = a + np.linspace(0, 1, 5)[k] * (b - a)
    d = lambda x: tier.body_clearance(x[None], np.full((1, 8), 0.1))[0, body]  # noqa: E731
    out = per[k, body, 1:]  # -dd/dq: minus it is the way out
    assert np.linalg.norm(out) > 0
    step = -0.05 * out / np.linalg.norm(out)
    assert d(q + step) > d(q)
    # far from everything: the proximity and its gradient are zero
    far = np.where(prox == 0)
    assert (per[far][:, 1:] == 0).all()
    # the gradient is a forward difference of the capped clearance
    j = int(np.argmax(np.abs(out)))
    e = np.zeros(8)
    e[j] = FD_STEP
    assert out[j] == pytest.approx(-(d(q + e) - d(q)) / FD_STEP, rel=1e-4, abs=1e-4)
    # every number as defined
    Q = a + np.linspace(0, 1, 5)[:, None] * (b - a)
    caps = np.full((5, 8), 0.1)
    d0 = tier.body_clearance(Q, caps)
    assert (d0 < 0.1).any() and (d0 >= 0.1).any()  # near and clear bodies on this line
    want = np.zeros((5, 8, 9))
    want[..., 0] = (0.1 - np.minimum(d0, 0.1)) / 0.1
    for j in range(8):
        e = np.zeros(8)
        e[j] = FD_STEP
        want[..., 1 + j] = np.where(d0 < 0.1, -(tier.body_clearance(Q + e, caps) - d0) / FD_STEP, 0.0)
    np.testing.assert_allclose(per, want, rtol=1e-5, atol=1e-6)


def test_bad_inputs_are_named(wall):
    tier, a, b = wall
    for starts, goals, match in ((np.zeros((2, 7)), np.zeros((2, 7)), "starts, goals"),
                                 (np.zeros((2, 8)), np.zeros((3, 8)), "starts, goals"),
                                 (np.full((1, 8), np.nan), np.zeros((1, 8)), "NaN")):
        with pytest.raises(InputError, match=match):
            line_features(tier, starts, goals, 4, 0.1)
    for points in (1, 0, 2.5, True):
        with pytest.raises(InputError, match="points"):
            line_features(tier, a[None], b[None], points, 0.1)
    for cap in (0, -1, float("inf")):
        with pytest.raises(InputError, match="cap"):
            line_features(tier, a[None], b[None], 4, cap)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3), min_size=16, max_size=16), st.integers(2, 6))
def test_any_finite_query_gives_finite_features(wall, values, points):
    tier, _, _ = wall
    q = np.array(values).reshape(2, 8)
    f = line_features(tier, q[:1], q[1:], points, 0.1)
    assert f.shape == (1, feature_dim(points)) and np.isfinite(f).all()


def test_model_config_line_fields():
    from nicol_drake.learning.config import ModelConfig

    off = ModelConfig()
    assert off.line_feature_dim == 0 and "line_points" not in off.to_dict()
    on = ModelConfig(line_points=4)
    assert on.global_cond_dim == off.global_cond_dim + on.line_embed_dim and on.line_feature_dim == 288
    assert ModelConfig.from_dict(on.to_dict()) == on
    for key, bad in (("line_points", 1), ("line_points", -2), ("line_points", "4"), ("line_points", True),
                     ("line_cap", 0.0), ("line_cap", float("nan")), ("line_embed_dim", 0)):
        with pytest.raises(ConfigError, match=key):
            ModelConfig(**{key: bad})


def _tiny(**kw):
    from nicol_drake.learning.config import ModelConfig

    return ModelConfig(down_dims=(16, 32), step_embed_dim=16, **kw)


def test_a_line_model_trains_samples_and_round_trips(tmp_path):
    torch = pytest.importorskip("torch")
    from nicol_drake.learning.checkpoint import load_checkpoint, save_checkpoint
    from nicol_drake.learning.model import KeypointDiffusionModel

    torch.manual_seed(0)
    model = KeypointDiffusionModel(_tiny(line_points=3))
    start, goal = torch.rand(4, 8), torch.rand(4, 8)
    lines = torch.rand(4, model.config.line_feature_dim)
    loss = model.compute_loss(start, goal, torch.rand(4, 16, 8), line_features=lines)
    loss.backward()
    assert model.line_encoder[0].weight.grad.abs().sum() > 0  # trained with the model
    model.eval()
    g = torch.Generator().manual_seed(0)
    plans = model.sample(start, goal, steps=2, generator=g, line_features=lines)
    assert plans.shape == (4, 16, 8)
    other = model.sample(start, goal, steps=2, generator=torch.Generator().manual_seed(0),
                         line_features=torch.rand(4, model.config.line_feature_dim))
    assert not torch.allclose(plans, other)  # the features reach the plans
    with pytest.raises(InputError, match="line_features: required"):
        model.sample(start, goal, steps=2)
    with pytest.raises(InputError, match="line_features"):
        model.sample(start, goal, steps=2, line_features=torch.rand(4, 5))
    with pytest.raises(InputError, match="line_features: given"):
        KeypointDiffusionModel(_tiny()).sample(start, goal, steps=2, line_features=lines)
    save_checkpoint(model, tmp_path / "ckpt")
    again = load_checkpoint(tmp_path / "ckpt")  # verifies the reference sample, made with fixed features
    assert again.config.line_points == 3
    torch.testing.assert_close(again.sample(start, goal, steps=2, generator=torch.Generator().manual_seed(0),
                                            line_features=lines), plans)


def test_a_line_model_grown_from_a_start_goal_model_starts_as_it(tmp_path):
    torch = pytest.importorskip("torch")
    from nicol_drake.learning.model import KeypointDiffusionModel
    from nicol_drake.learning.train import TrainConfig, _init_weights, grow_scene_model, train

    torch.manual_seed(0)
    source = KeypointDiffusionModel(_tiny()).eval()
    for p in source.parameters():
        p.data.normal_(0, 0.2)
    grown = KeypointDiffusionModel(_tiny(line_points=3)).eval()
    grow_scene_model(grown, source)
    x, t = torch.randn(5, 16, 8), torch.randint(0, 100, (5,))
    start, goal = torch.rand(5, 8), torch.rand(5, 8)
    with torch.no_grad():
        want = source.unet(x, t, source.global_condition(start, goal))
        for lines in (torch.rand(5, 216), 10 * torch.randn(5, 216)):
            got = grown.unet(x, t, grown.global_condition(start, goal, line_features=lines))
            torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)
    with pytest.raises(ConfigError, match="start/goal source"):
        grow_scene_model(source, grown)
    # through train's init: a start/goal checkpoint grows; another line setting does not
    from torch.utils.data import Dataset

    class Lines(Dataset):
        def __len__(self):
            return 8

        def __getitem__(self, i):
            g = torch.Generator().manual_seed(i)
            return {"start": torch.rand(8, generator=g), "goal": torch.rand(8, generator=g),
                    "target": torch.rand(16, 8, generator=g), "line_features": torch.rand(216, generator=g)}

    quick = TrainConfig(steps=2, batch_size=4, warmup_steps=1, checkpoint_every=2, eval_every=0, device="cpu")
    base = train(_tiny(), quick, [{k: v for k, v in Lines()[i].items() if k != "line_features"} for i in range(8)],
                 None, tmp_path / "base", "base")
    run = train(_tiny(line_points=3), quick, Lines(), None, tmp_path / "line", "line", init_from=base.final_dir)
    assert run.end_step == 2
    model = KeypointDiffusionModel(_tiny(line_points=3))
    assert _init_weights(model, model.config, base.final_dir)["grown"]
    other = KeypointDiffusionModel(_tiny(line_points=4))
    with pytest.raises(ConfigError, match="line_points"):
        _init_weights(other, other.config, tmp_path / "line" / "final")


def test_the_dataset_gives_each_sample_its_features(tmp_path):
    """Each training sample's features are those of its start, goal and scene; the distillation
    of a line teacher computes them for its pool (and the grasp pairs' in the robot-only scene)."""
    torch = pytest.importorskip("torch")
    from nicol_drake.cli.distill import run_distill
    from nicol_drake.collision.spheres import SphereTier
    from nicol_drake.data.dataset import PlanDataset
    from nicol_drake.data.generate import DatasetConfig, generate_dataset
    from nicol_drake.learning.checkpoint import load_checkpoint, save_checkpoint
    from nicol_drake.learning.model import KeypointDiffusionModel

    out = tmp_path / "d"
    generate_dataset(DatasetConfig(scenes=2, plans_per_scene=2, scenes_per_shard=1, seed=3, restarts=1,
                                   test_fraction=0.0, val_fraction=0.0, mix="blocked"), out, workers=0, progress=False)
    ds = PlanDataset(out, "train", line_points=3, line_cap=0.1)
    assert len(ds) >= 4 and "line_features" not in PlanDataset(out, "train")[0]
    tier = SphereTier(threads=1)
    for i in range(len(ds)):
        item = ds[i]
        tier.set_scene(ds.scenes[int(ds.scene_index[i])])
        want = line_features(tier, ds.start[i][None], ds.goal[i][None], 3, 0.1)[0]
        np.testing.assert_allclose(item["line_features"].numpy(), want, atol=1e-6)
    picked = [len(ds) - 1, 0]
    np.testing.assert_allclose(ds.line_features_of(picked, 3, 0.1), ds.line_features[picked], atol=1e-6)
    torch.manual_seed(0)
    save_checkpoint(KeypointDiffusionModel(_tiny(line_points=3)).eval(), tmp_path / "teacher")
    summary = run_distill(str(tmp_path / "teacher"), out, tmp_path / "student",
                          {"pool": 16, "steps": 2, "batch_size": 8, "warmup_steps": 1}, grasp_pairs=4)
    assert summary["final_loss"] >= 0 and load_checkpoint(tmp_path / "student").config.line_points == 3


def test_the_planner_gives_a_line_model_its_queries_features():
    torch = pytest.importorskip("torch")
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.learning.model import KeypointDiffusionModel
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    torch.manual_seed(0)
    model = KeypointDiffusionModel(_tiny(line_points=3)).eval()
    seen = []
    sample = model.sample

    def spy(*args, **kw):
        seen.append(kw["line_features"])
        return sample(*args, **kw)

    model.sample = spy
    a, b = HOME.copy(), HOME.copy()
    a[0] = b[0] = 1.4
    a[2], b[2] = -0.2, 0.8
    for tier, padding in (("two-tier", 0.0), ("drake", 0.0), ("two-tier", 0.02)):
        checker = CollisionChecker(WALL, threads=1, tier=tier, padding=padding)
        res = DiffusionPlanner(model, checker, DiffusionSettings(batch_size=4, steps=2, max_rounds=1, student=None,
                                                                 retreat=0.0, repair_steps=0, attempts=1)).plan(a, b)
        assert res.status in ("success", "no_plan_found")
        want = line_features(_tier(), a[None], b[None], 3, 0.1)  # a padded checker's too: the unpadded spheres'
        np.testing.assert_allclose(seen[-1].numpy(), np.repeat(want, 4, axis=0), atol=1e-6)
    with pytest.raises(ConfigError, match="student"):
        DiffusionPlanner(model, checker, DiffusionSettings(student="keypoints_families_1step"))


def _tier():
    from nicol_drake.collision.spheres import SphereTier

    tier = SphereTier(threads=1)
    tier.set_scene(WALL)
    return tier
