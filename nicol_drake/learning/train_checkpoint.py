"""Checkpoints of the training state, for resuming: one ``step_XXXXXX`` directory per saved step::

    config.json                  as a model checkpoint (loadable with ``load_checkpoint``)
    model.safetensors            the EMA weights
    training_state.safetensors   raw weights ("model.*"), optimizer tensors ("optimizer.<i>.<name>")
    training_state.json          step, train config, optimizer param groups, EMA counters

:func:`save_training_checkpoint` writes one atomically (through
:func:`~nicol_drake.learning.checkpoint.write_directory`, sealed with SHA-256s),
:func:`load_training_checkpoint` verifies and restores one, :func:`latest_checkpoint` finds the
newest complete one, and :func:`prune_checkpoints` / :func:`remove_stale_temporaries` tidy the
directory.
"""

from __future__ import annotations

import logging
import re
import shutil
from pathlib import Path

import torch

from ..errors import ConfigError, FormatError
from .checkpoint import (
    CONFIG_FILE,
    WEIGHTS_FILE,
    checkpoint_config,
    load_state_strict,
    read_json,
    read_tensors,
    seal,
    verify_files,
    write_directory,
    write_json,
    write_tensors,
)
from .config import ModelConfig
from .train_config import TrainConfig

STATE_TENSORS_FILE = "training_state.safetensors"
STATE_JSON_FILE = "training_state.json"
_STEP_DIR = re.compile(r"^step_(\d+)$")

logger = logging.getLogger(__name__)


def _complete_checkpoints(checkpoints_dir) -> list[Path]:
    """The complete ``step_XXXXXX`` directories, newest (highest step) first."""
    checkpoints_dir = Path(checkpoints_dir)
    if not checkpoints_dir.is_dir():
        return []
    found = []
    for path in checkpoints_dir.iterdir():
        match = _STEP_DIR.match(path.name)
        if match and path.is_dir() and all((path / name).is_file() for name in
                                           (CONFIG_FILE, WEIGHTS_FILE, STATE_TENSORS_FILE, STATE_JSON_FILE)):
            found.append((int(match.group(1)), path))
    return [path for _, path in sorted(found, reverse=True)]


def latest_checkpoint(checkpoints_dir) -> Path | None:
    """The complete ``step_XXXXXX`` directory with the highest step, or None."""
    found = _complete_checkpoints(checkpoints_dir)
    return found[0] if found else None


def latest_readable_checkpoint(checkpoints_dir) -> Path | None:
    """The newest complete checkpoint whose files are intact (every SHA-256 in its
    ``config.json`` matches, its training state is a JSON object), or None when there is none.
    A newer one that is truncated or corrupt is skipped with a warning naming it; when every
    checkpoint is unreadable the newest one's :class:`FormatError` is raised (a run is never
    restarted from scratch over checkpoints it cannot read)."""
    first_error = None
    for path in _complete_checkpoints(checkpoints_dir):
        try:
            verify_files(path, read_json(path / CONFIG_FILE))
            read_json(path / STATE_JSON_FILE)
        except FormatError as exc:
            logger.warning("%s: unreadable training checkpoint (%s), skipped: resuming from the newest intact one",
                           path, exc)
            first_error = first_error or exc
            continue
        return path
    if first_error is not None:
        raise first_error
    return None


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


def save_training_checkpoint(directory: Path, model, ema, optimizer, step: int, epoch: int,
                             train_config: TrainConfig, extra: dict) -> None:
    """Write the training state at ``step`` into ``directory`` (atomically); ``extra`` goes into
    its ``config.json`` as in a model checkpoint."""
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


def load_training_checkpoint(directory: Path, model, ema, optimizer, model_config: ModelConfig) -> int:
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


def prune_checkpoints(checkpoints_dir: Path, keep: int) -> None:
    """Delete all but the ``keep`` newest ``step_XXXXXX`` directories."""
    steps = sorted((int(m.group(1)), p) for p in checkpoints_dir.iterdir()
                   if (m := _STEP_DIR.match(p.name)) and p.is_dir())
    for _, path in steps[:-keep]:
        shutil.rmtree(path, ignore_errors=True)


def remove_stale_temporaries(checkpoints_dir: Path) -> None:
    """Delete the ``.step_*`` directories an interrupted save left behind."""
    if checkpoints_dir.is_dir():
        for path in checkpoints_dir.iterdir():
            if path.name.startswith(".step_") and path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
