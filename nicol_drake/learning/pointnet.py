"""The optional scene encoder: a PointNet, its MLP decoder, and the chamfer distance.

As in the paper, the encoder is a stack of three point-wise 1-D convolutions followed by a global
max pool; it is pre-trained as an autoencoder (with :class:`PointCloudDecoder`) on the chamfer
distance between the reconstructed and the input cloud, then used (usually frozen) to condition
the diffusion model.
"""

from __future__ import annotations

import torch
from torch import nn

from ..errors import InputError


def _check_cloud(points: torch.Tensor, name: str) -> None:
    if points.ndim != 3 or points.shape[-1] != 3:
        raise InputError(f"{name}: expected shape (B, N, 3), got {tuple(points.shape)}")


class PointNetEncoder(nn.Module):
    """Point cloud ``(B, N, 3)`` -> embedding ``(B, embed_dim)``, for any ``N``.

    Conv1d(3, 64) -> GroupNorm -> ReLU -> Conv1d(64, 128) -> GroupNorm -> ReLU ->
    Conv1d(128, embed_dim), then the maximum over the ``N`` points (order invariant). GroupNorm
    instead of BatchNorm keeps the encoder independent of batch statistics, so it behaves the
    same in training and inference and when frozen.
    """

    def __init__(self, embed_dim: int = 128, *, n_groups: int = 8):
        super().__init__()
        self.embed_dim = embed_dim
        self.layers = nn.Sequential(
            nn.Conv1d(3, 64, 1), nn.GroupNorm(n_groups, 64), nn.ReLU(),
            nn.Conv1d(64, 128, 1), nn.GroupNorm(n_groups, 128), nn.ReLU(),
            nn.Conv1d(128, embed_dim, 1),
        )

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        _check_cloud(points, "point_cloud")
        features = self.layers(points.transpose(1, 2))  # (B, embed_dim, N)
        return features.max(dim=2).values


class PointCloudDecoder(nn.Module):
    """Embedding ``(B, embed_dim)`` -> point cloud ``(B, n_points, 3)`` through an MLP."""

    def __init__(self, embed_dim: int = 128, n_points: int = 4096, *, hidden: tuple[int, ...] = (256, 512)):
        super().__init__()
        self.n_points = n_points
        layers, width = [], embed_dim
        for size in hidden:
            layers += [nn.Linear(width, size), nn.ReLU()]
            width = size
        layers.append(nn.Linear(width, 3 * n_points))
        self.mlp = nn.Sequential(*layers)

    def forward(self, embedding: torch.Tensor) -> torch.Tensor:
        return self.mlp(embedding).reshape(embedding.shape[0], self.n_points, 3)


class PointCloudAutoencoder(nn.Module):
    """Encoder + decoder: ``(B, N, 3)`` -> ``(B, n_points, 3)``; train it on :func:`chamfer_distance`."""

    def __init__(self, embed_dim: int = 128, n_points: int = 4096, *, hidden: tuple[int, ...] = (256, 512)):
        super().__init__()
        self.encoder = PointNetEncoder(embed_dim)
        self.decoder = PointCloudDecoder(embed_dim, n_points, hidden=hidden)

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return self.decoder(self.encoder(points))


@torch.no_grad()
def nearest_indices(query: torch.Tensor, reference: torch.Tensor, *,
                    max_elements: int = 1 << 24) -> torch.Tensor:
    """Index ``(B, N)`` of the nearest ``reference`` point (B, M, 3) for each ``query`` point (B, N, 3).

    Distances are computed in chunks of query points so that no more than about ``max_elements``
    pairwise distances exist at once (4096 x 4096 points at batch 32 would otherwise need 2 GiB).
    """
    batch, n, m = query.shape[0], query.shape[1], reference.shape[1]
    chunk = max(1, max_elements // max(1, batch * m))
    ref_sq = (reference * reference).sum(-1)  # (B, M)
    out = torch.empty(batch, n, dtype=torch.long, device=query.device)
    for start in range(0, n, chunk):
        q = query[:, start:start + chunk]
        dist = (q * q).sum(-1, keepdim=True) + ref_sq[:, None, :] - 2.0 * q @ reference.transpose(1, 2)
        out[:, start:start + chunk] = dist.argmin(dim=2)
    return out


def chamfer_distance(a: torch.Tensor, b: torch.Tensor, *, reduction: str = "mean",
                     max_elements: int = 1 << 24) -> torch.Tensor:
    """Symmetric chamfer distance between clouds ``a`` (B, N, 3) and ``b`` (B, M, 3).

    ``mean_i min_j |a_i - b_j|^2 + mean_j min_i |b_j - a_i|^2`` per cloud; ``reduction="mean"``
    averages over the batch (a scalar), ``"none"`` returns ``(B,)``. The nearest neighbours are
    found without autograd in memory-bounded chunks; the squared distances to them are then
    recomputed exactly with autograd, so the memory held for the backward pass is ``O(B (N + M))``
    and identical clouds give exactly 0.
    """
    _check_cloud(a, "a")
    _check_cloud(b, "b")
    if a.shape[0] != b.shape[0]:
        raise InputError(f"b: batch size {b.shape[0]} differs from a's {a.shape[0]}")
    if reduction not in ("mean", "none"):
        raise InputError(f"reduction: expected 'mean' or 'none', got {reduction!r}")
    idx_ab = nearest_indices(a, b, max_elements=max_elements)  # (B, N) into b
    idx_ba = nearest_indices(b, a, max_elements=max_elements)  # (B, M) into a
    nearest_b = torch.gather(b, 1, idx_ab[..., None].expand(-1, -1, 3))
    nearest_a = torch.gather(a, 1, idx_ba[..., None].expand(-1, -1, 3))
    per_cloud = ((a - nearest_b) ** 2).sum(-1).mean(1) + ((b - nearest_a) ** 2).sum(-1).mean(1)
    return per_cloud.mean() if reduction == "mean" else per_cloud
