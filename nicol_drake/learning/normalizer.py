"""Joint configurations to and from the network's range [-1, 1].

``normalize(q) = 2 (q - lower) / (upper - lower) - 1`` per joint. ``lower``/``upper`` are either
the arm's joint limits (kind ``"limits"``, the default) or the minimum/maximum over a dataset
(kind ``"data"``). They are buffers, so they travel in the model's state dict and thus in
``model.safetensors``; the kind is recorded in ``config.json``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ..errors import ConfigError, InputError
from ..robot import ARM_LOWER, ARM_UPPER

NORMALIZER_KINDS = ("limits", "data")


class JointNormalizer(nn.Module):
    """Per-joint affine map between radians and [-1, 1]; works on any ``(..., D)`` tensor."""

    def __init__(self, lower, upper, *, kind: str = "limits"):
        super().__init__()
        if kind not in NORMALIZER_KINDS:
            raise ConfigError(f"normalizer.kind: expected one of {NORMALIZER_KINDS}, got {kind!r}")
        lower = torch.as_tensor(np.asarray(lower, dtype=np.float32))
        upper = torch.as_tensor(np.asarray(upper, dtype=np.float32))
        if lower.ndim != 1 or lower.shape != upper.shape:
            raise InputError(f"normalizer: lower and upper must be (D,) vectors, got "
                             f"{tuple(lower.shape)} and {tuple(upper.shape)}")
        if not (torch.isfinite(lower).all() and torch.isfinite(upper).all()):
            raise InputError("normalizer: lower/upper contain NaN or inf")
        if (upper <= lower).any():
            raise InputError(f"normalizer: upper must exceed lower, got lower={lower.tolist()} "
                             f"upper={upper.tolist()}")
        self.kind = kind
        self.register_buffer("lower", lower.clone())
        self.register_buffer("upper", upper.clone())

    @classmethod
    def from_limits(cls, lower=ARM_LOWER, upper=ARM_UPPER) -> "JointNormalizer":
        """The default: the right arm's joint limits (rad)."""
        return cls(lower, upper, kind="limits")

    @classmethod
    def from_data(cls, samples, *, min_range: float = 1e-3) -> "JointNormalizer":
        """Minimum/maximum per joint over ``samples`` (..., D); ranges below ``min_range`` widen.

        A joint that never moves in the data would divide by zero; its range is widened
        symmetrically to ``min_range``.
        """
        arr = torch.as_tensor(samples, dtype=torch.float32)
        if arr.ndim < 1 or arr.numel() == 0:
            raise InputError(f"samples: expected a non-empty (..., D) array, got shape {tuple(arr.shape)}")
        flat = arr.reshape(-1, arr.shape[-1])
        if not torch.isfinite(flat).all():
            raise InputError("samples: contain NaN or inf")
        lower, upper = flat.min(dim=0).values, flat.max(dim=0).values
        pad = (min_range - (upper - lower)).clamp(min=0.0) / 2
        return cls(lower - pad, upper + pad, kind="data")

    @classmethod
    def empty(cls, dim: int, kind: str) -> "JointNormalizer":
        """A placeholder of the right shape whose buffers a state dict will overwrite."""
        return cls(-np.ones(dim), np.ones(dim), kind=kind)

    @property
    def dim(self) -> int:
        return int(self.lower.shape[0])

    def normalize(self, q: torch.Tensor) -> torch.Tensor:
        """Radians ``(..., D)`` -> normalised ``(..., D)`` (inside the range: [-1, 1])."""
        return 2.0 * (q - self.lower) / (self.upper - self.lower) - 1.0

    def unnormalize(self, x: torch.Tensor) -> torch.Tensor:
        """Normalised ``(..., D)`` -> radians ``(..., D)``."""
        return (x + 1.0) / 2.0 * (self.upper - self.lower) + self.lower

    def to_dict(self) -> dict:
        """JSON-ready description (the tensors themselves live in the state dict)."""
        return {"kind": self.kind, "dim": self.dim}

    def extra_repr(self) -> str:
        return f"kind={self.kind!r}, dim={self.dim}"
