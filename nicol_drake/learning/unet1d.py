"""The noise-prediction network: a 1-D temporal U-Net with FiLM conditioning (Diffusion Policy).

A plan ``(B, T, C)`` (``T`` = 16 configurations, ``C`` = 8 joints) is treated as a ``C``-channel
sequence of length ``T``. Every residual block is modulated by FiLM: a per-channel scale and bias
predicted from the global condition (start, goal, optional point-cloud embedding) concatenated
with an embedding of the diffusion step.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class SinusoidalStepEmbedding(nn.Module):
    """Transformer-style sinusoidal embedding of the diffusion step: ``(B,)`` -> ``(B, dim)``."""

    def __init__(self, dim: int):
        super().__init__()
        self.dim = dim

    def forward(self, timesteps: torch.Tensor) -> torch.Tensor:
        half = self.dim // 2
        scale = math.log(10000.0) / max(half - 1, 1)
        frequencies = torch.exp(-scale * torch.arange(half, device=timesteps.device, dtype=torch.float32))
        angles = timesteps.float()[:, None] * frequencies[None, :]
        return torch.cat([angles.sin(), angles.cos()], dim=-1)


class Conv1dBlock(nn.Module):
    """Conv1d -> GroupNorm -> Mish, length-preserving: ``(B, C_in, T)`` -> ``(B, C_out, T)``."""

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, n_groups: int = 8):
        super().__init__()
        self.block = nn.Sequential(
            nn.Conv1d(in_channels, out_channels, kernel_size, padding=kernel_size // 2),
            nn.GroupNorm(n_groups, out_channels),
            nn.Mish(),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.block(x)


class Downsample1d(nn.Module):
    """Halve the length with a strided convolution: ``(B, C, T)`` -> ``(B, C, T/2)``."""

    def __init__(self, channels: int):
        super().__init__()
        self.conv = nn.Conv1d(channels, channels, 3, stride=2, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(x)


class Upsample1d(nn.Module):
    """Double the length with a transposed convolution: ``(B, C, T)`` -> ``(B, C, 2T)``."""

    def __init__(self, channels: int):
        super().__init__()
        self.conv = nn.ConvTranspose1d(channels, channels, 4, stride=2, padding=1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(x)


class ConditionalResidualBlock1D(nn.Module):
    """Two Conv1d blocks with FiLM between them and a residual connection.

    ``x`` ``(B, C_in, T)``, ``cond`` ``(B, cond_dim)`` -> ``(B, C_out, T)``. The condition is
    mapped to a per-channel scale and bias ``(B, C_out, 1)`` applied to the first block's output.
    """

    def __init__(self, in_channels: int, out_channels: int, cond_dim: int, kernel_size: int = 5,
                 n_groups: int = 8):
        super().__init__()
        self.out_channels = out_channels
        self.blocks = nn.ModuleList([
            Conv1dBlock(in_channels, out_channels, kernel_size, n_groups),
            Conv1dBlock(out_channels, out_channels, kernel_size, n_groups),
        ])
        self.cond_encoder = nn.Sequential(nn.Mish(), nn.Linear(cond_dim, 2 * out_channels))
        self.residual_conv = (nn.Conv1d(in_channels, out_channels, 1)
                              if in_channels != out_channels else nn.Identity())

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        out = self.blocks[0](x)
        film = self.cond_encoder(cond).reshape(cond.shape[0], 2, self.out_channels, 1)
        scale, bias = film[:, 0], film[:, 1]
        out = scale * out + bias
        out = self.blocks[1](out)
        return out + self.residual_conv(x)


class ConditionalUnet1D(nn.Module):
    """Noise predictor ``eps(x_t, t | cond)`` over plans, channels-last API.

    ``forward(sample (B, T, input_dim), timestep (B,) or scalar, global_cond (B, global_cond_dim))``
    returns ``(B, T, input_dim)``. ``T`` must be divisible by ``2 ** (len(down_dims) - 1)``.

    Levels: for each entry of ``down_dims`` two residual blocks (then a strided down-sampling
    except at the deepest level), two residual blocks in the middle, and on the way up two residual
    blocks per level fed with the skip connection of the matching down level, each followed by a
    transposed-convolution up-sampling; a final Conv1d block and a 1x1 convolution project back to
    ``input_dim`` channels.
    """

    def __init__(self, input_dim: int, global_cond_dim: int, *, step_embed_dim: int = 128,
                 down_dims: tuple[int, ...] = (64, 128, 256), kernel_size: int = 5, n_groups: int = 8):
        super().__init__()
        self.input_dim = input_dim
        self.global_cond_dim = global_cond_dim
        self.step_encoder = nn.Sequential(
            SinusoidalStepEmbedding(step_embed_dim),
            nn.Linear(step_embed_dim, 4 * step_embed_dim),
            nn.Mish(),
            nn.Linear(4 * step_embed_dim, step_embed_dim),
        )
        cond_dim = step_embed_dim + global_cond_dim
        all_dims = (input_dim, *down_dims)
        in_out = list(zip(all_dims[:-1], all_dims[1:]))

        def res(cin, cout):
            return ConditionalResidualBlock1D(cin, cout, cond_dim, kernel_size, n_groups)

        self.down_modules = nn.ModuleList()
        for level, (dim_in, dim_out) in enumerate(in_out):
            deepest = level == len(in_out) - 1
            self.down_modules.append(nn.ModuleList([
                res(dim_in, dim_out),
                res(dim_out, dim_out),
                nn.Identity() if deepest else Downsample1d(dim_out),
            ]))
        mid = down_dims[-1]
        self.mid_modules = nn.ModuleList([res(mid, mid), res(mid, mid)])
        self.up_modules = nn.ModuleList()
        for dim_in, dim_out in reversed(in_out[1:]):
            self.up_modules.append(nn.ModuleList([
                res(2 * dim_out, dim_in),
                res(dim_in, dim_in),
                Upsample1d(dim_in),
            ]))
        self.final_conv = nn.Sequential(
            Conv1dBlock(down_dims[0], down_dims[0], kernel_size, n_groups),
            nn.Conv1d(down_dims[0], input_dim, 1),
        )

    def forward(self, sample: torch.Tensor, timestep, global_cond: torch.Tensor) -> torch.Tensor:
        batch = sample.shape[0]
        if not torch.is_tensor(timestep):
            timestep = torch.tensor([timestep], device=sample.device)
        timestep = timestep.to(sample.device).reshape(-1).expand(batch)
        cond = torch.cat([self.step_encoder(timestep), global_cond], dim=-1)

        x = sample.transpose(1, 2)  # (B, C, T)
        skips = []
        for first, second, down in self.down_modules:
            x = second(first(x, cond), cond)
            skips.append(x)
            x = down(x)
        for block in self.mid_modules:
            x = block(x, cond)
        for first, second, up in self.up_modules:
            x = torch.cat([x, skips.pop()], dim=1)
            x = second(first(x, cond), cond)
            x = up(x)
        x = self.final_conv(x)
        return x.transpose(1, 2)  # (B, T, C)
