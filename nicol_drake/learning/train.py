"""Training the keypoint diffusion model: AdamW, warm-up + cosine LR, EMA, resumable checkpoints.

``train`` writes into ``out_dir``::

    log.csv                        step, epoch, lr, train_loss, val_loss (blank between evaluations)
    loss.png                       the loss curves
    checkpoints/step_XXXXXX/       the latest ``keep_checkpoints`` training checkpoints:
        config.json                  as a model checkpoint (loadable with ``load_checkpoint``)
        model.safetensors            the EMA weights
        training_state.safetensors   raw weights ("model.*"), optimizer tensors ("optimizer.<i>.<name>")
        training_state.json          step, train config, optimizer param groups, EMA counters
    final/                         the exported model (EMA weights), via ``save_checkpoint``

Calling ``train`` again with the same ``out_dir`` resumes from the latest checkpoint: weights,
optimizer moments, EMA and step are restored, and because the data order (a sampler seeded with
``seed`` and keyed by epoch) and the per-step noise (a generator seeded from ``seed``, step and
rank) are functions of the step, the resumed run continues exactly where the first one was.
Raising ``steps`` on resume stretches the cosine schedule over the new total.

Under ``torchrun`` (``WORLD_SIZE`` > 1) the model is wrapped in ``DistributedDataParallel``
(gloo on CPU, nccl on CUDA), each rank reads its shard through a ``DistributedSampler`` and gets
``batch_size / WORLD_SIZE`` samples per step; only rank 0 writes files.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import re
import shutil
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import torch

from ..errors import ConfigError, FormatError
from .checkpoint import (CONFIG_FILE, WEIGHTS_FILE, checkpoint_config, load_state_strict, read_json,
                         read_tensors, save_checkpoint, seal, verify_files, write_directory, write_json,
                         write_tensors)
from .config import ModelConfig
from .ema import EMAModel
from .model import KeypointDiffusionModel
from .normalizer import JointNormalizer
from .pointnet import PointNetEncoder

logger = logging.getLogger(__name__)

STATE_TENSORS_FILE = "training_state.safetensors"
STATE_JSON_FILE = "training_state.json"
LOG_FIELDS = ("step", "epoch", "lr", "train_loss", "val_loss")
_STEP_DIR = re.compile(r"^step_(\d+)$")


@dataclass
class TrainConfig:
    """Optimisation settings of :func:`train`; unknown keys are errors."""

    # -- optimiser and schedule ---------------------------------------------------------------------
    #: Peak learning rate of AdamW.
    lr: float = 1e-4
    #: AdamW weight decay.
    weight_decay: float = 1e-6
    #: AdamW betas (Diffusion Policy's values).
    betas: tuple[float, float] = (0.95, 0.999)
    #: Samples per optimisation step, over all processes.
    batch_size: int = 256
    #: Total optimisation steps.
    steps: int = 20000
    #: Linear warm-up steps before the cosine decay.
    warmup_steps: int = 500

    # -- EMA ----------------------------------------------------------------------------------------
    #: Upper bound of the EMA decay.
    ema_max_decay: float = 0.9999
    #: Exponent of the EMA warm-up ``1 - (1 + k) ** -power``.
    ema_power: float = 0.75

    # -- bookkeeping --------------------------------------------------------------------------------
    #: Write a training checkpoint every this many steps (and at the last step).
    checkpoint_every: int = 1000
    #: Training checkpoints kept (the newest ones).
    keep_checkpoints: int = 2
    #: Validation loss (of the EMA weights) every this many steps; 0 = only at the end.
    eval_every: int = 500
    #: Rows of ``log.csv`` every this many steps (train loss averaged over them).
    log_every: int = 10
    #: Seeds the initial weights, the data order and the diffusion noise.
    seed: int = 0
    #: DataLoader worker processes.
    num_workers: int = 0
    #: ``"auto"`` (CUDA when present, else CPU), ``"cpu"``, ``"cuda"`` or ``"cuda:N"``.
    device: str = "auto"

    def __post_init__(self):
        for name in ("lr", "ema_max_decay", "ema_power"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value <= 0:
                raise ConfigError(f"{name}: expected a positive number, got {value!r}")
        if isinstance(self.weight_decay, bool) or not isinstance(self.weight_decay, (int, float)) \
                or not self.weight_decay >= 0:
            raise ConfigError(f"weight_decay: expected a number >= 0, got {self.weight_decay!r}")
        if not self.ema_max_decay < 1:
            raise ConfigError(f"ema_max_decay: expected a value below 1, got {self.ema_max_decay!r}")
        if isinstance(self.betas, list):
            self.betas = tuple(self.betas)
        if (not isinstance(self.betas, tuple) or len(self.betas) != 2
                or not all(isinstance(b, (int, float)) and 0 <= b < 1 for b in self.betas)):
            raise ConfigError(f"betas: expected two numbers in [0, 1), got {self.betas!r}")
        for name in ("batch_size", "steps", "checkpoint_every", "keep_checkpoints", "log_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ConfigError(f"{name}: expected a positive integer, got {value!r}")
        for name in ("warmup_steps", "eval_every", "seed", "num_workers"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{name}: expected an integer >= 0, got {value!r}")
        if not isinstance(self.device, str) or not re.fullmatch(r"auto|cpu|cuda(:\d+)?", self.device):
            raise ConfigError(f"device: expected 'auto', 'cpu', 'cuda' or 'cuda:N', got {self.device!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["betas"] = list(self.betas)
        return d

    @classmethod
    def from_dict(cls, d) -> "TrainConfig":
        """Build from a dict; unknown keys raise :class:`ConfigError`, missing keys take defaults."""
        if not isinstance(d, dict):
            raise ConfigError(f"train config: expected a mapping, got {type(d).__name__}")
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ConfigError(f"train config: unknown keys {unknown}")
        return cls(**d)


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


def lr_factor(step: int, warmup_steps: int, total_steps: int) -> float:
    """Multiplier of the peak LR at ``step``: linear warm-up, then cosine decay to 0 at ``total_steps``."""
    if step < warmup_steps:
        return (step + 1) / warmup_steps
    progress = (step - warmup_steps) / max(1, total_steps - warmup_steps)
    return 0.5 * (1.0 + math.cos(math.pi * min(1.0, progress)))


def _step_seed(seed: int, step: int, rank: int) -> int:
    """A distinct 63-bit seed for the noise of (seed, step, rank)."""
    return ((seed * 0x9E3779B1 + step) * 1024 + rank) % (1 << 63)


# -- distributed set-up -----------------------------------------------------------------------------
@dataclass
class _Dist:
    rank: int
    world_size: int
    local_rank: int
    created: bool

    @property
    def is_main(self) -> bool:
        return self.rank == 0


def _init_distributed(device_name: str) -> _Dist:
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    if world_size <= 1:
        return _Dist(0, 1, 0, False)
    import torch.distributed as dist

    created = False
    if not dist.is_initialized():
        backend = "nccl" if device_name.startswith("cuda") else "gloo"
        dist.init_process_group(backend=backend)
        created = True
    return _Dist(dist.get_rank(), dist.get_world_size(), int(os.environ.get("LOCAL_RANK", "0")), created)


def _resolve_device(name: str, dist_info: _Dist) -> torch.device:
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and dist_info.world_size > 1:
        name = f"cuda:{dist_info.local_rank}"
    device = torch.device(name)
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise ConfigError(f"device: {name!r} requested but CUDA is not available")
        torch.cuda.set_device(device)
    return device


# -- checkpoints of the training state --------------------------------------------------------------
def latest_checkpoint(checkpoints_dir) -> Path | None:
    """The complete ``step_XXXXXX`` directory with the highest step, or None."""
    checkpoints_dir = Path(checkpoints_dir)
    if not checkpoints_dir.is_dir():
        return None
    found = []
    for path in checkpoints_dir.iterdir():
        match = _STEP_DIR.match(path.name)
        if match and path.is_dir() and all((path / name).is_file() for name in
                                           (CONFIG_FILE, WEIGHTS_FILE, STATE_TENSORS_FILE, STATE_JSON_FILE)):
            found.append((int(match.group(1)), path))
    return max(found)[1] if found else None


def _flatten_optimizer(optimizer: torch.optim.Optimizer) -> tuple[dict, dict]:
    """Optimizer state as ``({"optimizer.<i>.<name>": tensor}, JSON-ready rest)``."""
    state = optimizer.state_dict()
    tensors, scalars = {}, {}
    for index, entries in state["state"].items():
        for name, value in entries.items():
            if torch.is_tensor(value):
                tensors[f"optimizer.{index}.{name}"] = value
            else:
                scalars.setdefault(str(index), {})[name] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def _unflatten_optimizer(tensors: dict, meta: dict) -> dict:
    state: dict[int, dict] = {}
    for key, value in tensors.items():
        if key.startswith("optimizer."):
            _, index, name = key.split(".", 2)
            state.setdefault(int(index), {})[name] = value
    for index, entries in meta.get("scalars", {}).items():
        state.setdefault(int(index), {}).update(entries)
    groups = []
    for group in meta["param_groups"]:
        group = dict(group)
        if isinstance(group.get("betas"), list):
            group["betas"] = tuple(group["betas"])
        groups.append(group)
    return {"state": state, "param_groups": groups}


def _save_training_checkpoint(directory: Path, model, ema, optimizer, step: int, epoch: int,
                              train_config: TrainConfig, extra: dict) -> None:
    opt_tensors, opt_meta = _flatten_optimizer(optimizer)
    tensors = {f"model.{k}": v for k, v in model.state_dict().items()}
    tensors.update(opt_tensors)
    meta = {"step": step, "epoch": epoch, "train_config": train_config.to_dict(), "optimizer": opt_meta,
            "ema": {"num_updates": ema.num_updates, "settings": ema.settings()}}
    config = checkpoint_config(model, extra, weights="ema")
    ema_state = ema.averaged.state_dict()

    def writer(tmp: Path) -> None:
        write_tensors(tmp / WEIGHTS_FILE, ema_state)
        write_tensors(tmp / STATE_TENSORS_FILE, tensors)
        write_json(tmp / STATE_JSON_FILE, meta)
        write_json(tmp / CONFIG_FILE, seal(tmp, config, ema.averaged))

    write_directory(directory, writer)


def _load_training_checkpoint(directory: Path, model, ema, optimizer, model_config: ModelConfig) -> int:
    """Restore model, EMA and optimizer from ``directory`` (every file checked against its
    SHA-256 first); return its step."""
    config = read_json(directory / CONFIG_FILE)
    verify_files(directory, config)
    if config.get("model") != model_config.to_dict():
        raise ConfigError(f"model_config: differs from the run being resumed in {directory.parent.parent} "
                          f"(saved {config.get('model')}, given {model_config.to_dict()})")
    saved_kind = config.get("normalizer", {}).get("kind")
    if saved_kind != model.normalizer.kind:
        raise ConfigError(f"normalizer: the resumed run used kind {saved_kind!r}, given "
                          f"{model.normalizer.kind!r}")
    meta = read_json(directory / STATE_JSON_FILE)
    tensors = read_tensors(directory / STATE_TENSORS_FILE)
    where = str(directory / STATE_TENSORS_FILE)
    load_state_strict(model, {k[len("model."):]: v for k, v in tensors.items() if k.startswith("model.")}, where)
    load_state_strict(ema.averaged, read_tensors(directory / WEIGHTS_FILE), str(directory / WEIGHTS_FILE))
    try:
        ema.num_updates = int(meta["ema"]["num_updates"])
        optimizer.load_state_dict(_unflatten_optimizer(tensors, meta["optimizer"]))
        return int(meta["step"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise FormatError(f"{directory / STATE_JSON_FILE}: bad training state ({exc})") from exc


def _prune_checkpoints(checkpoints_dir: Path, keep: int) -> None:
    steps = sorted((int(m.group(1)), p) for p in checkpoints_dir.iterdir()
                   if (m := _STEP_DIR.match(p.name)) and p.is_dir())
    for _, path in steps[:-keep]:
        shutil.rmtree(path, ignore_errors=True)


def _remove_stale_temporaries(checkpoints_dir: Path) -> None:
    if checkpoints_dir.is_dir():
        for path in checkpoints_dir.iterdir():
            if path.name.startswith(".step_") and path.is_dir():
                shutil.rmtree(path, ignore_errors=True)


# -- log ----------------------------------------------------------------------------------------------
def _prepare_log(path: Path, start_step: int) -> None:
    """Start ``log.csv``, or keep its rows up to ``start_step`` when resuming."""
    rows = []
    if start_step > 0 and path.is_file():
        with path.open(newline="") as handle:
            rows = [row for row in csv.DictReader(handle) if row.get("step", "").isdigit()
                    and int(row["step"]) <= start_step]
    from ..io import atomic_path

    with atomic_path(path) as tmp, tmp.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=LOG_FIELDS)
        writer.writeheader()
        writer.writerows({k: row.get(k, "") for k in LOG_FIELDS} for row in rows)


def _append_log(path: Path, row: dict) -> None:
    with path.open("a", newline="") as handle:
        csv.DictWriter(handle, fieldnames=LOG_FIELDS).writerow(row)


def read_log(path) -> list[dict]:
    """Rows of a ``log.csv`` as dicts of numbers (``val_loss`` None where blank)."""
    out = []
    with Path(path).open(newline="") as handle:
        for row in csv.DictReader(handle):
            out.append({"step": int(row["step"]), "epoch": int(row["epoch"]), "lr": float(row["lr"]),
                        "train_loss": float(row["train_loss"]) if row["train_loss"] else None,
                        "val_loss": float(row["val_loss"]) if row["val_loss"] else None})
    return out


def plot_losses(log_path, png_path) -> None:
    """Draw the train and validation loss of ``log_path`` into ``png_path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_log(log_path)
    fig, ax = plt.subplots(figsize=(7, 4))
    train = [(r["step"], r["train_loss"]) for r in rows if r["train_loss"] is not None]
    val = [(r["step"], r["val_loss"]) for r in rows if r["val_loss"] is not None]
    if train:
        ax.plot(*zip(*train), label="train")
    if val:
        ax.plot(*zip(*val), marker="o", label="validation (EMA)")
    ax.set_xlabel("step")
    ax.set_ylabel("denoising MSE")
    if train or val:
        ax.set_yscale("log")
        ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    from ..io import atomic_path

    with atomic_path(Path(png_path), ".png") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


# -- data ---------------------------------------------------------------------------------------------
_BATCH_KEYS = ("start", "goal", "target", "point_cloud", "scene_embedding")


def _to_device(batch: dict, device: torch.device) -> dict:
    """The model's inputs of a collated batch as float32 on ``device``; other keys are dropped."""
    return {k: batch[k].to(device=device, dtype=torch.float32, non_blocking=True)
            for k in _BATCH_KEYS if k in batch}


def _epoch_batches(sampler, epoch: int, per_rank_batch: int) -> list[list[int]]:
    sampler.set_epoch(epoch)
    indices = list(sampler)
    return [indices[i:i + per_rank_batch] for i in range(0, len(indices), per_rank_batch)]


@torch.no_grad()
def evaluate(model: KeypointDiffusionModel, dataset, *, batch_size: int, seed: int,
             device: torch.device, num_workers: int = 0) -> float:
    """Mean denoising loss of ``model`` over ``dataset`` with fixed (seeded) timesteps and noise."""
    from torch.utils.data import DataLoader

    generator = torch.Generator(device=device)
    generator.manual_seed(seed)
    total, count = 0.0, 0
    for batch in DataLoader(dataset, batch_size=batch_size, shuffle=False, num_workers=num_workers):
        batch = _to_device(batch, device)
        n = batch["start"].shape[0]
        loss = model.compute_loss(batch["start"], batch["goal"], batch["target"], batch.get("point_cloud"),
                                  scene_embedding=batch.get("scene_embedding"), generator=generator)
        total += float(loss) * n
        count += n
    return total / max(count, 1)


# -- the loop -----------------------------------------------------------------------------------------
def train(model_config: ModelConfig, train_config: TrainConfig, train_dataset, val_dataset, out_dir,
          command: str, *, extra_config: dict | None = None, normalizer: JointNormalizer | None = None,
          encoder: PointNetEncoder | None = None) -> TrainResult:
    """Train (or resume training) a :class:`KeypointDiffusionModel`; return a :class:`TrainResult`.

    ``train_dataset``/``val_dataset`` (``val_dataset`` may be None) are map-style torch datasets
    yielding dicts ``{"start": (8,), "goal": (8,), "target": (16, 8)[, "point_cloud": (N, 3)]}``
    of float32 radians/metres. ``command`` (the command line that started training) and
    ``extra_config`` (e.g. ``{"dataset_manifest_hash": ...}``; a dataset's ``manifest_hash``
    attribute is recorded too) go into every ``config.json``. ``normalizer`` defaults to the
    joint limits; ``encoder`` is an optional pre-trained PointNet.
    """
    if not isinstance(model_config, ModelConfig):
        raise ConfigError(f"model_config: expected a ModelConfig, got {type(model_config).__name__}")
    if not isinstance(train_config, TrainConfig):
        raise ConfigError(f"train_config: expected a TrainConfig, got {type(train_config).__name__}")
    if len(train_dataset) == 0:
        raise ConfigError("train_dataset: is empty")
    cfg = train_config
    requested = "cuda" if cfg.device == "auto" and torch.cuda.is_available() else cfg.device
    dist_info = _init_distributed(requested)
    try:
        return _train(model_config, cfg, train_dataset, val_dataset, Path(out_dir), command, extra_config,
                      normalizer, encoder, dist_info)
    finally:
        if dist_info.created:
            import torch.distributed as dist

            dist.destroy_process_group()


def _train(model_config, cfg, train_dataset, val_dataset, out_dir, command, extra_config, normalizer,
           encoder, dist_info: _Dist) -> TrainResult:
    from torch.utils.data import DataLoader, DistributedSampler
    from tqdm import tqdm

    if cfg.batch_size % dist_info.world_size:
        raise ConfigError(f"batch_size: {cfg.batch_size} is not divisible by WORLD_SIZE={dist_info.world_size}")
    per_rank_batch = cfg.batch_size // dist_info.world_size
    if cfg.warmup_steps >= cfg.steps:
        logger.warning("warmup_steps (%d) >= steps (%d): the learning rate never leaves its warm-up ramp "
                       "(it reaches %.2g of lr at the last step)", cfg.warmup_steps, cfg.steps,
                       lr_factor(cfg.steps - 1, cfg.warmup_steps, cfg.steps))
    device = _resolve_device(cfg.device, dist_info)
    checkpoints_dir = out_dir / "checkpoints"
    log_path = out_dir / "log.csv"
    final_dir = out_dir / "final"
    if dist_info.is_main:
        out_dir.mkdir(parents=True, exist_ok=True)
        _remove_stale_temporaries(checkpoints_dir)

    torch.manual_seed(cfg.seed)
    model = KeypointDiffusionModel(model_config, normalizer=normalizer, encoder=encoder).to(device)
    trainable = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.AdamW(trainable, lr=cfg.lr, betas=cfg.betas, weight_decay=cfg.weight_decay)
    ema = EMAModel(model, max_decay=cfg.ema_max_decay, power=cfg.ema_power)

    start_step = 0
    resume_dir = latest_checkpoint(checkpoints_dir)
    if resume_dir is not None:
        start_step = _load_training_checkpoint(resume_dir, model, ema, optimizer, model_config)
        logger.info("resuming %s at step %d", resume_dir, start_step)
    model.train()

    extra = {"command": command, "train_config": cfg.to_dict(),
             "dataset": {"train_size": len(train_dataset),
                         "val_size": len(val_dataset) if val_dataset is not None else 0,
                         "manifest_hash": getattr(train_dataset, "manifest_hash", None)},
             **dict(extra_config or {})}
    if dist_info.is_main:
        _prepare_log(log_path, start_step)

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
        batches = _epoch_batches(sampler, epoch, per_rank_batch)[step % batches_per_epoch:]
        loader = DataLoader(train_dataset, batch_sampler=batches, num_workers=cfg.num_workers,
                            pin_memory=device.type == "cuda")
        for batch in loader:
            lr = cfg.lr * lr_factor(step, cfg.warmup_steps, cfg.steps)
            for group in optimizer.param_groups:
                group["lr"] = lr
            batch = _to_device(batch, device)
            generator.manual_seed(_step_seed(cfg.seed, step, dist_info.rank))
            loss = network(batch["start"], batch["goal"], batch["target"], batch.get("point_cloud"),
                           scene_embedding=batch.get("scene_embedding"), generator=generator)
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
                train_loss = _mean_over_ranks(window, device, dist_info)
                window = []
                val_loss = None
                if do_eval and dist_info.is_main:
                    val_loss = evaluate(ema.averaged, val_dataset, batch_size=per_rank_batch, seed=cfg.seed,
                                        device=device, num_workers=cfg.num_workers)
                    result.val_losses.append((step, val_loss))
                if dist_info.is_main:
                    _append_log(log_path, {"step": step, "epoch": epoch, "lr": f"{lr:.6g}",
                                           "train_loss": f"{train_loss:.6g}",
                                           "val_loss": "" if val_loss is None else f"{val_loss:.6g}"})
            if dist_info.is_main and (final or step % cfg.checkpoint_every == 0):
                _save_training_checkpoint(checkpoints_dir / f"step_{step:06d}", model, ema, optimizer, step,
                                          epoch, cfg, extra)
                _prune_checkpoints(checkpoints_dir, cfg.keep_checkpoints)
            if final:
                break
    progress.close()
    result.end_step = step

    if dist_info.is_main:
        save_checkpoint(model, final_dir, extra, ema=ema)
        plot_losses(log_path, out_dir / "loss.png")
    if dist_info.world_size > 1:
        import torch.distributed as dist

        dist.barrier()
    return result


def _mean_over_ranks(values: list[float], device: torch.device, dist_info: _Dist) -> float:
    mean = sum(values) / max(len(values), 1)
    if dist_info.world_size <= 1:
        return mean
    import torch.distributed as dist

    tensor = torch.tensor([mean], device=device, dtype=torch.float64)
    dist.all_reduce(tensor)
    return float(tensor.item()) / dist_info.world_size
