"""Test-time repair of colliding candidates: a few gradient steps on the sphere model.

A candidate is keypoints joined by straight segments. Its cost is the squared penetration of the
outer spheres (:mod:`nicol_drake.collision.spheres`) into the obstacles the sphere tier knows (the scene's
cuboids, the table plate, NICOL's fixed boxes; cylinders as their bounding boxes), sampled along
every segment, plus a small path-length term and a joint-limit term; the inner keypoints move
(start and goal stay) by Adam steps through a differentiable forward kinematics in torch. The
repaired candidate is only a proposal: the certified check decides, as for any other candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..learning.sphere_cost import SphereCost
from ..robot import ARM_LOWER, ARM_UPPER


@dataclass(frozen=True)
class RepairSettings:
    """steps: Adam steps (0: no repair). lr: step size (rad). margin: clearance (m) the cost asks
    for beyond contact. length_weight: weight of the squared segment lengths. samples_per_rad:
    samples of each segment per radian of joint motion (at least 2 per segment)."""

    steps: int = 20
    lr: float = 0.04
    margin: float = 0.02
    length_weight: float = 0.05
    samples_per_rad: float = 8.0
    #: The cost's sphere-box pairs are the ones within ``margin + pair_slack`` (m) of contact,
    #: chosen again every ``pair_refresh`` steps (the cost only proposes: the certified check
    #: decides); ``pair_refresh`` 0: every pair at every step.
    pair_slack: float = 0.1
    pair_refresh: int = 5


def repair(tier, candidates: list[np.ndarray], settings: RepairSettings, cost: SphereCost | None = None) -> list[np.ndarray]:
    """Move the inner keypoints of each candidate (K_i, 8) out of collision; start and goal stay.

    All candidates move together: one cost over the samples of every candidate's segments (each
    sample a fixed linear mix of two keypoints: one matrix product from the keypoints), one Adam
    over every inner keypoint. The candidates' terms share no keypoint and Adam works element by
    element, so each candidate moves as it would alone (tested)."""
    import torch

    if settings.steps <= 0 or not candidates:
        return [np.asarray(c, float).copy() for c in candidates]
    cost = cost or SphereCost(tier)
    cands = []
    for cand in candidates:
        cand = np.asarray(cand, float)
        if len(cand) <= 2:  # a straight line has nothing to move: add a midpoint to bend it
            cand = np.vstack([cand[0], (cand[0] + cand[-1]) / 2, cand[-1]])
        cands.append(cand)
    sizes = [len(c) for c in cands]
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    points0 = np.vstack(cands)
    inner_rows = np.concatenate([np.arange(a + 1, b - 1) for a, b in zip(offsets[:-1], offsets[1:])])
    fixed_rows = np.setdiff1d(np.arange(len(points0)), inner_rows)
    # samples = mix @ points: each segment's samples (linspace 0..1, at least 2), candidate by candidate;
    # pairs: the two ends of each segment, for the length term
    mix_rows, seg_a = [], []
    for a, cand in zip(offsets[:-1], cands):
        seg = np.linalg.norm(np.diff(cand, axis=0), axis=1)
        for i, length in enumerate(seg):
            n = max(2, int(np.ceil(length * settings.samples_per_rad)))
            f = np.linspace(0, 1, n)
            m = np.zeros((n, len(points0)))
            m[:, a + i], m[:, a + i + 1] = 1 - f, f
            mix_rows.append(m)
            seg_a.append(a + i)
    mix = torch.tensor(np.vstack(mix_rows), dtype=torch.float32)
    seg_a = torch.tensor(seg_a, dtype=torch.long)
    fixed = torch.tensor(points0[fixed_rows], dtype=torch.float32)
    inner = torch.tensor(points0[inner_rows], dtype=torch.float32, requires_grad=True)
    where_fixed = torch.tensor(fixed_rows, dtype=torch.long)
    where_inner = torch.tensor(inner_rows, dtype=torch.long)
    opt = torch.optim.Adam([inner], lr=settings.lr)
    pairs = None
    for step in range(settings.steps):
        points = torch.zeros(len(points0), points0.shape[1]).index_copy(0, where_fixed, fixed).index_copy(
            0, where_inner, inner)
        samples = mix @ points
        if settings.pair_refresh <= 0:
            collide = cost.penetration(samples, settings.margin).sum()
        else:
            if step % settings.pair_refresh == 0:
                pairs = cost.near_pairs(samples, settings.margin + settings.pair_slack)
            collide = cost.pair_penetration(samples, pairs, settings.margin)
        loss = (collide
                + settings.length_weight * (points[seg_a + 1] - points[seg_a]).pow(2).sum()
                + 10.0 * cost.limits(inner).sum())
        opt.zero_grad()
        loss.backward()
        opt.step()
    moved = points0.copy()
    moved[inner_rows] = inner.detach().numpy()
    return [np.clip(moved[a:b], ARM_LOWER, ARM_UPPER) for a, b in zip(offsets[:-1], offsets[1:])]


__all__ = ["RepairSettings", "repair"]
