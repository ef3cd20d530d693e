"""Processes and devices of training: the ``torchrun`` process group (``WORLD_SIZE`` > 1; gloo
on CPU, nccl on CUDA), the device a rank trains on, and the loss averaged over ranks."""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch

from ..errors import ConfigError


@dataclass
class DistInfo:
    """This process's place in the run: ``rank`` of ``world_size``, its ``local_rank`` on the host,
    and whether :func:`init_distributed` created the process group (and so must destroy it)."""

    rank: int
    world_size: int
    local_rank: int
    created: bool

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def init_distributed(device_name: str) -> DistInfo:
    """Join (or create) the process group when ``WORLD_SIZE`` > 1; a single process otherwise."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return DistInfo(0, 1, 0, False)
    import torch.distributed as dist

    created = False
    if not dist.is_initialized():
        backend = "nccl" if device_name.startswith("cuda") else "gloo"
        dist.init_process_group(backend=backend)
        created = True
    return DistInfo(dist.get_rank(), dist.get_world_size(), int(os.environ.get("LOCAL_RANK", "0")), created)


def finish_distributed(dist_info: DistInfo) -> None:
    """Destroy the process group if :func:`init_distributed` created it."""
    if dist_info.created:
        import torch.distributed as dist

        dist.destroy_process_group()


def barrier(dist_info: DistInfo) -> None:
    """Wait for every rank (nothing to wait for in a single process)."""
    if dist_info.world_size > 1:
        import torch.distributed as dist

        dist.barrier()


def resolve_device(name: str, dist_info: DistInfo) -> torch.device:
    """The ``torch.device`` of a :class:`~nicol_drake.learning.train_config.TrainConfig` ``device``
    name on this rank (``"cuda"`` under ``torchrun`` means ``cuda:<local_rank>``)."""
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and dist_info.world_size > 1:
        name = f"cuda:{dist_info.local_rank}"
    device = torch.device(name)
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ConfigError(f"device: {name!r} requested but CUDA is not available")
        torch.cuda.set_device(device)
    return device


def mean_over_ranks(values: list[float], device: torch.device, dist_info: DistInfo) -> float:
    """The mean of ``values``, averaged over the ranks' means."""
    mean = sum(values) / max(len(values), 1)
    if dist_info.world_size <= 1:
        return mean
    import torch.distributed as dist

    tensor = torch.tensor([mean], device=device, dtype=torch.float64)
    dist.all_reduce(tensor)
    return float(tensor.item()) / dist_info.world_size
