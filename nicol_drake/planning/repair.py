"""Test-time repair of colliding candidates: a few gradient steps on the sphere model.

A candidate is keypoints joined by straight segments. Its cost is the squared penetration of the
outer spheres (:mod:`nicol_drake.spheres`) into the obstacles the sphere tier knows (the scene's
cuboids, the table plate, NICOL's fixed boxes; cylinders as their bounding boxes), sampled along
every segment, plus a small path-length term and a joint-limit term; the inner keypoints move
(start and goal stay) by Adam steps through a differentiable forward kinematics in torch. The
repaired candidate is only a proposal: the certified check decides, as for any other candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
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


class SphereCost:
    """Penetration of the outer spheres into the sphere tier's box obstacles, in torch.

    ``SphereCost(tier)``: the outer spheres of ``tier.model`` against ``tier``'s boxes.
    ``SphereCost(model=sphere_model, spheres="inner")``: the forward kinematics of a
    :class:`~nicol_drake.spheres.SphereModel`'s outer or inner spheres alone
    (:meth:`sphere_centres`), without obstacles (the training loss brings its own)."""

    def __init__(self, tier=None, *, model=None, spheres: str = "outer"):
        import torch

        if (tier is None) == (model is None):
            raise InputError("SphereCost: expected a sphere tier or a sphere model (model=), not both or neither")
        if spheres not in ("inner", "outer"):
            raise InputError(f"spheres: expected 'inner' or 'outer', got {spheres!r}")
        m = tier.model if tier is not None else model
        self.torch = torch
        self.X_WBase = torch.tensor(m.X_WBase, dtype=torch.float32)
        self.X_PF = torch.tensor(m.X_PF, dtype=torch.float32)
        self.axes = torch.tensor(m.axes, dtype=torch.float32)
        self.body = torch.tensor(getattr(m, f"{spheres}_body"), dtype=torch.long)
        self.centre = torch.tensor(getattr(m, f"{spheres}_center"), dtype=torch.float32)
        self.radius = torch.tensor(getattr(m, f"{spheres}_radius"), dtype=torch.float32)
        self.lower = torch.tensor(ARM_LOWER, dtype=torch.float32)
        self.upper = torch.tensor(ARM_UPPER, dtype=torch.float32)
        if tier is not None:
            self.set_obstacles(tier)

    def set_obstacles(self, tier) -> None:
        """The current boxes of ``tier`` (its fixed boxes and scene cuboids; cylinders boxed)."""
        torch = self.torch
        m = tier.model
        R, p, half, mask = [m.fixed_R], [m.fixed_p], [], [m.fixed_mask]
        for t, prm in zip(m.fixed_type, m.fixed_param):
            half.append(prm if t == 0 else ([prm[0], prm[0], prm[1]] if t == 1 else [prm[0]] * 3))
        scene = getattr(tier, "scene", None)
        if scene is not None and scene.cuboids:
            R.append(np.array([c.pose().rotation().matrix() for c in scene.cuboids]))
            p.append(np.array([c.translation for c in scene.cuboids], float))
            half += [list(np.asarray(c.size) / 2) for c in scene.cuboids]
            mask.append(np.repeat(m.scene_mask[None], len(scene.cuboids), axis=0))
        self.R = torch.tensor(np.concatenate(R), dtype=torch.float32)
        self.p = torch.tensor(np.concatenate(p), dtype=torch.float32)
        self.half = torch.tensor(np.array(half, float).reshape(-1, 3), dtype=torch.float32)
        # (S, E): which sphere is checked against which box
        self.mask = torch.tensor(np.concatenate(mask)[:, m.outer_body].T, dtype=torch.float32)

    def sphere_centres(self, Q):
        """(N, S, 3) world centres of the outer spheres at configurations ``Q`` (N, 8)."""
        torch = self.torch
        n = Q.shape[0]
        T = self.X_WBase.expand(n, 4, 4)
        poses = []
        for k in range(8):
            x, y, z = self.axes[k]
            c, s = torch.cos(Q[:, k]), torch.sin(Q[:, k])
            C = 1 - c
            rot = torch.stack([torch.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], -1),
                               torch.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], -1),
                               torch.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], -1)], -2)
            Rk = torch.zeros(n, 4, 4, dtype=Q.dtype, device=Q.device)  # noqa: N806
            Rk[:, :3, :3] = rot
            Rk[:, 3, 3] = 1
            T = T @ self.X_PF[k] @ Rk
            poses.append(T)
        P = torch.stack(poses, 1)[:, self.body]  # (N, S, 4, 4)
        return (P[..., :3, :3] @ self.centre[None, :, :, None]).squeeze(-1) + P[..., :3, 3]

    def _box_distance(self, local, half, radius):
        """Signed distance from spheres (centres ``local`` in their box's frame, radii ``radius``)
        to boxes of half sizes ``half``: negative inside."""
        torch = self.torch
        q = local.abs() - half
        return torch.linalg.norm(torch.clamp(q, min=0), dim=-1) + torch.clamp(q.max(-1).values, max=0) - radius

    def distances(self, Q):
        """(N, S, E) signed distance of every outer sphere to every box at configurations ``Q``."""
        W = self.sphere_centres(Q)  # (N, S, 3)
        local = self.torch.einsum("eji,nsej->nsei", self.R, W[:, :, None, :] - self.p[None, None])
        return self._box_distance(local, self.half[None, None], self.radius[None, :, None])

    def penetration(self, Q, margin: float):
        """(N,) sum over checked sphere-box pairs of relu(margin - distance)^2."""
        return (self.torch.relu(margin - self.distances(Q)) ** 2 * self.mask[None]).sum((1, 2))

    def near_pairs(self, Q, cutoff: float):
        """(sample, sphere, box) index triples whose distance at ``Q`` (N, 8) is below ``cutoff``
        (m), among the checked pairs; no gradient."""
        torch = self.torch
        with torch.no_grad():
            return torch.nonzero((self.distances(Q) < cutoff) & (self.mask[None] > 0), as_tuple=True)

    def pair_penetration(self, Q, pairs, margin: float):
        """Sum of relu(margin - distance)^2 over the (sample, sphere, box) ``pairs`` at ``Q``."""
        torch = self.torch
        n, sph, e = pairs
        if not n.numel():
            return Q.sum() * 0.0
        W = self.sphere_centres(Q)[n, sph]  # (P, 3)
        local = torch.einsum("pji,pj->pi", self.R[e], W - self.p[e])
        return (torch.relu(margin - self._box_distance(local, self.half[e], self.radius[sph])) ** 2).sum()

    def limits(self, Q):
        torch = self.torch
        return (torch.relu(self.lower - Q) ** 2 + torch.relu(Q - self.upper) ** 2).sum(-1)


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


__all__ = ["RepairSettings", "SphereCost", "repair"]
