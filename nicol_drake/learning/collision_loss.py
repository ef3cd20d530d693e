"""A collision term for training: the predicted clean plan's penetration into its own scene.

The denoising loss alone lets a scene-conditioned model ignore the scene (docs/decisions.md): the
average plan of a start and goal lowers it almost as well. This term asks
the model's clean-plan estimate ``x0_hat`` (from its output at step ``t``) to stay out of the
sample's cuboids, which only a model that reads the scene can do. Per sample, the inner spheres
of the sphere model (:mod:`nicol_drake.collision.spheres`: inside the links, so a sphere in a cuboid is a
collision, and the dataset's own plans cost nothing) at the start and the 16 predicted
configurations, and optionally at points in between, are tested against the scene's cuboids
(padded per scene to the most cuboids of any): the mean over those configurations of
``sum relu(margin - distance)^2`` (m^2). The model weights it by ``abar_t``
(``TrainConfig.collision_weight``), so the blurry estimates of the noisiest steps count little.
"""

from __future__ import annotations

import numpy as np
import torch

from ..collision.spheres import SphereModel
from ..errors import InputError
from ..validate import integer
from .sphere_cost import SphereCost


class SceneCollisionLoss:
    """``loss(plans (B, H, 8) rad, start (B, 8) rad, scene_index (B,)) -> (B,)`` for the scenes of a
    dataset (``{index: Scene}``, e.g. ``PlanDataset.scenes``). Not a module: nothing of it is
    saved with a checkpoint."""

    def __init__(self, scenes: dict, *, margin: float = 0.0, samples_per_segment: int = 1, spheres: str = "inner",
                 device="cpu"):

        if not scenes:
            raise InputError("scenes: expected at least one scene")
        integer("samples_per_segment", samples_per_segment, low=1, numpy=False, error=InputError)
        if spheres not in ("inner", "outer"):
            raise InputError(f"spheres: expected 'inner' or 'outer', got {spheres!r}")
        model = SphereModel.load()

        self.fk = SphereCost(model=model, spheres=spheres)  # forward kinematics of those spheres
        body = getattr(model, f"{spheres}_body")
        self.margin = float(margin)
        self.samples_per_segment = samples_per_segment
        n = max(int(k) for k in scenes) + 1
        most = max(1, max(len(s.cuboids) for s in scenes.values()))
        R = np.tile(np.eye(3), (n, most, 1, 1))
        p = np.zeros((n, most, 3))
        half = np.zeros((n, most, 3))
        valid = np.zeros((n, most))
        for k, scene in scenes.items():
            for j, c in enumerate(scene.cuboids):
                R[int(k), j] = c.pose().rotation().matrix()
                p[int(k), j] = c.translation
                half[int(k), j] = np.asarray(c.size) / 2
                valid[int(k), j] = 1.0
        self.known = torch.zeros(n, dtype=torch.bool)
        self.known[[int(k) for k in scenes]] = True
        to = dict(dtype=torch.float32, device=device)
        self.R, self.p, self.half = (torch.tensor(a, **to) for a in (R, p, half))
        self.valid = torch.tensor(valid, **to)
        checked = model.scene_mask[body]  # spheres of bodies checked against the scene
        self.sphere = torch.tensor(np.flatnonzero(checked), dtype=torch.long, device=device)
        self.to(device)

    def to(self, device) -> "SceneCollisionLoss":
        """Move the arrays to ``device`` (done for the plans' device on each call)."""
        device = torch.device(device)
        for name in ("R", "p", "half", "valid", "sphere"):
            setattr(self, name, getattr(self, name).to(device))
        for name in ("X_WBase", "X_PF", "axes", "body", "centre", "radius"):
            setattr(self.fk, name, getattr(self.fk, name).to(device))
        self.device = device
        return self

    def configurations(self, plans: torch.Tensor, start: torch.Tensor) -> torch.Tensor:
        """(B, K, 8): the start, then per segment ``samples_per_segment`` points from its start
        (the keypoints and points between them), then the last keypoint."""
        pts = torch.cat([start[:, None], plans], dim=1)  # (B, H + 1, 8)
        k = self.samples_per_segment
        frac = torch.arange(k, dtype=pts.dtype, device=pts.device) / k
        a, b = pts[:, :-1], pts[:, 1:]
        inner = a[:, :, None] + frac[None, None, :, None] * (b - a)[:, :, None]  # (B, H, k, 8)
        return torch.cat([inner.reshape(pts.shape[0], -1, 8), pts[:, -1:]], dim=1)

    def __call__(self, plans: torch.Tensor, start: torch.Tensor, scene_index: torch.Tensor) -> torch.Tensor:
        if plans.ndim != 3 or plans.shape[2] != 8 or start.shape != (plans.shape[0], 8):
            raise InputError(f"plans, start: expected (B, H, 8) and (B, 8), got {tuple(plans.shape)} and "
                             f"{tuple(start.shape)}")
        if plans.device != self.device:
            self.to(plans.device)
        scene_index = scene_index.long().reshape(-1).to(self.device)
        if scene_index.numel() != plans.shape[0]:
            raise InputError(f"scene_index: expected {plans.shape[0]} entries, got {scene_index.numel()}")
        if (scene_index < 0).any() or (scene_index >= len(self.known)).any() or not self.known[scene_index.cpu()].all():
            raise InputError("scene_index: names a scene this loss was not given")
        Q = self.configurations(plans, start)  # (B, K, 8)
        batch, count = Q.shape[:2]
        W = self.fk.sphere_centres(Q.reshape(-1, 8))[:, self.sphere]  # (B K, S, 3)
        W = W.reshape(batch, count, -1, 3)
        R, p, half = self.R[scene_index], self.p[scene_index], self.half[scene_index]  # (B, M, ...)
        # every sphere centre in every cuboid's frame, R^T (w - p) = w R - p R, as one batched product
        W = W.reshape(batch, 1, -1, 3)  # (B, 1, K S, 3)
        local = W @ R - (p[:, :, None, :] @ R)  # (B, M, K S, 3)
        q = local.abs() - half[:, :, None]
        outside = torch.linalg.norm(torch.clamp(q, min=0.0), dim=-1)
        inside = torch.clamp(q.max(dim=-1).values, max=0.0)
        spheres = self.sphere.numel()
        d = (outside + inside).reshape(batch, -1, count, spheres) - self.fk.radius[self.sphere]
        pen = torch.relu(self.margin - d) ** 2 * self.valid[scene_index][:, :, None, None]
        return pen.sum(dim=(1, 3)).mean(dim=1)


__all__ = ["SceneCollisionLoss"]
