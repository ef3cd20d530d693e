"""The diffusion process: a DDPM noise schedule with DDPM and DDIM reverse steps.

Forward process ``q(x_t | x_0) = N(sqrt(abar_t) x_0, (1 - abar_t) I)`` for ``t = 0 .. T-1``
(``T = num_train_timesteps``, 100 in the paper). Reverse steps go from ``t`` to an earlier
``t_prev`` (``-1`` means "the clean sample", ``abar_{-1} = 1``):

- DDPM: a draw from the posterior ``q(x_{t_prev} | x_t, x_0)`` with the "fixed small" variance;
  with ``t_prev = t - 1`` this is the ancestral sampler of Ho et al.
- DDIM: the deterministic (``eta = 0``) update of Song et al., usable with few steps.

Both estimate ``x_0`` from the network output (noise or clean sample) and may clip it to [-1, 1].
Tensors are float32 buffers of an ``nn.Module`` so that ``.to(device)`` moves them; they are
derived from the config and not saved in checkpoints.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from ..errors import ConfigError, InputError
from ..validate import integer
from .config import BETA_SCHEDULES, PREDICTION_TYPES


def squared_cosine_betas(num_steps: int, max_beta: float = 0.999) -> torch.Tensor:
    """Betas (num_steps,) of the cosine schedule of Nichol & Dhariwal, capped at ``max_beta``."""

    def alpha_bar(fraction: float) -> float:
        return math.cos((fraction + 0.008) / 1.008 * math.pi / 2) ** 2

    betas = [min(1.0 - alpha_bar((i + 1) / num_steps) / alpha_bar(i / num_steps), max_beta)
             for i in range(num_steps)]
    return torch.tensor(betas, dtype=torch.float64)


def linear_betas(num_steps: int, beta_start: float = 1e-4, beta_end: float = 0.02) -> torch.Tensor:
    """Betas (num_steps,) rising linearly from ``beta_start`` to ``beta_end``."""
    return torch.linspace(beta_start, beta_end, num_steps, dtype=torch.float64)


def _gather(values: torch.Tensor, t: torch.Tensor, ndim: int) -> torch.Tensor:
    """``values[t]`` (with ``values[-1]`` read as 1) shaped ``(B, 1, ..., 1)`` for broadcasting."""
    out = torch.where(t >= 0, values[t.clamp(min=0)], torch.ones((), device=values.device))
    return out.reshape(-1, *([1] * (ndim - 1)))


class NoiseSchedule(nn.Module):
    """Betas, alphas and their cumulative products for ``num_train_timesteps`` steps."""

    def __init__(self, num_train_timesteps: int = 100, beta_schedule: str = "squaredcos_cap_v2", *,
                 prediction_type: str = "epsilon", clip_sample: bool = True, clip_range: float = 1.0):
        super().__init__()
        if beta_schedule not in BETA_SCHEDULES:
            raise ConfigError(f"beta_schedule: expected one of {BETA_SCHEDULES}, got {beta_schedule!r}")
        if prediction_type not in PREDICTION_TYPES:
            raise ConfigError(f"prediction_type: expected one of {PREDICTION_TYPES}, got {prediction_type!r}")
        self.num_train_timesteps = int(num_train_timesteps)
        self.beta_schedule = beta_schedule
        self.prediction_type = prediction_type
        self.clip_sample = bool(clip_sample)
        self.clip_range = float(clip_range)
        betas = (squared_cosine_betas(self.num_train_timesteps) if beta_schedule == "squaredcos_cap_v2"
                 else linear_betas(self.num_train_timesteps))
        alphas_cumprod = torch.cumprod(1.0 - betas, dim=0)
        self.register_buffer("betas", betas.float(), persistent=False)
        self.register_buffer("alphas_cumprod", alphas_cumprod.float(), persistent=False)

    def to_dict(self) -> dict:
        """The schedule's settings (JSON-ready)."""
        return {"num_train_timesteps": self.num_train_timesteps, "beta_schedule": self.beta_schedule,
                "prediction_type": self.prediction_type, "clip_sample": self.clip_sample,
                "clip_range": self.clip_range}

    # -- forward process ----------------------------------------------------------------------------
    def add_noise(self, x0: torch.Tensor, noise: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """``x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) noise``; ``x0``, ``noise`` (B, ...), ``t`` (B,)."""
        abar = _gather(self.alphas_cumprod, t, x0.ndim)
        return abar.sqrt() * x0 + (1.0 - abar).sqrt() * noise

    def training_target(self, x0: torch.Tensor, noise: torch.Tensor) -> torch.Tensor:
        """What the network should output for a training pair: ``noise`` or ``x0``."""
        return noise if self.prediction_type == "epsilon" else x0

    # -- reverse process ----------------------------------------------------------------------------
    def predict_x0(self, model_output: torch.Tensor, t: torch.Tensor, x_t: torch.Tensor) -> torch.Tensor:
        """The clean-sample estimate from the network output at step ``t``, clipped if configured."""
        if self.prediction_type == "epsilon":
            abar = _gather(self.alphas_cumprod, t, x_t.ndim)
            x0 = (x_t - (1.0 - abar).sqrt() * model_output) / abar.sqrt()
        else:
            x0 = model_output
        if self.clip_sample:
            x0 = x0.clamp(-self.clip_range, self.clip_range)
        return x0

    def timesteps(self, num_steps: int | None = None, device=None) -> list[int]:
        """Descending steps for a reverse pass of ``num_steps`` (default: all ``T``), ending at -1.

        "Trailing" spacing: the first step is always ``T - 1`` (pure noise); with ``num_steps = T``
        this is ``T-1, ..., 0``. The returned list has ``num_steps + 1`` entries, the last one -1.
        """
        total = self.num_train_timesteps
        num_steps = total if num_steps is None else num_steps
        integer("steps", num_steps, low=1, high=total, numpy=False, error=InputError)
        ratio = total / num_steps
        steps = [int(round(total - i * ratio)) - 1 for i in range(num_steps)]
        return steps + [-1]

    def ddpm_step(self, model_output: torch.Tensor, t: int, t_prev: int, x_t: torch.Tensor, *,
                  generator: torch.Generator | None = None) -> torch.Tensor:
        """One ancestral step ``x_t -> x_{t_prev}`` (posterior mean plus fixed-small-variance noise).

        ``model_output``, ``x_t``: (B, T, C). With ``t_prev = -1`` the posterior mean is the
        (clipped) ``x0`` estimate and no noise is added. Noise is drawn on ``generator``'s device.
        """
        batch = x_t.shape[0]
        t_vec = torch.full((batch,), t, device=x_t.device, dtype=torch.long)
        prev_vec = torch.full((batch,), t_prev, device=x_t.device, dtype=torch.long)
        x0 = self.predict_x0(model_output, t_vec, x_t)
        abar_t = _gather(self.alphas_cumprod, t_vec, x_t.ndim)
        abar_prev = _gather(self.alphas_cumprod, prev_vec, x_t.ndim)
        alpha_step = abar_t / abar_prev          # product of alphas between t_prev and t
        beta_step = 1.0 - alpha_step
        coef_x0 = abar_prev.sqrt() * beta_step / (1.0 - abar_t)
        coef_xt = alpha_step.sqrt() * (1.0 - abar_prev) / (1.0 - abar_t)
        mean = coef_x0 * x0 + coef_xt * x_t
        if t_prev < 0:
            return mean
        variance = ((1.0 - abar_prev) / (1.0 - abar_t) * beta_step).clamp(min=1e-20)
        noise = randn_like(x_t, generator)
        return mean + variance.sqrt() * noise

    def ddim_step(self, model_output: torch.Tensor, t: int, t_prev: int, x_t: torch.Tensor) -> torch.Tensor:
        """One deterministic DDIM step (eta = 0) ``x_t -> x_{t_prev}``; shapes (B, T, C).

        The noise is re-derived from the clipped ``x0`` estimate, so the step stays consistent
        with the clipping.
        """
        batch = x_t.shape[0]
        t_vec = torch.full((batch,), t, device=x_t.device, dtype=torch.long)
        prev_vec = torch.full((batch,), t_prev, device=x_t.device, dtype=torch.long)
        x0 = self.predict_x0(model_output, t_vec, x_t)
        abar_t = _gather(self.alphas_cumprod, t_vec, x_t.ndim)
        abar_prev = _gather(self.alphas_cumprod, prev_vec, x_t.ndim)
        eps = (x_t - abar_t.sqrt() * x0) / (1.0 - abar_t).sqrt()
        return abar_prev.sqrt() * x0 + (1.0 - abar_prev).sqrt() * eps


def randn_like(x: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """Standard normal noise shaped like ``x``, drawn on the generator's device, moved to ``x``'s."""
    device = generator.device if generator is not None else x.device
    return torch.randn(x.shape, generator=generator, device=device, dtype=x.dtype).to(x.device)
