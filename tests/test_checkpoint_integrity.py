"""Checkpoints prove they are intact: file hashes and a reference sample, on load and on resume."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.errors import FormatError
from nicol_drake.learning.checkpoint import load_checkpoint, save_checkpoint, seal_checkpoint
from nicol_drake.learning.config import ModelConfig
from nicol_drake.learning.model import KeypointDiffusionModel

torch.set_num_threads(2)


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    torch.manual_seed(0)
    model = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=32))
    return save_checkpoint(model, tmp_path_factory.mktemp("ckpt") / "good")


def _copy(good, tmp_path, name):
    return shutil.copytree(good, tmp_path / name)


def _edit_config(directory, fn):
    path = directory / "config.json"
    data = json.loads(path.read_text())
    fn(data)
    path.write_text(json.dumps(data))


def _rehash(directory):
    """What a careless tool would do: renew the hashes after editing the weights."""
    from nicol_drake.learning.checkpoint import file_sha256

    _edit_config(directory, lambda d: d["files"].update({"model.safetensors": file_sha256(directory / "model.safetensors")}))


def test_a_good_checkpoint_loads_and_the_shipped_ones_verify(good):
    load_checkpoint(good)
    from nicol_drake.resources import models_dir

    names = sorted(p.name for p in (models_dir() / "checkpoints").iterdir() if (p / "config.json").is_file())
    assert {"keypoints", "keypoints_pc", "keypoints_1step", "keypoints_families", "keypoints_families_1step",
            "keypoints_line", "keypoints_line_1step"} <= set(names)
    for name in names:  # every shipped checkpoint is sealed and verifies
        load_checkpoint(name)


def test_bit_flips_in_the_weights_are_refused(good, tmp_path):
    bad = _copy(good, tmp_path, "flipped")
    data = bytearray((bad / "model.safetensors").read_bytes())
    data[-100] ^= 0x01
    (bad / "model.safetensors").write_bytes(bytes(data))
    with pytest.raises(FormatError, match="SHA-256"):
        load_checkpoint(bad)


def test_finite_garbage_in_the_weights_is_refused_even_with_renewed_hashes(good, tmp_path):
    from safetensors.torch import load_file, save_file

    bad = _copy(good, tmp_path, "garbage")
    tensors = load_file(str(bad / "model.safetensors"))
    name = max((k for k in tensors if k.startswith("unet") and tensors[k].numel() >= 1024), key=lambda k: tensors[k].numel())
    flat = tensors[name].flatten()
    flat[:1024] = torch.from_numpy(np.random.default_rng(0).uniform(-1, 1, 1024)).float()  # 4 KB of float32
    tensors[name] = flat.reshape(tensors[name].shape)
    save_file(tensors, str(bad / "model.safetensors"), metadata={"format": "pt"})
    with pytest.raises(FormatError, match="SHA-256"):
        load_checkpoint(bad)
    _rehash(bad)
    with pytest.raises(FormatError, match="reference sample"):
        load_checkpoint(bad)


def test_a_shifted_normaliser_is_refused(good, tmp_path):
    from safetensors.torch import load_file, save_file

    bad = _copy(good, tmp_path, "shifted")
    tensors = load_file(str(bad / "model.safetensors"))
    for key in [k for k in tensors if k.startswith("normalizer")]:
        tensors[key] = tensors[key] + 1.0  # 1 rad
    save_file(tensors, str(bad / "model.safetensors"), metadata={"format": "pt"})
    _rehash(bad)
    with pytest.raises(FormatError, match="reference sample"):
        load_checkpoint(bad)


@pytest.mark.parametrize("field, value, match", [
    ("prediction_type", "sample", "reference sample"),
    ("horizon", 8, "reference sample"),
])
def test_a_config_that_does_not_describe_the_weights_is_refused(good, tmp_path, field, value, match):
    from nicol_drake.learning.checkpoint import config_sha256

    bad = _copy(good, tmp_path, f"config_{field}")
    _edit_config(bad, lambda d: d["model"].update({field: value}))
    with pytest.raises(FormatError, match="config_sha256"):
        load_checkpoint(bad)
    _edit_config(bad, lambda d: d.update({"config_sha256": config_sha256(d)}))  # a careless tool's renewed seal
    with pytest.raises(FormatError, match=match):
        load_checkpoint(bad)


@pytest.mark.parametrize("section, field, value", [
    ("model", "sampling_steps", 1), ("model", "line_cap", 10.0), ("extra", "teacher_sha256", "0" * 64),
])
def test_a_setting_the_reference_sample_does_not_exercise_is_refused_when_changed(tmp_path, section, field, value):
    from nicol_drake.resources import models_dir

    bad = shutil.copytree(models_dir() / "checkpoints" / "keypoints_line", tmp_path / "edited")
    _edit_config(bad, lambda d: d[section].update({field: value}))
    with pytest.raises(FormatError, match="changed after the checkpoint was sealed"):
        load_checkpoint(bad)


def test_an_unsealed_checkpoint_is_refused_until_sealed(good, tmp_path):
    old = _copy(good, tmp_path, "unsealed")
    _edit_config(old, lambda d: (d.pop("files"), d.pop("reference_sample"), d.pop("config_sha256")))
    with pytest.raises(FormatError, match="seal"):
        load_checkpoint(old)
    seal_checkpoint(old)
    load_checkpoint(old)


def test_resuming_from_a_bit_flipped_checkpoint_is_refused(tmp_path):
    from test_learning import InterpolationDataset, quick_train_config, tiny_config

    from nicol_drake.learning.train import train

    run = tmp_path / "run"
    config = tiny_config()
    train(config, quick_train_config(steps=5, checkpoint_every=5, keep_checkpoints=2), InterpolationDataset(40),
          None, run, "first")
    state = run / "checkpoints" / "step_000005" / "training_state.safetensors"
    data = bytearray(state.read_bytes())
    data[-50] ^= 0x10
    state.write_bytes(bytes(data))
    with pytest.raises(FormatError, match="SHA-256"):
        train(config, quick_train_config(steps=8, checkpoint_every=5, keep_checkpoints=2), InterpolationDataset(40),
              None, run, "second")
