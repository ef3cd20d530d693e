"""Training the keypoint diffusion model: :func:`train`, its loop and its :class:`TrainResult`.

``train`` writes into ``out_dir``::

    log.csv                        step, epoch, lr, train_loss, val_loss (blank between evaluations)
    loss.png                       the loss curves
    checkpoints/step_XXXXXX/       the latest ``keep_checkpoints`` training checkpoints
    final/                         the exported model (EMA weights), via ``save_checkpoint``

Calling ``train`` again with the same ``out_dir`` resumes from the latest checkpoint: weights,
optimizer moments, EMA and step are restored, and because the data order (a sampler seeded with
``seed`` and keyed by epoch) and the per-step noise (a generator seeded from ``seed``, step and
rank) are functions of the step, the resumed run continues exactly where the first one was.
Raising ``steps`` on resume stretches the cosine schedule over the new total.

Under ``torchrun`` (``WORLD_SIZE`` > 1) the model is wrapped in ``DistributedDataParallel``
(gloo on CPU, nccl on CUDA), each rank reads its shard through a ``DistributedSampler`` and gets
``batch_size / WORLD_SIZE`` samples per step; only rank 0 writes files.

The parts live in their own modules: the settings in :mod:`.train_config`, AdamW and the LR
schedule in :mod:`.optim`, the process group and device in :mod:`.distributed`, the batches and
per-step seeds in :mod:`.train_data`, the checkpoint layout and resume in
:mod:`.train_checkpoint`, ``log.csv`` and ``loss.png`` in :mod:`.train_log`. ``TrainConfig``,
``latest_checkpoint`` and ``read_log`` are re-exported here.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import torch

from ..errors import ConfigError
from .checkpoint import save_checkpoint
from .config import ModelConfig
from .distributed import DistInfo, barrier, finish_distributed, init_distributed, mean_over_ranks, resolve_device
from .ema import EMAModel
from .model import KeypointDiffusionModel
from .normalizer import JointNormalizer
from .optim import lr_factor, make_optimizer, set_lr
from .pointnet import PointNetEncoder
from .train_checkpoint import (
    latest_checkpoint,
    latest_readable_checkpoint,
    load_training_checkpoint,
    prune_checkpoints,
    remove_stale_temporaries,
    save_training_checkpoint,
)
from .train_config import TrainConfig
from .train_data import epoch_batches, step_seed, to_device
from .train_log import append_log, plot_losses, prepare_log, read_log

logger = logging.getLogger(__name__)

__all__ = ["train", "evaluate", "TrainResult", "TrainConfig", "latest_checkpoint", "read_log"]


@dataclass
class TrainResult:
    """What one call of :func:`train` did (on this rank)."""

    out_dir: Path
    final_dir: Path
    #: Step the call started from (0, or the checkpoint it resumed).
    start_step: int
    #: Step reached.
    end_step: int
    #: This rank's training loss of every step run by this call.
    losses: list[float] = field(default_factory=list)
    #: ``(step, validation loss)`` of every evaluation of this call (rank 0 only).
    val_losses: list[tuple[int, float]] = field(default_factory=list)
    rank: int = 0
    world_size: int = 1


@torch.no_grad()
def evaluate(model: KeypointDiffusionModel, dataset, *, batch_size: int, seed: int,
             device: torch.device, num_workers: int = 0) -> float:
    """Mean denoising loss of ``model`` over ``dataset`` with fixed (seeded) timesteps and noise."""
    from torch.utils.data import DataLoader

    generator = torch.Generator(device=device)
    generator.manual_seed(seed)
    total, count = 0.0, 0
    for batch in DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=num_workers):
        batch = to_device(batch, device)
        n = batch["start"].shape[0]
        loss = model.compute_loss(batch["start"], batch["goal"], batch["target"], batch.get("point_cloud"),
                                  scene_embedding=batch.get("scene_embedding"), generator=generator,
                                  line_features=batch.get("line_features"))
        total += float(loss) * n
        count += n
    return total / max(count, 1)


def _init_record(init_from) -> dict:
    """Where a fine-tuned run's first weights came from: the checkpoint as given (a directory or a
    shipped name) and its files' SHA-256."""
    from .checkpoint import read_checkpoint_config, resolve_checkpoint

    directory = resolve_checkpoint(init_from)
    _, data = read_checkpoint_config(directory)
    return {"checkpoint": str(init_from), "files": data.get("files")}


def _init_weights(model: KeypointDiffusionModel, model_config: ModelConfig, init_from) -> dict:
    """Copy a checkpoint's weights (normaliser and encoder included) into ``model``. A start/goal
    checkpoint (no point cloud) of the same architecture also initialises a scene-conditioned
    ``model`` (:func:`grow_scene_model`): the model then starts as the start/goal model exactly."""
    from .checkpoint import load_checkpoint

    source = load_checkpoint(init_from)
    mine, theirs = model_config.to_dict(), source.config.to_dict()
    differ = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
    added = set(differ) - set(_CONDITION_KEYS)
    if differ and not added and _conditions(source.config) < _conditions(model_config) \
            and all(theirs.get(k) is None for k in _LINE_KEYS if k in differ):
        grow_scene_model(model, source)
        return {**_init_record(init_from), "grown": "the added conditions' FiLM weights zero"}
    if differ:
        raise ConfigError(f"init_from: {init_from!r} has another model config (differs in "
                          + ", ".join(f"{k}: {theirs.get(k)!r} vs {mine.get(k)!r}" for k in differ) + ")")
    model.load_state_dict(source.state_dict())
    return _init_record(init_from)


#: Model-config keys of the optional conditions (point cloud, line features).
_LINE_KEYS = ("line_points", "line_cap", "line_embed_dim")
_CONDITION_KEYS = ("use_point_cloud",) + _LINE_KEYS


def _conditions(config: ModelConfig) -> set:
    """The optional conditions a model config has: ``{"point_cloud", "line"}`` or a subset."""
    return {name for name, on in (("point_cloud", config.use_point_cloud), ("line", bool(config.line_points))) if on}


def grow_scene_model(model: KeypointDiffusionModel, source: KeypointDiffusionModel) -> None:
    """Initialise ``model`` from ``source``, the same architecture with fewer conditions (a
    start/goal model grown into a point-cloud model, or into one conditioned on its queries' line
    features, :mod:`nicol_drake.collision.line_features`): every weight copied, and in each FiLM layer's
    linear map the columns that read the added embeddings set to zero, so that ``model`` predicts
    what ``source`` predicts whatever the scene, and training starts from the source rather than
    below it. ``model``'s new encoders are left as they are."""
    if not _conditions(source.config) < _conditions(model.config):
        raise ConfigError("init_from: growing a scene model needs a start/goal source (or one without the "
                          "conditions it adds) and a model with a point cloud or line features")
    theirs = source.state_dict()
    mine = model.state_dict()  # the model's own tensors: copied into in place
    grown = 0
    with torch.no_grad():
        for name, value in theirs.items():
            if name not in mine:
                raise ConfigError(f"init_from: the scene model has no weight {name!r}")
            target = mine[name]
            if target.shape == value.shape:
                target.copy_(value)
            elif target.dim() == 2 and target.shape[0] == value.shape[0] and target.shape[1] > value.shape[1]:
                target.zero_()  # the global condition is [step, start, goal, embeddings]: the added columns last
                target[:, : value.shape[1]] = value
                grown += 1
            else:
                raise ConfigError(f"init_from: weight {name!r} is {tuple(value.shape)}, the scene model's "
                                  f"{tuple(target.shape)}")
    if not grown:
        raise ConfigError("init_from: no FiLM layer reads the added condition")


# -- the loop -----------------------------------------------------------------------------------------
def train(model_config: ModelConfig, train_config: TrainConfig, train_dataset, val_dataset, out_dir,
          command: str, *, extra_config: dict | None = None, normalizer: JointNormalizer | None = None,
          encoder: PointNetEncoder | None = None, init_from=None, collision=None) -> TrainResult:
    """Train (or resume training) a :class:`KeypointDiffusionModel`; return a :class:`TrainResult`.

    ``train_dataset``/``val_dataset`` (``val_dataset`` may be None) are map-style torch datasets
    yielding dicts ``{"start": (8,), "goal": (8,), "target": (16, 8)[, "point_cloud": (N, 3)]}``
    of float32 radians/metres. ``command`` (the command line that started training) and
    ``extra_config`` (e.g. ``{"dataset_manifest_hash": ...}``; a dataset's ``manifest_hash``
    attribute is recorded too) go into every ``config.json``. ``normalizer`` defaults to the
    joint limits; ``encoder`` is an optional pre-trained PointNet.

    ``init_from`` (a checkpoint directory or shipped name) fine-tunes: a fresh run starts from
    that checkpoint's weights (its EMA weights, normaliser and encoder included) instead of a
    random initialisation; its model config must equal ``model_config`` (a clear error
    otherwise). A resumed run ignores it (the training checkpoint holds the weights).

    ``collision`` (a :class:`~nicol_drake.learning.collision_loss.SceneCollisionLoss` over the
    training scenes) adds the collision term when ``train_config.collision_weight`` > 0; batches
    then need ``scene_index``. The validation loss stays the denoising loss alone.
    """
    if not isinstance(model_config, ModelConfig):
        raise ConfigError(f"model_config: expected a ModelConfig, got {type(model_config).__name__}")
    if not isinstance(train_config, TrainConfig):
        raise ConfigError(f"train_config: expected a TrainConfig, got {type(train_config).__name__}")
    if train_config.collision_weight > 0 and collision is None:
        raise ConfigError("collision_weight: > 0, but no collision loss was given (the training scenes)")
    if len(train_dataset) == 0:
        raise ConfigError("train_dataset: is empty")
    cfg = train_config
    requested = "cuda" if cfg.device == "auto" and torch.cuda.is_available() else cfg.device
    dist_info = init_distributed(requested)
    try:
        return _train(model_config, cfg, train_dataset, val_dataset, Path(out_dir), command, extra_config,
                      normalizer, encoder, dist_info, init_from, collision)
    finally:
        finish_distributed(dist_info)


def _train(model_config, cfg, train_dataset, val_dataset, out_dir, command, extra_config, normalizer,
           encoder, dist_info: DistInfo, init_from=None, collision=None) -> TrainResult:
    from torch.utils.data import DataLoader, DistributedSampler
    from tqdm import tqdm

    if cfg.batch_size % dist_info.world_size:
        raise ConfigError(f"batch_size: {cfg.batch_size} is not divisible by WORLD_SIZE={dist_info.world_size}")
    per_rank_batch = cfg.batch_size // dist_info.world_size
    if cfg.warmup_steps >= cfg.steps:
        logger.warning("warmup_steps (%d) >= steps (%d): the learning rate never leaves its warm-up ramp "
                       "(it reaches %.2g of lr at the last step)", cfg.warmup_steps, cfg.steps,
                       lr_factor(cfg.steps - 1, cfg.warmup_steps, cfg.steps))
    device = resolve_device(cfg.device, dist_info)
    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    checkpoints_dir = out_dir / "checkpoints"
    log_path = out_dir / "log.csv"
    final_dir = out_dir / "final"
    if dist_info.is_main:
        out_dir.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(checkpoints_dir)

    torch.manual_seed(cfg.seed)
    model = KeypointDiffusionModel(model_config, normalizer=normalizer, encoder=encoder).to(device)
    resume_dir = latest_readable_checkpoint(checkpoints_dir)  # a truncated newest one: the one before
    init_info = None
    if init_from is not None:
        init_info = _init_weights(model, model_config, init_from) if resume_dir is None else \
            _init_record(init_from)
    optimizer = make_optimizer(model, cfg)
    ema = EMAModel(model, max_decay=cfg.ema_max_decay, power=cfg.ema_power)

    start_step = 0
    if resume_dir is not None:
        start_step = load_training_checkpoint(resume_dir, model, ema, optimizer, model_config)
        logger.info("resuming %s at step %d", resume_dir, start_step)
    model.train()

    extra = {"command": command, "train_config": cfg.to_dict(),
             "dataset": {"train_size": len(train_dataset),
                         "val_size": len(val_dataset) if val_dataset is not None else 0,
                         "manifest_hash": getattr(train_dataset, "manifest_hash", None)},
             **dict(extra_config or {})}
    if init_info is not None:
        extra["init_from"] = init_info
    if dist_info.is_main:
        prepare_log(log_path, start_step)

    network = model
    if dist_info.world_size > 1:
        from torch.nn.parallel import DistributedDataParallel

        network = DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)

    sampler = DistributedSampler(train_dataset, num_replicas=dist_info.world_size, rank=dist_info.rank,
                                 shuffle=True, seed=cfg.seed, drop_last=False)
    batches_per_epoch = math.ceil(len(sampler) / per_rank_batch)
    generator = torch.Generator(device=device)
    result = TrainResult(out_dir=out_dir, final_dir=final_dir, start_step=start_step, end_step=start_step,
                         rank=dist_info.rank, world_size=dist_info.world_size)

    step = start_step
    window: list[float] = []
    progress = tqdm(total=cfg.steps, initial=min(step, cfg.steps), disable=not dist_info.is_main,
                    desc="train", dynamic_ncols=True, mininterval=1.0)
    while step < cfg.steps:
        epoch = step // batches_per_epoch
        batches = epoch_batches(sampler, epoch, per_rank_batch)[step % batches_per_epoch:]
        loader = DataLoader(train_dataset, batch_sampler=batches, num_workers=cfg.num_workers,
                            pin_memory=device.type == "cuda")
        for batch in loader:
            lr = set_lr(optimizer, cfg, step)
            batch = to_device(batch, device)
            generator.manual_seed(step_seed(cfg.seed, step, dist_info.rank))
            term = {}
            if collision is not None and cfg.collision_weight > 0:
                term = dict(collision=collision, scene_index=batch["scene_index"],
                            collision_weight=cfg.collision_weight, collision_samples=cfg.collision_samples)
            loss = network(batch["start"], batch["goal"], batch["target"], batch.get("point_cloud"),
                           scene_embedding=batch.get("scene_embedding"), generator=generator,
                           line_features=batch.get("line_features"), **term)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            ema.update(model)
            step += 1
            value = float(loss.detach())
            result.losses.append(value)
            window.append(value)
            progress.update(1)
            progress.set_postfix(loss=f"{value:.4f}", refresh=False)

            final = step >= cfg.steps
            do_eval = val_dataset is not None and (final or (cfg.eval_every and step % cfg.eval_every == 0))
            do_log = final or do_eval or step % cfg.log_every == 0
            if do_log:
                train_loss = mean_over_ranks(window, device, dist_info)
                window = []
                val_loss = None
                if do_eval and dist_info.is_main:
                    val_loss = evaluate(ema.averaged, val_dataset, batch_size=per_rank_batch, seed=cfg.seed,
                                        device=device, num_workers=cfg.num_workers)
                    result.val_losses.append((step, val_loss))
                if dist_info.is_main:
                    append_log(log_path, {"step": step, "epoch": epoch, "lr": f"{lr:.6g}",
                                          "train_loss": f"{train_loss:.6g}",
                                          "val_loss": "" if val_loss is None else f"{val_loss:.6g}"})
            if dist_info.is_main and (final or step % cfg.checkpoint_every == 0):
                save_training_checkpoint(checkpoints_dir / f"step_{step:06d}", model, ema, optimizer, step,
                                         epoch, cfg, extra)
                prune_checkpoints(checkpoints_dir, cfg.keep_checkpoints)
            if final:
                break
    progress.close()
    result.end_step = step

    if dist_info.is_main:
        save_checkpoint(model, final_dir, extra, ema=ema)
        plot_losses(log_path, out_dir / "loss.png")
    barrier(dist_info)
    return result
