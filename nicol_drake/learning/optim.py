"""The optimiser of training and its learning-rate schedule: AdamW over the trainable
parameters, a linear warm-up, then a cosine decay to 0 (:func:`lr_factor`)."""

from __future__ import annotations

import math

import torch

from .train_config import TrainConfig


def lr_factor(step: int, warmup_steps: int, total_steps: int) -> float:
    """Multiplier of the peak LR at ``step``: linear warm-up, then cosine decay to 0 at ``total_steps``."""
    if step < warmup_steps:
        return (step + 1) / warmup_steps
    progress = (step - warmup_steps) / max(1, total_steps - warmup_steps)
    return 0.5 * (1.0 + math.cos(math.pi * min(1.0, progress)))


def make_optimizer(model: torch.nn.Module, cfg: TrainConfig) -> torch.optim.AdamW:
    """AdamW with ``cfg``'s peak LR, betas and weight decay over the parameters that require grad
    (a frozen encoder's are left out)."""
    trainable = [p for p in model.parameters() if p.requires_grad]
    return torch.optim.AdamW(trainable, lr=cfg.lr, betas=cfg.betas, weight_decay=cfg.weight_decay)


def set_lr(optimizer: torch.optim.Optimizer, cfg: TrainConfig, step: int) -> float:
    """Set every parameter group's LR to the schedule's value at ``step``; return it."""
    lr = cfg.lr * lr_factor(step, cfg.warmup_steps, cfg.steps)
    for group in optimizer.param_groups:
        group["lr"] = lr
    return lr
