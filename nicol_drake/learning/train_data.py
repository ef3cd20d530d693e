"""What each training step sees, as a function of the step: the batches of an epoch (a
``DistributedSampler`` seeded with the run's seed and keyed by epoch), the model's inputs of a
batch on the device, and the seed of the step's diffusion noise. Because all three depend only on
the seed, the step and the rank, a resumed run continues exactly where the first one stopped."""

from __future__ import annotations

import torch

#: The keys of a collated batch that the model takes (``point_cloud``, ``scene_embedding`` and
#: ``line_features`` only when the dataset yields them).
BATCH_KEYS = ("start", "goal", "target", "point_cloud", "scene_embedding", "line_features")


def to_device(batch: dict, device: torch.device) -> dict:
    """The model's inputs of a collated batch as float32 on ``device`` (``scene_index``, for the
    collision term, as int64); other keys are dropped."""
    out = {k: batch[k].to(device=device, dtype=torch.float32, non_blocking=True)
           for k in BATCH_KEYS if k in batch}
    if "scene_index" in batch:
        out["scene_index"] = batch["scene_index"].to(device=device, dtype=torch.long, non_blocking=True)
    return out


def epoch_batches(sampler, epoch: int, per_rank_batch: int) -> list[list[int]]:
    """This rank's batches of dataset indices in ``epoch`` (the last one may be short)."""
    sampler.set_epoch(epoch)
    indices = list(sampler)
    return [indices[i:i + per_rank_batch] for i in range(0, len(indices), per_rank_batch)]


def step_seed(seed: int, step: int, rank: int) -> int:
    """A distinct 63-bit seed for the noise of (seed, step, rank)."""
    return ((seed * 0x9E3779B1 + step) * 1024 + rank) % (1 << 63)
