"""Tests of nicol_drake.learning: shapes, the diffusion maths, checkpoints, training and resume.

Models are tiny (down_dims (16, 32), 64-point clouds) so that the file runs in seconds on 2 cores.
"""

from __future__ import annotations

import csv
import json
import math
import os
import socket

import numpy as np
import pytest
import torch

from nicol_drake.errors import ConfigError, FormatError, InputError
from nicol_drake.learning.checkpoint import load_checkpoint, resolve_checkpoint, save_checkpoint
from nicol_drake.learning.config import ModelConfig
from nicol_drake.learning.ema import EMAModel
from nicol_drake.learning.model import KeypointDiffusionModel
from nicol_drake.learning.normalizer import JointNormalizer
from nicol_drake.learning.pointnet import PointCloudAutoencoder, PointNetEncoder, chamfer_distance
from nicol_drake.learning.schedulers import NoiseSchedule
from nicol_drake.learning.train import TrainConfig, latest_checkpoint, read_log, train
from nicol_drake.learning.unet1d import ConditionalUnet1D
from nicol_drake.robot import ARM_LOWER, ARM_UPPER

torch.set_num_threads(2)

NUM_POINTS = 64


def tiny_config(**overrides) -> ModelConfig:
    values = dict(down_dims=(16, 32), step_embed_dim=32, point_cloud_embed_dim=32, num_points=NUM_POINTS)
    values.update(overrides)
    return ModelConfig(**values)


def random_configs(n: int, generator: torch.Generator) -> torch.Tensor:
    lower, upper = torch.tensor(ARM_LOWER, dtype=torch.float32), torch.tensor(ARM_UPPER, dtype=torch.float32)
    return lower + (upper - lower) * torch.rand(n, 8, generator=generator)


class InterpolationDataset(torch.utils.data.Dataset):
    """Plans that interpolate linearly from start to goal in 16 steps (optionally with clouds)."""

    def __init__(self, n: int, seed: int = 0, *, point_clouds: bool = False, fixed: bool = False):
        g = torch.Generator().manual_seed(seed)
        self.start = random_configs(1 if fixed else n, g).expand(n, 8).clone()
        self.goal = random_configs(1 if fixed else n, g).expand(n, 8).clone()
        s = torch.linspace(0.0, 1.0, 16)[None, :, None]
        self.target = self.start[:, None] * (1 - s) + self.goal[:, None] * s
        self.clouds = torch.rand(n, NUM_POINTS, 3, generator=g) if point_clouds else None

    def __len__(self):
        return len(self.start)

    def __getitem__(self, i):
        item = {"start": self.start[i], "goal": self.goal[i], "target": self.target[i],
                "scene_index": torch.tensor(i)}  # extra keys (as in nicol_drake.data) are ignored
        if self.clouds is not None:
            item["point_cloud"] = self.clouds[i]
        return item


def quick_train_config(**overrides) -> TrainConfig:
    values = dict(lr=1e-3, batch_size=16, steps=10, warmup_steps=2, checkpoint_every=5, eval_every=0,
                  log_every=1, seed=0, device="cpu")
    values.update(overrides)
    return TrainConfig(**values)


# -- building blocks --------------------------------------------------------------------------------
def test_unet_output_shape_matches_input():
    unet = ConditionalUnet1D(8, 16, step_embed_dim=32, down_dims=(16, 32, 64))
    x = torch.randn(3, 16, 8)
    out = unet(x, torch.tensor([0, 5, 99]), torch.randn(3, 16))
    assert out.shape == (3, 16, 8)
    assert unet(x, 7, torch.randn(3, 16)).shape == (3, 16, 8)  # a scalar step broadcasts


def test_unet_depends_on_condition_and_step():
    torch.manual_seed(0)
    unet = ConditionalUnet1D(8, 16, step_embed_dim=32, down_dims=(16, 32))
    x, cond = torch.randn(2, 16, 8), torch.randn(2, 16)
    base = unet(x, torch.tensor([3, 3]), cond)
    assert not torch.allclose(base, unet(x, torch.tensor([3, 3]), cond + 1.0))
    assert not torch.allclose(base, unet(x, torch.tensor([50, 50]), cond))


def test_pointnet_encoder_shape_and_permutation_invariance():
    torch.manual_seed(0)
    encoder = PointNetEncoder(32)
    cloud = torch.rand(2, NUM_POINTS, 3)
    embedding = encoder(cloud)
    assert embedding.shape == (2, 32)
    permuted = cloud[:, torch.randperm(NUM_POINTS)]
    torch.testing.assert_close(encoder(permuted), embedding)
    with pytest.raises(InputError, match="point_cloud"):
        encoder(torch.rand(2, NUM_POINTS, 2))


def test_normalizer_maps_limits_to_unit_range_and_back():
    normalizer = JointNormalizer.from_limits()
    lower = torch.tensor(ARM_LOWER, dtype=torch.float32)
    upper = torch.tensor(ARM_UPPER, dtype=torch.float32)
    torch.testing.assert_close(normalizer.normalize(lower), -torch.ones(8))
    torch.testing.assert_close(normalizer.normalize(upper), torch.ones(8))
    q = random_configs(5, torch.Generator().manual_seed(1))
    torch.testing.assert_close(normalizer.unnormalize(normalizer.normalize(q)), q)
    assert set(dict(normalizer.state_dict())) == {"lower", "upper"}


def test_normalizer_from_data_uses_min_max_and_widens_constant_joints():
    data = torch.zeros(10, 16, 8)
    data[..., 0] = torch.linspace(-2.0, 3.0, 10)[:, None]
    normalizer = JointNormalizer.from_data(data, min_range=0.2)
    assert normalizer.kind == "data"
    assert normalizer.lower[0] == pytest.approx(-2.0) and normalizer.upper[0] == pytest.approx(3.0)
    assert normalizer.lower[1] == pytest.approx(-0.1) and normalizer.upper[1] == pytest.approx(0.1)
    assert torch.isfinite(normalizer.normalize(data)).all()


def test_noise_schedule_squared_cosine():
    schedule = NoiseSchedule(100, "squaredcos_cap_v2")
    assert schedule.betas.shape == (100,)
    assert float(schedule.betas.max()) <= 0.999 + 1e-6
    assert torch.all(schedule.alphas_cumprod[1:] < schedule.alphas_cumprod[:-1])
    assert schedule.timesteps(10) == [99, 89, 79, 69, 59, 49, 39, 29, 19, 9, -1]
    assert schedule.timesteps() == list(range(99, -1, -1)) + [-1]
    x0, noise = torch.randn(4, 16, 8), torch.randn(4, 16, 8)
    t = torch.tensor([0, 10, 50, 99])
    abar = schedule.alphas_cumprod[t].reshape(-1, 1, 1)
    torch.testing.assert_close(schedule.add_noise(x0, noise, t), abar.sqrt() * x0 + (1 - abar).sqrt() * noise)
    with pytest.raises(InputError, match="steps"):
        schedule.timesteps(0)


@pytest.mark.parametrize("sampler", ["ddim", "ddpm"])
def test_reverse_steps_recover_the_clean_sample_from_an_oracle(sampler):
    """With the exact noise as the network output, both samplers land on the clean sample."""
    schedule = NoiseSchedule(100, "squaredcos_cap_v2", clip_sample=False)
    generator = torch.Generator().manual_seed(0)
    x0 = torch.rand(2, 16, 8, generator=generator) * 2 - 1
    x = torch.randn(2, 16, 8, generator=generator)
    steps = schedule.timesteps(10 if sampler == "ddim" else None)
    for t, t_prev in zip(steps[:-1], steps[1:]):
        abar = schedule.alphas_cumprod[t]
        oracle_eps = (x - abar.sqrt() * x0) / (1 - abar).sqrt()
        if sampler == "ddim":
            x = schedule.ddim_step(oracle_eps, t, t_prev, x)
        else:
            x = schedule.ddpm_step(oracle_eps, t, t_prev, x, generator=generator)
    torch.testing.assert_close(x, x0, atol=1e-4, rtol=1e-4)


def test_chamfer_distance_of_known_sets():
    grid = torch.stack(torch.meshgrid(*[torch.arange(4.0)] * 3, indexing="ij"), -1).reshape(1, 64, 3)
    clouds = grid.expand(2, 64, 3)
    assert chamfer_distance(clouds, clouds).item() == 0.0
    shift = torch.tensor([0.1, -0.2, 0.0])
    # every point's nearest neighbour is its own shifted copy: 0.05 each way
    assert chamfer_distance(clouds, clouds + shift).item() == pytest.approx(2 * 0.05, rel=1e-5)
    # a single far point in b: a -> b is the mean squared distance to it, b -> a its nearest grid point
    far = torch.tensor([[[10.0, 0.0, 0.0]]])
    expected = float(((grid - far) ** 2).sum(-1).mean()) + 7.0 ** 2
    assert chamfer_distance(grid, far).item() == pytest.approx(expected, rel=1e-5)


def test_chamfer_distance_chunked_matches_unchunked_and_has_gradients():
    g = torch.Generator().manual_seed(0)
    a = torch.rand(3, 100, 3, generator=g).requires_grad_(True)
    b = torch.rand(3, 70, 3, generator=g)
    reference = ((a[:, :, None] - b[:, None]) ** 2).sum(-1)
    expected = reference.min(2).values.mean(1) + reference.min(1).values.mean(1)
    chunked = chamfer_distance(a, b, reduction="none", max_elements=500)
    torch.testing.assert_close(chunked, expected)
    chunked.sum().backward()
    assert a.grad is not None and torch.isfinite(a.grad).all() and a.grad.abs().sum() > 0


def test_autoencoder_trained_briefly_beats_untrained():
    torch.manual_seed(0)
    g = torch.Generator().manual_seed(0)
    clouds = torch.rand(4, NUM_POINTS, 3, generator=g) * torch.tensor([1.0, 0.5, 0.1])
    autoencoder = PointCloudAutoencoder(32, NUM_POINTS, hidden=(64, 128))
    with torch.no_grad():
        untrained = chamfer_distance(autoencoder(clouds), clouds).item()
    optimizer = torch.optim.Adam(autoencoder.parameters(), lr=3e-3)
    for _ in range(60):
        loss = chamfer_distance(autoencoder(clouds), clouds)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
    with torch.no_grad():
        trained = chamfer_distance(autoencoder(clouds), clouds).item()
        # "chance": a random cloud of the same box against the inputs
        chance = chamfer_distance(torch.rand(4, NUM_POINTS, 3, generator=g) * torch.tensor([1.0, 0.5, 0.1]),
                                  clouds).item()
    assert trained < 0.5 * untrained
    assert trained < chance


def test_ema_moves_toward_the_weights():
    torch.manual_seed(0)
    model = torch.nn.Linear(4, 4)
    ema = EMAModel(model, max_decay=0.99)
    with torch.no_grad():
        model.weight.add_(1.0)
    ema.update(model)  # first update: decay 0, a copy
    torch.testing.assert_close(ema.averaged.weight, model.weight)
    with torch.no_grad():
        model.weight.add_(1.0)
    before = (ema.averaged.weight - model.weight).abs().max().item()
    ema.update(model)
    after = (ema.averaged.weight - model.weight).abs().max().item()
    assert 0.0 < after < before
    assert 0.0 < ema.decay() <= 0.99
    target = torch.nn.Linear(4, 4)
    ema.copy_to(target)
    torch.testing.assert_close(target.weight, ema.averaged.weight)
    state = ema.state_dict()
    other = EMAModel(torch.nn.Linear(4, 4))
    other.load_state_dict(state)
    assert other.num_updates == 2
    torch.testing.assert_close(other.averaged.weight, ema.averaged.weight)


# -- the model --------------------------------------------------------------------------------------
@pytest.mark.parametrize("use_point_cloud", [False, True])
def test_model_loss_and_sample_shapes(use_point_cloud):
    torch.manual_seed(0)
    model = KeypointDiffusionModel(tiny_config(use_point_cloud=use_point_cloud))
    g = torch.Generator().manual_seed(0)
    start, goal = random_configs(3, g), random_configs(3, g)
    cloud = torch.rand(3, NUM_POINTS, 3) if use_point_cloud else None
    loss = model.compute_loss(start, goal, torch.zeros(3, 16, 8), cloud)
    assert loss.ndim == 0 and torch.isfinite(loss)
    loss.backward()
    if use_point_cloud:  # frozen encoder: no gradients
        assert all(p.grad is None for p in model.encoder.parameters())
        assert model.global_condition(start, goal, cloud).shape == (3, 16 + 32)
    plans = model.sample(start, goal, cloud, steps=3, generator=torch.Generator().manual_seed(1))
    assert plans.shape == (3, 16, 8)
    lower, upper = torch.tensor(ARM_LOWER, dtype=torch.float32), torch.tensor(ARM_UPPER, dtype=torch.float32)
    assert torch.all(plans >= lower - 1e-5) and torch.all(plans <= upper + 1e-5)


def test_model_rejects_bad_inputs():
    model = KeypointDiffusionModel(tiny_config())
    q = torch.zeros(2, 8)
    with pytest.raises(InputError, match="goal"):
        model.sample(q, torch.zeros(2, 7))
    with pytest.raises(InputError, match="point_cloud"):
        model.sample(q, q, torch.zeros(2, NUM_POINTS, 3))
    with pytest.raises(InputError, match="sampler"):
        model.sample(q, q, sampler="euler")
    with pytest.raises(InputError, match="target"):
        model.compute_loss(q, q, torch.zeros(2, 8, 8))
    cloud_model = KeypointDiffusionModel(tiny_config(use_point_cloud=True))
    with pytest.raises(InputError, match="point_cloud"):
        cloud_model.sample(q, q)
    with pytest.raises(InputError, match="point_cloud"):
        cloud_model.sample(q, q, torch.zeros(2, NUM_POINTS + 1, 3))


@pytest.mark.parametrize("sampler,steps", [("ddim", 4), ("ddpm", None)])
def test_seeded_sampling_is_reproducible(sampler, steps):
    torch.manual_seed(0)
    model = KeypointDiffusionModel(tiny_config(num_train_timesteps=20))
    q = random_configs(2, torch.Generator().manual_seed(3))
    a = model.sample(q, q.flip(0), sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(7))
    b = model.sample(q, q.flip(0), sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(7))
    c = model.sample(q, q.flip(0), sampler=sampler, steps=steps, generator=torch.Generator().manual_seed(8))
    torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert not torch.allclose(a, c)


# -- checkpoints ------------------------------------------------------------------------------------
def test_checkpoint_round_trip_gives_identical_samples(tmp_path):
    torch.manual_seed(0)
    data = InterpolationDataset(20)
    normalizer = JointNormalizer.from_data(torch.cat([data.start, data.goal]))
    model = KeypointDiffusionModel(tiny_config(use_point_cloud=True), normalizer=normalizer)
    ema = EMAModel(model)
    ema.update(model)
    directory = save_checkpoint(model, tmp_path / "ckpt", {"dataset_manifest_hash": "abc", "command": "x"}, ema=ema)
    assert sorted(p.name for p in directory.iterdir()) == ["config.json", "model.safetensors"]
    config = json.loads((directory / "config.json").read_text())
    assert config["extra"]["dataset_manifest_hash"] == "abc"
    assert config["normalizer"]["kind"] == "data" and config["weights"] == "ema"
    assert config["schedule"]["beta_schedule"] == "squaredcos_cap_v2"

    loaded = load_checkpoint(directory)
    assert loaded.config == model.config and loaded.normalizer.kind == "data"
    torch.testing.assert_close(loaded.normalizer.lower, normalizer.lower)
    start, goal, cloud = data.start[:3], data.goal[:3], torch.rand(3, NUM_POINTS, 3)
    a = ema.averaged.sample(start, goal, cloud, generator=torch.Generator().manual_seed(5))
    b = loaded.sample(start, goal, cloud, generator=torch.Generator().manual_seed(5))
    torch.testing.assert_close(a, b, rtol=0, atol=0)

    save_checkpoint(model, directory)  # overwriting an existing checkpoint works
    assert load_checkpoint(str(directory)).config == model.config


def test_checkpoint_name_resolves_in_models_dir():
    from nicol_drake.resources import models_dir

    assert resolve_checkpoint("some_planner") == models_dir() / "checkpoints" / "some_planner"
    with pytest.raises(FormatError, match="missing"):
        load_checkpoint("no_such_checkpoint_name")


def test_corrupt_checkpoints_raise_format_error(tmp_path):
    model = KeypointDiffusionModel(tiny_config())
    good = save_checkpoint(model, tmp_path / "good")

    def copy(name):
        import shutil

        return shutil.copytree(good, tmp_path / name)

    truncated = copy("truncated")
    data = (truncated / "model.safetensors").read_bytes()
    (truncated / "model.safetensors").write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match="safetensors"):
        load_checkpoint(truncated)

    bad_json = copy("bad_json")
    (bad_json / "config.json").write_text("{not json")
    with pytest.raises(FormatError, match="not valid JSON"):
        load_checkpoint(bad_json)

    missing = copy("missing")
    (missing / "model.safetensors").unlink()
    with pytest.raises(FormatError, match="missing"):
        load_checkpoint(missing)

    from nicol_drake.learning.checkpoint import config_sha256

    def resealed(config):  # a careless tool that renews the config's own hash after an edit
        return json.dumps({**config, "config_sha256": config_sha256(config)})

    mismatched = copy("mismatched")
    config = json.loads((mismatched / "config.json").read_text())
    config["model"]["down_dims"] = [16, 64]
    (mismatched / "config.json").write_text(json.dumps(config))
    with pytest.raises(FormatError, match="config_sha256"):
        load_checkpoint(mismatched)
    (mismatched / "config.json").write_text(resealed(config))
    with pytest.raises(FormatError, match="shape"):
        load_checkpoint(mismatched)

    extra_layer = copy("extra_layer")
    config["model"]["down_dims"] = [16, 32, 64]
    (extra_layer / "config.json").write_text(resealed(config))
    with pytest.raises(FormatError, match="missing keys"):
        load_checkpoint(extra_layer)

    unknown_key = copy("unknown_key")
    config = json.loads((good / "config.json").read_text())
    config["model"]["dropout"] = 0.1
    (unknown_key / "config.json").write_text(json.dumps(config))
    with pytest.raises(FormatError, match="dropout"):
        load_checkpoint(unknown_key)


# -- configs ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("field,value", [
    ("horizon", 15), ("n_groups", 5), ("beta_schedule", "cosine"), ("prediction_type", "v"),
    ("kernel_size", 4), ("down_dims", ()), ("num_train_timesteps", 0), ("use_point_cloud", "yes"),
])
def test_model_config_errors_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field) as info:
        ModelConfig(**{field: value})
    assert repr(value) in str(info.value) or str(value) in str(info.value)


def test_config_round_trip_and_unknown_keys():
    config = tiny_config(use_point_cloud=True)
    assert ModelConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    with pytest.raises(ConfigError, match="horizn"):
        ModelConfig.from_dict({"horizn": 16})
    train_config = quick_train_config()
    assert TrainConfig.from_dict(json.loads(json.dumps(train_config.to_dict()))) == train_config
    with pytest.raises(ConfigError, match="learning_rate"):
        TrainConfig.from_dict({"learning_rate": 1e-3})
    for field, value in [("lr", 0.0), ("batch_size", 0), ("device", "tpu"), ("ema_max_decay", 1.0), ("threads", 0),
                         ("threads", True)]:
        with pytest.raises(ConfigError, match=field):
            TrainConfig(**{field: value})


# -- training ---------------------------------------------------------------------------------------
def test_the_thread_setting_is_honoured(tmp_path):
    before = torch.get_num_threads()
    try:
        train(tiny_config(), quick_train_config(steps=2, checkpoint_every=2, threads=1), InterpolationDataset(32),
              None, tmp_path / "run", "test")
        assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_fine_tuning_starts_from_the_checkpoint_weights(tmp_path):
    dataset = InterpolationDataset(32)
    base = train(tiny_config(), quick_train_config(steps=30, lr=2e-3, warmup_steps=2), dataset, None,
                 tmp_path / "base", "base")
    source = load_checkpoint(base.final_dir)
    # a learning rate of ~0 changes nothing: the run ends with the source's weights, a fresh one does not
    tuned = train(tiny_config(), quick_train_config(steps=3, lr=1e-12, warmup_steps=0), dataset, None,
                  tmp_path / "tuned", "tuned", init_from=base.final_dir)
    fresh = train(tiny_config(), quick_train_config(steps=3, lr=1e-12, warmup_steps=0), dataset, None,
                  tmp_path / "fresh", "fresh")
    weights = load_checkpoint(tuned.final_dir).state_dict()
    for name, value in source.state_dict().items():
        torch.testing.assert_close(weights[name], value, rtol=1e-4, atol=1e-6)
    other = load_checkpoint(fresh.final_dir).state_dict()
    assert any(not torch.allclose(other[k], v) for k, v in source.state_dict().items())
    record = json.loads((tuned.final_dir / "config.json").read_text())["extra"]["init_from"]
    assert record["checkpoint"] == str(base.final_dir) and record["files"]
    with pytest.raises(ConfigError, match="init_from.*kernel_size"):
        train(tiny_config(kernel_size=3), quick_train_config(steps=2), dataset, None, tmp_path / "x", "x",
              init_from=base.final_dir)


def test_a_scene_model_grown_from_a_start_goal_model_starts_as_it():
    """Every weight copied, the FiLM columns of the scene embedding zero: whatever the scene, the
    grown model's noise prediction is the start/goal model's; training can then move it."""
    from nicol_drake.learning.train import grow_scene_model

    torch.manual_seed(0)
    source = KeypointDiffusionModel(tiny_config()).eval()
    for p in source.parameters():
        p.data.normal_(0, 0.2)  # not the initial values, so copying is seen
    grown = KeypointDiffusionModel(tiny_config(use_point_cloud=True)).eval()
    grow_scene_model(grown, source)
    x, t = torch.randn(5, 16, 8), torch.randint(0, 100, (5,))
    start, goal = torch.rand(5, 8), torch.rand(5, 8)
    with torch.no_grad():
        want = source.unet(x, t, source.global_condition(start, goal))
        for emb in (torch.randn(5, 32), 10 * torch.randn(5, 32), torch.zeros(5, 32)):
            got = grown.unet(x, t, grown.global_condition(start, goal, scene_embedding=emb))
            torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-5)
    with pytest.raises(ConfigError, match="start/goal source"):
        grow_scene_model(source, grown)


def test_fine_tuning_a_start_goal_checkpoint_into_a_scene_model(tmp_path):
    """``train(..., init_from=<start/goal run>)`` with a point-cloud config grows the model and
    records it; a start/goal source of another architecture is still refused."""
    dataset = InterpolationDataset(32)
    base = train(tiny_config(), quick_train_config(steps=3), dataset, None, tmp_path / "base", "base")
    from nicol_drake.learning.train import _init_weights

    model = KeypointDiffusionModel(tiny_config(use_point_cloud=True))
    record = _init_weights(model, model.config, base.final_dir)
    assert record["grown"] and record["files"]
    source = load_checkpoint(base.final_dir).state_dict()
    for name, value in model.unet.state_dict().items():
        theirs = source["unet." + name]
        torch.testing.assert_close(value[..., : theirs.shape[-1]] if value.shape != theirs.shape else value, theirs)
    other = KeypointDiffusionModel(tiny_config(use_point_cloud=True, kernel_size=3))
    with pytest.raises(ConfigError, match="kernel_size"):
        _init_weights(other, other.config, base.final_dir)


def test_training_loss_falls_and_writes_outputs(tmp_path):
    dataset = InterpolationDataset(64, fixed=True)
    result = train(tiny_config(), quick_train_config(steps=200, batch_size=32, lr=2e-3, warmup_steps=10,
                                                     checkpoint_every=100, eval_every=100),
                   dataset, InterpolationDataset(16, seed=1, fixed=True), tmp_path, "pytest loss-falls",
                   extra_config={"dataset_manifest_hash": "deadbeef"})
    rows = read_log(tmp_path / "log.csv")
    assert [r["step"] for r in rows] == list(range(1, 201))
    first = np.mean([r["train_loss"] for r in rows[:20]])
    last = np.mean([r["train_loss"] for r in rows[-20:]])
    assert last < 0.8 * first, (first, last)
    assert [step for step, _ in result.val_losses] == [100, 200]
    assert (tmp_path / "loss.png").stat().st_size > 0
    final = json.loads((tmp_path / "final" / "config.json").read_text())
    assert final["extra"]["command"] == "pytest loss-falls"
    assert final["extra"]["dataset_manifest_hash"] == "deadbeef"
    model = load_checkpoint(tmp_path / "final")
    plans = model.sample(dataset.start[:2], dataset.goal[:2], generator=torch.Generator().manual_seed(0))
    assert plans.shape == (2, 16, 8)


def test_training_resumes_at_the_saved_step_exactly(tmp_path):
    import shutil

    dataset = InterpolationDataset(40)  # 3 batches of 16 per epoch: step 5 is mid-epoch
    config = tiny_config()
    run = tmp_path / "run"
    first = train(config, quick_train_config(steps=12, checkpoint_every=5, keep_checkpoints=3), dataset, None,
                  run, "first")
    assert first.start_step == 0 and first.end_step == 12
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["step_000005", "step_000010", "step_000012"]
    first_final = load_checkpoint(run / "final").state_dict()

    # as if the run had died after step 7: the next call resumes at step 5 and redoes 6-12
    for name in ("step_000010", "step_000012"):
        shutil.rmtree(run / "checkpoints" / name)
    shutil.rmtree(run / "final")
    assert latest_checkpoint(run / "checkpoints").name == "step_000005"
    resumed = train(config, quick_train_config(steps=12, checkpoint_every=5, keep_checkpoints=3), dataset, None,
                    run, "second")
    assert resumed.start_step == 5 and resumed.end_step == 12 and len(resumed.losses) == 7
    assert [r["step"] for r in read_log(run / "log.csv")] == list(range(1, 13))
    np.testing.assert_allclose(resumed.losses, first.losses[5:], rtol=1e-6, atol=1e-7)
    resumed_final = load_checkpoint(run / "final").state_dict()
    for name in first_final:
        torch.testing.assert_close(resumed_final[name], first_final[name], rtol=1e-5, atol=1e-7)

    # more steps continue from the last checkpoint; only the newest keep_checkpoints remain
    longer = train(config, quick_train_config(steps=15, checkpoint_every=5, keep_checkpoints=2), dataset, None,
                   run, "third")
    assert longer.start_step == 12 and longer.end_step == 15
    assert [r["step"] for r in read_log(run / "log.csv")] == list(range(1, 16))
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == ["step_000012", "step_000015"]
    state = json.loads((run / "checkpoints" / "step_000015" / "training_state.json").read_text())
    assert state["step"] == 15 and state["ema"]["num_updates"] == 15

    again = train(config, quick_train_config(steps=15), dataset, None, run, "fourth")
    assert again.start_step == 15 and again.losses == []
    with pytest.raises(ConfigError, match="model_config"):
        train(tiny_config(kernel_size=3), quick_train_config(steps=20), dataset, None, run, "other model")


def test_training_with_point_clouds(tmp_path):
    dataset = InterpolationDataset(16, point_clouds=True)
    result = train(tiny_config(use_point_cloud=True, freeze_encoder=False), quick_train_config(steps=3),
                   dataset, dataset, tmp_path, "pc")
    assert result.end_step == 3 and len(result.val_losses) == 1
    model = load_checkpoint(tmp_path / "final")
    assert model.encoder is not None


# -- distributed ------------------------------------------------------------------------------------
def _ddp_worker(rank: int, world_size: int, port: int, out_dir: str):
    os.environ.update({"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "RANK": str(rank),
                       "LOCAL_RANK": str(rank), "WORLD_SIZE": str(world_size)})
    torch.set_num_threads(1)
    result = train(tiny_config(), quick_train_config(steps=4, batch_size=16, checkpoint_every=2),
                   InterpolationDataset(32), InterpolationDataset(8, seed=1), out_dir, "ddp test")
    with open(os.path.join(out_dir, f"rank{rank}.json"), "w") as handle:
        json.dump({"rank": result.rank, "world_size": result.world_size, "end_step": result.end_step,
                   "losses": result.losses}, handle)


@pytest.mark.slow
def test_distributed_training_runs_on_two_cpu_processes(tmp_path):
    import torch.multiprocessing as mp

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    mp.spawn(_ddp_worker, args=(2, port, str(tmp_path)), nprocs=2, join=True)
    reports = [json.loads((tmp_path / f"rank{r}.json").read_text()) for r in range(2)]
    assert [(r["rank"], r["world_size"], r["end_step"]) for r in reports] == [(0, 2, 4), (1, 2, 4)]
    assert reports[0]["losses"] != reports[1]["losses"]  # different shards and noise per rank
    assert all(math.isfinite(v) for r in reports for v in r["losses"])
    with open(tmp_path / "log.csv", newline="") as handle:
        assert [int(row["step"]) for row in csv.DictReader(handle)] == [1, 2, 3, 4]
    assert load_checkpoint(tmp_path / "final").config == tiny_config()


# -- the voxel scene encoder ------------------------------------------------------------------------
def test_occupancy_marks_the_cells_of_the_points_and_drops_the_rest():
    from nicol_drake.learning.voxel import GRID_LOWER, GRID_SHAPE, GRID_UPPER, occupancy

    lo, hi = torch.tensor(GRID_LOWER), torch.tensor(GRID_UPPER)
    cell = (hi - lo) / torch.tensor(GRID_SHAPE)
    inside = lo + cell * torch.tensor([[0.5, 0.5, 0.5], [3.5, 7.5, 2.5], [3.6, 7.2, 2.9]])
    outside = torch.stack([lo - 0.01, hi + 0.01])
    grid = occupancy(torch.cat([inside, outside])[None])
    assert grid.shape == (1, 1, *GRID_SHAPE)
    assert grid.sum() == 2 and grid[0, 0, 0, 0, 0] == 1 and grid[0, 0, 3, 7, 2] == 1
    with pytest.raises(InputError, match="point_cloud"):
        occupancy(torch.zeros(2, 5))


def test_voxel_encoder_config_rules():
    with pytest.raises(ConfigError, match="scene_encoder"):
        tiny_config(scene_encoder="octree")
    with pytest.raises(ConfigError, match="freeze_encoder"):
        tiny_config(use_point_cloud=True, scene_encoder="voxel")
    assert "scene_encoder" not in tiny_config().to_dict()  # the default stays out of saved configs
    assert ModelConfig.from_dict(tiny_config(scene_encoder="voxel", freeze_encoder=False).to_dict()).scene_encoder == "voxel"


class TwoSceneDataset(torch.utils.data.Dataset):
    """One start and goal; the plan bends joint 3 up when the cloud is a box on the left, down
    when it is on the right: only the scene tells which."""

    def __init__(self, n: int = 64):
        from nicol_drake.learning.voxel import GRID_LOWER, GRID_UPPER

        g = torch.Generator().manual_seed(3)
        self.start, self.goal = random_configs(1, g)[0] * 0.3, random_configs(1, g)[0] * 0.3
        lo, hi = torch.tensor(GRID_LOWER), torch.tensor(GRID_UPPER)
        self.clouds = [lo + (hi - lo) * (torch.tensor(c) + 0.15 * torch.rand(NUM_POINTS, 3, generator=g))
                       for c in ((0.2, 0.1, 0.3), (0.6, 0.75, 0.5))]
        s = torch.linspace(0.0, 1.0, 16)[:, None]
        line = self.start * (1 - s) + self.goal * s
        bump = torch.zeros(16, 8)
        bump[:, 3] = 0.8 * torch.sin(torch.pi * s[:, 0])
        self.targets = [line + bump, line - bump]
        self.n = n

    def __len__(self):
        return self.n

    def __getitem__(self, i):
        k = i % 2
        return {"start": self.start, "goal": self.goal, "target": self.targets[k], "point_cloud": self.clouds[k]}


@pytest.mark.slow  # 600 training steps: about 30 s
def test_voxel_model_learns_what_the_scene_says(tmp_path):
    data = TwoSceneDataset()
    config = tiny_config(use_point_cloud=True, scene_encoder="voxel", freeze_encoder=False, down_dims=(32, 64),
                         step_embed_dim=64)
    result = train(config, quick_train_config(steps=600, batch_size=32, lr=1e-3, warmup_steps=10, checkpoint_every=600),
                   data, None, tmp_path, "voxel")
    model = load_checkpoint(result.final_dir)
    assert model.config.scene_encoder == "voxel"
    middle = []
    for cloud in data.clouds:
        plans = model.sample(data.start.expand(8, 8), data.goal.expand(8, 8), cloud[None].expand(8, -1, -1),
                             generator=torch.Generator().manual_seed(0), sampler="ddpm", steps=100)
        middle.append(float((plans[:, 8, 3] - (data.start[3] + data.goal[3]) / 2).mean()))
    assert middle[0] > 0.3 and middle[1] < -0.3, middle
