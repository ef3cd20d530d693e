"""The networks of the planner: U-Net, PointNet, noise schedule, normaliser, checkpoints, training.

Names load lazily: ``from nicol_drake.learning import ModelConfig`` does not import torch, while
``KeypointDiffusionModel`` and the rest import it on first use. The training entry point is
``nicol_drake.learning.train.train`` (not re-exported: the module has the same name).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "ModelConfig": "config",
    "ConditionalUnet1D": "unet1d",
    "NoiseSchedule": "schedulers",
    "JointNormalizer": "normalizer",
    "PointNetEncoder": "pointnet",
    "PointCloudDecoder": "pointnet",
    "PointCloudAutoencoder": "pointnet",
    "chamfer_distance": "pointnet",
    "KeypointDiffusionModel": "model",
    "EMAModel": "ema",
    "save_checkpoint": "checkpoint",
    "load_checkpoint": "checkpoint",
    "TrainConfig": "train_config",
    "TrainResult": "train",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
