"""An inference-only re-layout of :class:`~nicol_drake.learning.unet1d.ConditionalUnet1D` for CPUs.

The same arithmetic as the U-Net (outputs equal to float rounding, ~1e-6), arranged for small
batches on one CPU thread, where oneDNN's convolutions spend most of a denoising step
(``experiments/bench_model.py``):

- activations stay channels-last, ``(B, T, C)``, and every convolution is one matrix product
  of its shifted windows (``(B*T, k*C_in) @ (k*C_in, C_out)``), the transposed up-sampling one
  product that writes even and odd outputs side by side;
- Mish as ``x * n / (n + 2)`` with ``n = e^x (e^x + 2)`` (one exponential instead of softplus'
  exponential and logarithm and a tanh);
- the FiLM scales and biases of all residual blocks from one matrix product.

The re-laid weights are copies taken when the module is built: :meth:`KeypointDiffusionModel._denoiser`
builds it afresh whenever the U-Net's parameters change (it keys its cache on their versions).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from .unet1d import ConditionalResidualBlock1D, ConditionalUnet1D, Conv1dBlock


def mish(x: torch.Tensor) -> torch.Tensor:
    """``x * tanh(softplus(x))`` through one exponential (exact: ``tanh(log(1 + e)) = n / (n + 2)``
    with ``n = e (e + 2)``; above 20 the ratio is 1 in float32)."""
    e = torch.exp(torch.clamp(x, max=20.0))
    n = e * (e + 2.0)
    return x * (n / (n + 2.0))


def _windows(xp: torch.Tensor, k: int, length: int, stride: int = 1) -> torch.Tensor:
    """``(B, length, k*C)``: row ``i`` holds the padded input's rows ``stride*i .. stride*i+k-1``.
    (Every size but the batch is a Python int here and below, so that a trace records no shape
    arithmetic.)"""
    span = stride * (length - 1) + 1
    return torch.cat([xp[:, j:j + span:stride] for j in range(k)], dim=2)


def _matmul(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor, shape: tuple[int, int, int]) -> torch.Tensor:
    """``(B, T, K) @ (K, N) + bias`` -> ``(B, T, N)``; ``shape`` is ``(T, K, N)``."""
    t, k, n = shape
    return torch.addmm(bias, x.reshape(-1, k), weight).reshape(-1, t, n)


def _register_window_weights(module: nn.Module, conv: nn.Conv1d) -> None:
    """``module.weight``: ``conv``'s kernel as one ``(k C_in, C_out)`` matrix for the product with
    its windows (tap-major, as :func:`_windows` lays them out); ``module.bias``: its bias (copies)."""
    w = conv.weight.detach()  # (C_out, C_in, k)
    module.register_buffer("weight", w.permute(2, 1, 0).reshape(-1, w.shape[0]).contiguous().clone())
    module.register_buffer("bias", conv.bias.detach().clone())


class _Conv(nn.Module):
    """A length-preserving Conv1d (odd kernel, padding k // 2) on inputs of ``length``, channels-last."""

    def __init__(self, conv: nn.Conv1d, length: int):
        super().__init__()
        w = conv.weight.detach()  # (C_out, C_in, k)
        self.k, self.length = int(w.shape[2]), int(length)
        self.shape = (self.length, int(w.shape[1]) * self.k, int(w.shape[0]))
        _register_window_weights(self, conv)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.k == 1:
            return _matmul(x, self.weight, self.bias, self.shape)
        p = self.k // 2
        xp = F.pad(x, (0, 0, p, p))
        return _matmul(_windows(xp, self.k, self.length), self.weight, self.bias, self.shape)


class _Down(nn.Module):
    """Conv1d(k=3, stride=2, padding=1): ``(B, length, C)`` -> ``(B, length/2, C)``."""

    def __init__(self, conv: nn.Conv1d, length: int):
        super().__init__()
        w = conv.weight.detach()
        self.out_length = int(length) // 2
        self.shape = (self.out_length, 3 * int(w.shape[1]), int(w.shape[0]))
        _register_window_weights(self, conv)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        xp = F.pad(x, (0, 0, 1, 1))
        return _matmul(_windows(xp, 3, self.out_length, stride=2), self.weight, self.bias, self.shape)


class _Up(nn.Module):
    """ConvTranspose1d(k=4, stride=2, padding=1): ``(B, length, C)`` -> ``(B, 2 length, C_out)``.

    Output ``2m`` is ``x[m] W1 + x[m-1] W3``, output ``2m+1`` is ``x[m+1] W0 + x[m] W2``
    (``W_j`` the kernel's tap ``j``, ``(C_in, C_out)``): one product of the windows
    ``[x[m-1], x[m], x[m+1]]`` with ``[[W3, 0], [W1, W2], [0, W0]]``."""

    def __init__(self, conv: nn.ConvTranspose1d, length: int):
        super().__init__()
        w = conv.weight.detach()  # (C_in, C_out, 4)
        self.length, self.cout = int(length), int(w.shape[1])
        self.shape = (self.length, 3 * int(w.shape[0]), 2 * self.cout)
        zero = torch.zeros_like(w[:, :, 0])
        even = torch.cat([w[:, :, 3], w[:, :, 1], zero], dim=0)
        odd = torch.cat([zero, w[:, :, 2], w[:, :, 0]], dim=0)
        self.register_buffer("weight", torch.cat([even, odd], dim=1).contiguous().clone())
        self.register_buffer("bias", conv.bias.detach().repeat(2).clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        xp = F.pad(x, (0, 0, 1, 1))
        out = _matmul(_windows(xp, 3, self.length), self.weight, self.bias, self.shape)  # even | odd
        return out.reshape(-1, 2 * self.length, self.cout)


class _Block(nn.Module):
    """Conv -> GroupNorm -> Mish, channels-last."""

    def __init__(self, block: Conv1dBlock, length: int):
        super().__init__()
        conv, norm, _ = block.block
        self.conv = _Conv(conv, length)
        self.groups = int(norm.num_groups)
        self.eps = float(norm.eps)
        self.register_buffer("gn_weight", norm.weight.detach().clone())
        self.register_buffer("gn_bias", norm.bias.detach().clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = self.conv(x).transpose(1, 2)
        y = F.group_norm(y, self.groups, self.gn_weight, self.gn_bias, self.eps)
        return mish(y.transpose(1, 2))


class _Residual(nn.Module):
    """A conditional residual block; its FiLM scale and bias come precomputed, ``(B, 1, C_out)``."""

    def __init__(self, res: ConditionalResidualBlock1D, length: int):
        super().__init__()
        self.first = _Block(res.blocks[0], length)
        self.second = _Block(res.blocks[1], length)
        self.residual = (_Conv(res.residual_conv, length) if isinstance(res.residual_conv, nn.Conv1d) else None)

    def forward(self, x: torch.Tensor, scale: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
        out = self.second(self.first(x) * scale + bias)
        return out + (self.residual(x) if self.residual is not None else x)


class FastUnet1D(nn.Module):
    """``forward(sample (B, horizon, D), timestep (B,) or (1,), global_cond (B, G))`` as the
    U-Net's, built from a :class:`ConditionalUnet1D` for plans of ``horizon`` steps (its weights
    copied and re-laid; the step encoder shared)."""

    def __init__(self, unet: ConditionalUnet1D, horizon: int):
        super().__init__()
        levels = len(unet.down_modules)
        if horizon < 1 or horizon % 2 ** (levels - 1):
            raise ValueError(f"horizon: expected a positive multiple of {2 ** (levels - 1)}, got {horizon}")
        self.horizon = int(horizon)
        self.step_encoder = unet.step_encoder
        blocks = []
        self.down = nn.ModuleList()
        self.downsample = nn.ModuleList()
        length = self.horizon
        for first, second, down in unet.down_modules:
            self.down.append(nn.ModuleList([_Residual(first, length), _Residual(second, length)]))
            blocks += [first, second]
            if isinstance(down, nn.Identity):
                self.downsample.append(nn.Identity())
            else:
                self.downsample.append(_Down(down.conv, length))
                length //= 2
        self.mid = nn.ModuleList([_Residual(b, length) for b in unet.mid_modules])
        blocks += list(unet.mid_modules)
        self.up = nn.ModuleList()
        self.upsample = nn.ModuleList()
        for first, second, up in unet.up_modules:
            self.up.append(nn.ModuleList([_Residual(first, length), _Residual(second, length)]))
            blocks += [first, second]
            self.upsample.append(_Up(up.conv, length))
            length *= 2
        self.final_block = _Block(unet.final_conv[0], length)
        self.final = _Conv(unet.final_conv[1], length)
        # every block's FiLM linear as one (cond_dim, sum 2 C_out) product
        linears = [b.cond_encoder[1] for b in blocks]
        self.register_buffer("film_weight", torch.cat([lin.weight.detach() for lin in linears], dim=0).t().contiguous())
        self.register_buffer("film_bias", torch.cat([lin.bias.detach() for lin in linears]).clone())
        self.widths = [int(b.out_channels) for b in blocks]

    def forward(self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor) -> torch.Tensor:
        step = self.step_encoder(timestep.reshape(-1))
        cond = torch.cat([step.expand(global_cond.shape[0], step.shape[1]), global_cond], dim=-1)
        film = torch.addmm(self.film_bias, mish(cond), self.film_weight)[:, None, :]  # (B, 1, sum 2C)
        films = []
        offset = 0
        for width in self.widths:
            films.append((film[:, :, offset:offset + width], film[:, :, offset + width:offset + 2 * width]))
            offset += 2 * width
        x = sample
        skips = []
        i = 0
        for (first, second), down in zip(self.down, self.downsample):
            x = first(x, *films[i])
            x = second(x, *films[i + 1])
            i += 2
            skips.append(x)
            x = down(x)
        for block in self.mid:
            x = block(x, *films[i])
            i += 1
        for (first, second), up in zip(self.up, self.upsample):
            x = torch.cat([x, skips.pop()], dim=2)
            x = first(x, *films[i])
            x = second(x, *films[i + 1])
            i += 2
            x = up(x)
        return self.final(self.final_block(x))
