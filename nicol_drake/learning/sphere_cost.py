"""The sphere model's forward kinematics and its penetration into box obstacles, differentiable
(torch): the cost of test-time repair (:mod:`nicol_drake.planning.repair`) and of the training's
scene-collision loss (:mod:`.collision_loss`). torch is imported when a cost is made."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..robot import ARM_LOWER, ARM_UPPER


class SphereCost:
    """Penetration of the outer spheres into the sphere tier's box obstacles, in torch.

    ``SphereCost(tier)``: the outer spheres of ``tier.model`` against ``tier``'s boxes.
    ``SphereCost(model=sphere_model, spheres="inner")``: the forward kinematics of a
    :class:`~nicol_drake.collision.spheres.SphereModel`'s outer or inner spheres alone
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
        """The current boxes of ``tier`` (its fixed boxes and scene cuboids; cylinders boxed; the
        boxes of its point clusters)."""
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
        points = getattr(tier, "points", None)
        if points is not None and len(points.fine_radius):
            # point balls: each fine cluster's box of its balls (a cost, not a proof)
            n = len(points.fine_radius)
            R.append(np.repeat(np.eye(3)[None], n, axis=0))
            p.append((points.fine_lo + points.fine_hi) / 2)
            half += list((points.fine_hi - points.fine_lo) / 2)
            mask.append(np.repeat(m.scene_mask[None], n, axis=0))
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
