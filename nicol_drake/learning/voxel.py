"""A scene encoder trained end to end with the diffusion model: the point cloud's occupancy grid
over the workspace, then a small 3-D CNN (``ModelConfig.scene_encoder = "voxel"``).

The PointNet of :mod:`.pointnet` is pre-trained as an autoencoder and frozen; its embedding
describes the whole cloud, and the diffusion model learned to treat it as a constant
(``experiments/bench_scene_sensitivity.py``). This encoder has nothing to pre-train: it is cheap enough
on a CPU (0.2 M weights on a 16 x 24 x 8 grid) to be trained with the denoising loss,
so its features are the ones the planner needs. The input is the same point cloud, so the
planners and the data are unchanged.
"""

from __future__ import annotations

import torch
from torch import nn

from ..errors import InputError

#: Workspace box the grid covers (world frame, m): the reach of the right arm over the table,
#: holding every cuboid of the scene families (their clouds span x 0.09..0.98, y -0.98..0.57,
#: z 0.80..1.33). Points outside are dropped.
GRID_LOWER = (0.0, -1.0, 0.78)
GRID_UPPER = (1.0, 0.6, 1.38)
#: Cells per axis: about 6-7.5 cm each, so a 2 cm board still marks the cells it passes through.
GRID_SHAPE = (16, 24, 8)


def occupancy(points: torch.Tensor, lower=GRID_LOWER, upper=GRID_UPPER, shape=GRID_SHAPE) -> torch.Tensor:
    """(B, 1, X, Y, Z) float: 1 where a cell holds a point of the cloud (B, N, 3), else 0."""
    if points.ndim != 3 or points.shape[-1] != 3:
        raise InputError(f"point_cloud: expected shape (B, N, 3), got {tuple(points.shape)}")
    lo = torch.as_tensor(lower, dtype=points.dtype, device=points.device)
    hi = torch.as_tensor(upper, dtype=points.dtype, device=points.device)
    dims = torch.as_tensor(shape, device=points.device)
    cell = torch.floor((points - lo) / (hi - lo) * dims).long()  # (B, N, 3)
    inside = ((cell >= 0) & (cell < dims)).all(dim=-1)
    flat = (cell[..., 0] * shape[1] + cell[..., 1]) * shape[2] + cell[..., 2]
    cells = shape[0] * shape[1] * shape[2]
    flat = torch.where(inside, flat, torch.full_like(flat, cells))  # outside: a spare cell, cut below
    grid = torch.zeros(points.shape[0], cells + 1, dtype=points.dtype, device=points.device)
    grid.scatter_(1, flat, 1.0)
    return grid[:, :cells].reshape(points.shape[0], 1, *shape)


class VoxelEncoder(nn.Module):
    """Point cloud ``(B, N, 3)`` -> embedding ``(B, embed_dim)`` through its occupancy grid.

    Conv3d(1, 16, 3, stride 2) -> GroupNorm -> ReLU -> Conv3d(16, 32, 3, stride 2) -> GroupNorm ->
    ReLU -> flatten -> Linear(embed_dim) -> LayerNorm. Order invariant (the grid is) and independent of ``N``.
    """

    def __init__(self, embed_dim: int = 128, *, n_groups: int = 8):
        super().__init__()
        self.embed_dim = embed_dim
        self.conv = nn.Sequential(
            nn.Conv3d(1, 16, 3, stride=2, padding=1), nn.GroupNorm(n_groups, 16), nn.ReLU(),
            nn.Conv3d(16, 32, 3, stride=2, padding=1), nn.GroupNorm(n_groups, 32), nn.ReLU(),
        )
        reduced = [(s + 3) // 4 for s in GRID_SHAPE]  # two stride-2 convolutions with padding 1
        # LayerNorm: features of unit scale, like the normalised start and goal beside them
        self.head = nn.Sequential(nn.Linear(32 * reduced[0] * reduced[1] * reduced[2], embed_dim),
                                  nn.LayerNorm(embed_dim))

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        features = self.conv(occupancy(points))
        return self.head(features.flatten(1))


__all__ = ["VoxelEncoder", "occupancy", "GRID_LOWER", "GRID_UPPER", "GRID_SHAPE"]
