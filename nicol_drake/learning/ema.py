"""An exponential moving average (EMA) of a model's weights, with Diffusion Policy's warm-up.

The decay after ``k`` updates is ``1 - (1 + k / inv_gamma) ** -power`` clamped to
``[min_decay, max_decay]``: 0 at the first update (the average starts as a copy), about 0.99 after
500 updates and approaching ``max_decay`` later, so early, poor weights are forgotten quickly.
"""

from __future__ import annotations

import copy

import torch
from torch import nn

from ..errors import ConfigError, FormatError


class EMAModel:
    """Keeps ``averaged``, a frozen copy of a model whose weights are the EMA of the model's.

    Parameters that do not require gradients (a frozen encoder) and buffers (the normaliser's
    statistics) are copied, not averaged.
    """

    def __init__(self, model: nn.Module, *, max_decay: float = 0.9999, power: float = 0.75,
                 inv_gamma: float = 1.0, min_decay: float = 0.0):
        if not 0.0 <= min_decay <= max_decay < 1.0:
            raise ConfigError(f"ema: expected 0 <= min_decay <= max_decay < 1, got min_decay={min_decay}, "
                              f"max_decay={max_decay}")
        if power <= 0 or inv_gamma <= 0:
            raise ConfigError(f"ema: power and inv_gamma must be > 0, got {power} and {inv_gamma}")
        self.max_decay, self.power, self.inv_gamma, self.min_decay = max_decay, power, inv_gamma, min_decay
        self.averaged = copy.deepcopy(model).eval()
        self.averaged.requires_grad_(False)
        self.num_updates = 0

    def decay(self, num_updates: int | None = None) -> float:
        """The decay used for the update after ``num_updates`` updates (default: the next one)."""
        k = self.num_updates if num_updates is None else num_updates
        value = 1.0 - (1.0 + k / self.inv_gamma) ** -self.power
        return min(max(value, self.min_decay), self.max_decay)

    @torch.no_grad()
    def update(self, model: nn.Module) -> None:
        """``avg <- decay * avg + (1 - decay) * weight`` for every trainable parameter of ``model``."""
        decay = self.decay()
        for (name, avg), (_, param) in zip(self.averaged.named_parameters(), model.named_parameters()):
            if param.requires_grad:
                avg.mul_(decay).add_(param.detach().to(avg.dtype), alpha=1.0 - decay)
            else:
                avg.copy_(param.detach())
        for avg, buf in zip(self.averaged.buffers(), model.buffers()):
            avg.copy_(buf)
        self.num_updates += 1

    @torch.no_grad()
    def copy_to(self, model: nn.Module) -> None:
        """Write the averaged weights (and buffers) into ``model``."""
        model.load_state_dict(self.averaged.state_dict())

    def settings(self) -> dict:
        return {"max_decay": self.max_decay, "power": self.power, "inv_gamma": self.inv_gamma,
                "min_decay": self.min_decay}

    def state_dict(self) -> dict:
        """``{"num_updates": int, "settings": dict, "weights": {name: tensor}}``."""
        return {"num_updates": self.num_updates, "settings": self.settings(),
                "weights": self.averaged.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        try:
            self.num_updates = int(state["num_updates"])
            self.averaged.load_state_dict(state["weights"])
        except (KeyError, RuntimeError, TypeError, ValueError) as exc:
            raise FormatError(f"ema state: {exc}") from exc
