"""The keypoint diffusion model: the denoising loss and conditional sampling of plans.

Only the mathematics lives here. The planning loop (interpolate, check collisions, continue from
the last configuration, fall back to a numeric planner) sits on top of :meth:`sample`.

Inputs and outputs are in radians: plans ``(B, 16, 8)``, start and goal ``(B, 8)``, optional
point clouds ``(B, N, 3)`` (m, world frame). The global condition is
``concat(normalise(start), normalise(goal)[, encoder(point_cloud)][, line_encoder(line_features)])``
(line features: :mod:`nicol_drake.collision.line_features`, per query, ``(B, line_feature_dim)``).
"""

from __future__ import annotations

import warnings

import torch
import torch.nn.functional as F
from torch import nn

from ..errors import InputError
from ..validate import integer
from .config import ModelConfig
from .normalizer import JointNormalizer
from .pointnet import PointNetEncoder
from .schedulers import NoiseSchedule, randn_like
from .unet1d import ConditionalUnet1D

SAMPLERS = ("ddim", "ddpm")
#: DDIM steps when ``sample(steps=None)``; DDPM runs all training steps.
DEFAULT_DDIM_STEPS = 10


class _TraceCache(dict):
    """The model's TorchScript traces of its U-Net, by input signature (see ``traced`` in
    :meth:`KeypointDiffusionModel.sample`), and the U-Net's parameter versions they were made
    from (``weights``). Never copied or pickled: a copy traces afresh."""

    weights: tuple | None = None
    #: The U-Net's parameters the versions are read from, collected once per U-Net (walking
    #: the module tree for them costs ~1.5 ms, a seventh of an evaluation at batch 32).
    params: tuple = ()
    unet_id: int | None = None

    def __deepcopy__(self, memo):
        return _TraceCache()

    def __reduce__(self):
        return (_TraceCache, ())


def _new_encoder(config: ModelConfig) -> nn.Module:
    if config.scene_encoder == "voxel":
        from .voxel import VoxelEncoder

        return VoxelEncoder(config.point_cloud_embed_dim)
    return PointNetEncoder(config.point_cloud_embed_dim)


class KeypointDiffusionModel(nn.Module):
    """A conditional DDPM over ``(horizon, action_dim)`` plans.

    Submodules: ``unet`` (:class:`ConditionalUnet1D`), ``scheduler`` (:class:`NoiseSchedule`,
    no saved state), ``normalizer`` (:class:`JointNormalizer`, buffers saved with the weights) and,
    with ``config.use_point_cloud``, ``encoder`` (:class:`PointNetEncoder`, frozen if
    ``config.freeze_encoder``, or with ``config.scene_encoder == "voxel"`` a
    :class:`~nicol_drake.learning.voxel.VoxelEncoder` trained with the model). ``forward`` is :meth:`compute_loss`, so the model can be wrapped in
    ``DistributedDataParallel``.

    ``encoder`` is normally the encoder of a pre-trained
    :class:`~nicol_drake.learning.pointnet.PointCloudAutoencoder`; the model takes ownership of
    it (and freezes it if configured). Without one a fresh encoder is built, which a frozen
    configuration would leave at its random initial weights.
    """

    def __init__(self, config: ModelConfig | None = None, *, normalizer: JointNormalizer | None = None,
                 encoder: PointNetEncoder | None = None):
        super().__init__()
        self.config = config = config if config is not None else ModelConfig()
        self.normalizer = normalizer if normalizer is not None else JointNormalizer.from_limits()
        if self.normalizer.dim != config.action_dim:
            raise InputError(f"normalizer: has {self.normalizer.dim} joints, config.action_dim is "
                             f"{config.action_dim}")
        self.scheduler = NoiseSchedule(config.num_train_timesteps, config.beta_schedule,
                                       prediction_type=config.prediction_type, clip_sample=config.clip_sample)
        self.unet = ConditionalUnet1D(config.action_dim, config.global_cond_dim,
                                      step_embed_dim=config.step_embed_dim, down_dims=config.down_dims,
                                      kernel_size=config.kernel_size, n_groups=config.n_groups)
        self._traces = _TraceCache()
        if config.use_point_cloud:
            if encoder is None:
                encoder = _new_encoder(config)
            elif config.scene_encoder == "voxel":
                raise InputError("encoder: given, but config.scene_encoder is 'voxel' (built and trained with the model)")
            elif encoder.embed_dim != config.point_cloud_embed_dim:
                raise InputError(f"encoder: embeds to {encoder.embed_dim}, config.point_cloud_embed_dim is "
                                 f"{config.point_cloud_embed_dim}")
            if config.freeze_encoder:
                encoder.requires_grad_(False)
            self.encoder = encoder
        elif encoder is not None:
            raise InputError("encoder: given, but config.use_point_cloud is false")
        else:
            self.encoder = None
        # the query's line features (nicol_drake.collision.line_features) -> line_embed_dim, trained with the model
        self.line_encoder = None if not config.line_points else nn.Sequential(
            nn.Linear(config.line_feature_dim, 256), nn.Mish(), nn.Linear(256, config.line_embed_dim))

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device

    def train(self, mode: bool = True):
        """Like ``nn.Module.train``, but a frozen encoder stays in eval mode."""
        super().train(mode)
        self._traces.unet_id = None  # parameters collected again on the next traced call (they may be new)
        if mode:
            self._traces.clear()
        if self.encoder is not None and self.config.freeze_encoder:
            self.encoder.eval()
        return self

    def _denoiser(self, traced: bool, x: torch.Tensor, cond: torch.Tensor):
        """The U-Net, or with ``traced`` (in eval mode, without gradients) the TorchScript trace of
        its CPU re-layout (:class:`~nicol_drake.learning.fast_unet.FastUnet1D`) for inputs like
        ``x`` and ``cond``: traced once per signature and kept until the U-Net's weights change
        (the re-layout holds copies of them: in-place changes bump a parameter's version; a
        parameter replaced by a new tensor needs ``model.train()`` or ``model.eval()`` to be seen);
        any batch size. Where tracing fails, the U-Net itself."""
        if not traced or self.training or torch.is_grad_enabled():
            return self.unet
        cache = self._traces
        if cache.unet_id != id(self.unet):  # first call, new U-Net, or after train()/eval()
            params = tuple(self.unet.parameters())
            if len(params) != len(cache.params) or any(a is not b for a, b in zip(params, cache.params)):
                cache.clear()
                cache.weights = None
            cache.params, cache.unet_id = params, id(self.unet)
        version = tuple(p._version for p in cache.params)
        if cache.weights != version:  # new weights (load_state_dict, an update): rebuild
            cache.clear()
            cache.weights = version
        key = (x.device, x.dtype, tuple(x.shape[1:]), cond.shape[-1])
        net = cache.get(key)
        if net is None:
            from .fast_unet import FastUnet1D

            t = torch.zeros(x.shape[0], dtype=torch.long, device=x.device)
            try:
                with warnings.catch_warnings():
                    # torch.jit.trace's deprecation notice, and GroupNorm's batch-size check
                    # traced as a constant (it only raises for a batch of one group)
                    warnings.simplefilter("ignore")
                    net = torch.jit.trace(FastUnet1D(self.unet, self.config.horizon).eval(), (x, t, cond),
                                          check_trace=False)
            except Exception:  # noqa: BLE001 -- an untraceable build plans eagerly, as before
                net = self.unet
            cache[key] = net
        return net

    # -- inputs ---------------------------------------------------------------------------------------
    def _as_tensor(self, value, name: str, shape_tail: tuple, batch: int | None) -> torch.Tensor:
        x = torch.as_tensor(value, dtype=torch.float32, device=self.device)
        if x.ndim != 1 + len(shape_tail) or tuple(x.shape[1:]) != shape_tail:
            tail = ", ".join(str(s) for s in shape_tail)
            raise InputError(f"{name}: expected shape (B, {tail}), got {tuple(x.shape)}")
        if batch is not None and x.shape[0] != batch:
            raise InputError(f"{name}: batch size {x.shape[0]} differs from start's {batch}")
        if not torch.isfinite(x).all():
            raise InputError(f"{name}: contains NaN or inf")
        return x

    def _point_cloud(self, point_cloud, batch: int) -> torch.Tensor | None:
        """The cloud as (B, N, 3) or (1, N, 3) (one scene for the whole batch), validated."""
        if self.encoder is None:
            if point_cloud is not None:
                raise InputError("point_cloud: given, but the model was configured without point clouds")
            return None
        if point_cloud is None:
            raise InputError("point_cloud: required, the model is conditioned on point clouds")
        x = torch.as_tensor(point_cloud, dtype=torch.float32, device=self.device)
        return self._as_tensor(x, "point_cloud", (self.config.num_points, 3), 1 if x.shape[:1] == (1,) else batch)

    def embed_scene(self, point_cloud) -> torch.Tensor:
        """Scene embedding ``(B, point_cloud_embed_dim)`` of clouds (B, N, 3) (no grad if frozen or in eval mode)."""
        if self.encoder is None:
            raise InputError("point_cloud: the model was configured without point clouds")
        cloud = self._as_tensor(point_cloud, "point_cloud", (self.config.num_points, 3), None)
        if self.config.freeze_encoder or not self.training:
            with torch.no_grad():
                return self.encoder(cloud)
        return self.encoder(cloud)

    def _embedding(self, point_cloud, scene_embedding, batch: int) -> torch.Tensor | None:
        """(B, E) from a given embedding (frozen encoder only) or by encoding the clouds."""
        if scene_embedding is not None:
            if self.encoder is None:
                raise InputError("scene_embedding: given, but the model was configured without point clouds")
            if not self.config.freeze_encoder and self.training:
                raise InputError("scene_embedding: precomputed embeddings need a frozen encoder")
            emb = torch.as_tensor(scene_embedding, dtype=torch.float32, device=self.device)
            emb = self._as_tensor(emb, "scene_embedding", (self.config.point_cloud_embed_dim,),
                                  1 if emb.shape[:1] == (1,) else batch)
        else:
            cloud = self._point_cloud(point_cloud, batch)
            if cloud is None:
                return None
            emb = self.embed_scene(cloud)
        return emb.expand(batch, -1) if emb.shape[0] == 1 else emb

    def _line_embedding(self, line_features, batch: int) -> torch.Tensor | None:
        """(B, line_embed_dim) of the queries' line features (B, line_feature_dim), validated."""
        if self.line_encoder is None:
            if line_features is not None:
                raise InputError("line_features: given, but the model was configured without them (line_points 0)")
            return None
        if line_features is None:
            raise InputError("line_features: required, the model is conditioned on its queries' straight lines "
                             "(nicol_drake.collision.line_features)")
        x = self._as_tensor(line_features, "line_features", (self.config.line_feature_dim,), batch)
        return self.line_encoder(x)

    def global_condition(self, start: torch.Tensor, goal: torch.Tensor,
                         point_cloud: torch.Tensor | None = None, *,
                         scene_embedding: torch.Tensor | None = None, line_features=None) -> torch.Tensor:
        """``(B, global_cond_dim)`` from radians ``start``, ``goal`` (B, D), a cloud (B or 1, N, 3)
        or its embedding (B or 1, E), and the queries' line features (B, F)."""
        parts = [self.normalizer.normalize(start), self.normalizer.normalize(goal)]
        emb = self._embedding(point_cloud, scene_embedding, start.shape[0])
        if emb is not None:
            parts.append(emb)
        line = self._line_embedding(line_features, start.shape[0])
        if line is not None:
            parts.append(line)  # last: a model grown with it keeps its other columns (train.grow_scene_model)
        return torch.cat(parts, dim=-1)

    # -- training -------------------------------------------------------------------------------------
    def compute_loss(self, start, goal, target, point_cloud=None, *, scene_embedding=None,
                     generator: torch.Generator | None = None, collision=None, scene_index=None,
                     collision_weight: float = 0.0, collision_samples: int = 32,
                     line_features=None) -> torch.Tensor:
        """Denoising loss (scalar): MSE between the network output and the noise (or the plan).

        ``start``, ``goal`` (B, D), ``target`` (B, horizon, D) in radians, ``point_cloud``
        (B, num_points, 3) or None. Timesteps are uniform in [0, T); timesteps and noise come from
        ``generator`` (on its device) when given.

        With ``collision`` (a :class:`~nicol_drake.learning.collision_loss.SceneCollisionLoss`) and
        ``collision_weight`` > 0, the first ``collision_samples`` samples add ``collision_weight``
        times the mean of ``abar_t`` x the penetration of their clean-plan estimate into their
        scene (``scene_index`` (B,)).
        """
        cfg = self.config
        start = self._as_tensor(start, "start", (cfg.action_dim,), None)
        batch = start.shape[0]
        goal = self._as_tensor(goal, "goal", (cfg.action_dim,), batch)
        target = self._as_tensor(target, "target", (cfg.horizon, cfg.action_dim), batch)
        cond = self.global_condition(start, goal, point_cloud, scene_embedding=scene_embedding,
                                     line_features=line_features)
        x0 = self.normalizer.normalize(target)
        gen_device = generator.device if generator is not None else x0.device
        timesteps = torch.randint(0, cfg.num_train_timesteps, (batch,), generator=generator,
                                  device=gen_device).to(x0.device)
        noise = randn_like(x0, generator)
        noisy = self.scheduler.add_noise(x0, noise, timesteps)
        prediction = self.unet(noisy, timesteps, cond)
        loss = F.mse_loss(prediction, self.scheduler.training_target(x0, noise))
        if collision is not None and collision_weight > 0:
            if scene_index is None:
                raise InputError("scene_index: the collision term needs each sample's scene")
            n = min(batch, int(collision_samples))
            t = timesteps[:n]
            plans = self.normalizer.unnormalize(self.scheduler.predict_x0(prediction[:n], t, noisy[:n]))
            abar = self.scheduler.alphas_cumprod.to(x0.device)[t]
            loss = loss + collision_weight * (abar * collision(plans, start[:n], scene_index[:n])).mean()
        return loss

    def forward(self, start, goal, target, point_cloud=None, *, scene_embedding=None, generator=None,
                line_features=None, **collision) -> torch.Tensor:
        """Same as :meth:`compute_loss` (``collision``: its collision-term arguments)."""
        return self.compute_loss(start, goal, target, point_cloud, scene_embedding=scene_embedding,
                                 generator=generator, line_features=line_features, **collision)

    # -- inference ------------------------------------------------------------------------------------
    @torch.no_grad()
    def refine(self, plans, start, goal, point_cloud=None, *, t_start: int = 20, steps: int = 1,
               generator: torch.Generator | None = None, scene_embedding=None, traced: bool = False,
               line_features=None) -> torch.Tensor:
        """Plans ``(B, horizon, D)`` (rad) noised to step ``t_start`` of the schedule and denoised
        again by ``steps`` DDIM steps of this model (SDEdit): how a one-step student's coarse plans
        are finished by their teacher. ``t_start`` in [0, num_train_timesteps). ``traced``: as in
        :meth:`sample`."""
        cfg = self.config
        start = self._as_tensor(start, "start", (cfg.action_dim,), None)
        batch = start.shape[0]
        goal = self._as_tensor(goal, "goal", (cfg.action_dim,), batch)
        plans = self._as_tensor(plans, "plans", (cfg.horizon, cfg.action_dim), batch)
        integer("t_start", t_start, low=0, high=cfg.num_train_timesteps - 1, numpy=False, error=InputError)
        integer("steps", steps, low=1, high=t_start + 1, numpy=False, error=InputError)
        cond = self.global_condition(start, goal, point_cloud, scene_embedding=scene_embedding,
                                     line_features=line_features)
        x0 = self.normalizer.normalize(plans)
        abar = self.scheduler.alphas_cumprod[t_start].to(x0.device)
        x = abar.sqrt() * x0 + (1 - abar).sqrt() * randn_like(x0, generator)
        timesteps = [int(round(t_start - i * (t_start + 1) / steps)) for i in range(steps)] + [-1]
        net = self._denoiser(traced, x, cond)
        for t, t_prev in zip(timesteps[:-1], timesteps[1:]):
            output = net(x, torch.full((batch,), t, device=x.device, dtype=torch.long), cond)
            x = self.scheduler.ddim_step(output, t, t_prev, x)
        return self.normalizer.unnormalize(x.clamp(-1.0, 1.0))

    @torch.no_grad()
    def sample(self, start, goal, point_cloud=None, *, sampler: str = "ddim", steps: int | None = None,
               generator: torch.Generator | None = None, scene_embedding=None, noise=None,
               traced: bool = False, line_features=None) -> torch.Tensor:
        """Plans ``(B, horizon, D)`` in radians for ``start``, ``goal`` (B, D) [and clouds (B or 1,
        N, 3), or their embedding (B or 1, E) from :meth:`embed_scene`].

        Starts from standard normal noise (drawn from ``generator`` on its device, so a seeded CPU
        generator reproduces samples on any device) and runs ``steps`` reverse steps of
        ``sampler``: ``"ddim"`` (deterministic, default ``config.sampling_steps`` or 10 steps) or
        ``"ddpm"`` (ancestral, default all ``num_train_timesteps`` steps as in the paper). The
        result is clipped to the normalised range [-1, 1] before un-normalising, i.e. inside the
        normaliser's bounds. ``noise`` (B, horizon, D), when given, is the starting noise.
        ``traced``: run the U-Net re-laid for CPUs (channels-last, every convolution one matrix
        product, :mod:`~nicol_drake.learning.fast_unet`) as a TorchScript trace, without Python's
        per-module overhead (``experiments/bench_model.py`` times it beside the eager U-Net); outputs
        equal the eager ones to float rounding.
        """
        if sampler not in SAMPLERS:
            raise InputError(f"sampler: expected one of {SAMPLERS}, got {sampler!r}")
        cfg = self.config
        start = self._as_tensor(start, "start", (cfg.action_dim,), None)
        batch = start.shape[0]
        goal = self._as_tensor(goal, "goal", (cfg.action_dim,), batch)
        if steps is None:
            steps = (cfg.sampling_steps or DEFAULT_DDIM_STEPS) if sampler == "ddim" else cfg.num_train_timesteps
        timesteps = self.scheduler.timesteps(steps)

        cond = self.global_condition(start, goal, point_cloud, scene_embedding=scene_embedding,
                                     line_features=line_features)
        if noise is not None:
            x = self._as_tensor(noise, "noise", (cfg.horizon, cfg.action_dim), batch).clone()
        else:
            x = randn_like(torch.empty(batch, cfg.horizon, cfg.action_dim, device=self.device), generator)
        net = self._denoiser(traced, x, cond)
        for t, t_prev in zip(timesteps[:-1], timesteps[1:]):
            output = net(x, torch.full((batch,), t, device=x.device, dtype=torch.long), cond)
            if sampler == "ddim":
                x = self.scheduler.ddim_step(output, t, t_prev, x)
            else:
                x = self.scheduler.ddpm_step(output, t, t_prev, x, generator=generator)
        return self.normalizer.unnormalize(x.clamp(-1.0, 1.0))
