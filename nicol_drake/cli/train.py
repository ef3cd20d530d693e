"""``nicol-drake train``: train the keypoint diffusion model (resumes in ``--out``); the recipe
files (``--config``) and the encoder of a point-cloud model."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..data.dataset import PlanDataset
from ..data.representations import HARD_MIN_KEYPOINTS
from ..errors import ConfigError, InputError
from ..io import read_json
from ..learning.config import ModelConfig
from ..learning.train_config import TrainConfig
from ..resources import models_dir
from .common import (
    add_command,
    check_out_directory,
    command_line,
    dataset_names,
    field_names,
    seed_type,
    shards_read,
    write_manifest,
)

#: The recipe of the shipped checkpoints (``models/configs/cpu_small.json``): ``train``'s default.
DEFAULT_RECIPE = "cpu_small"


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "train", help="train the keypoint diffusion model (resumes in --out)")
    p.add_argument("--data", required=True, nargs="+", help="dataset directory (generate-data --out), or several "
                                                            "(their training samples together)")
    p.add_argument("--partial", action="store_true", help="read the shards written so far of a dataset that "
                                                           "is still being generated (the checkpoint records which)")
    p.add_argument("--out", required=True, help="run directory (resumes from its latest checkpoint)")
    p.add_argument("--representation", choices=["keypoints", "fixed-step"], default="keypoints", help="plan representation")
    p.add_argument("--refined", action="store_true", help="train on hard plans only (see --refined-min-keypoints)")
    p.add_argument("--refined-min-keypoints", type=int, default=HARD_MIN_KEYPOINTS,
                   help=f"keypoints a plan needs to be in the refined subset ({HARD_MIN_KEYPOINTS}: the paper's "
                        f"> {HARD_MIN_KEYPOINTS - 1})")
    p.add_argument("--point-cloud", action=argparse.BooleanOptionalAction, default=False, help="condition on the scene point cloud")
    p.add_argument("--encoder", help="pre-trained encoder directory (pretrain-encoder --out), or a point-cloud "
                                     "checkpoint whose encoder to take")
    p.add_argument("--init", help="fine-tune: start from this checkpoint's weights (a directory or shipped name, "
                                  "e.g. keypoints; its model config must be the recipe's; a point-cloud model "
                                  "keeps its encoder; a start/goal model grows into a --point-cloud model that "
                                  "starts as it, with --encoder)")
    p.add_argument("--line-points", type=int, help="condition on the query's straight line: ModelConfig.line_points "
                                                   "(configurations from start to goal; with --init a start/goal "
                                                   "model grows into one that starts as it)")
    p.add_argument("--config", default=DEFAULT_RECIPE,
                   help="JSON file {\"model\": {ModelConfig fields}, \"train\": {TrainConfig fields}}, or the name "
                        f"of a shipped recipe (models/configs/: {DEFAULT_RECIPE} is the shipped checkpoints'); "
                        f"ModelConfig fields: {field_names(ModelConfig)}; TrainConfig fields: {field_names(TrainConfig)}")
    p.add_argument("--steps", type=int, help="override TrainConfig.steps")
    p.add_argument("--seed", type=seed_type, help="override TrainConfig.seed")
    p.add_argument("--device", help="torch device (default: CUDA when present, else CPU)")
    p.add_argument("--threads", type=int, help="torch intra-op threads (default: torch's, one per core; 1 for "
                                               "runs side by side)")
    p.set_defaults(func=run)


def run(args) -> int:
    check_out_directory(args.out)  # before any work: the command writes a directory there
    overrides = {k: v for k, v in (("steps", args.steps), ("seed", args.seed), ("device", args.device),
                                   ("threads", args.threads)) if v is not None}
    result = run_training(args.data, args.out, representation=args.representation, refined=args.refined,
                          point_cloud=args.point_cloud, config_file=args.config, encoder_dir=args.encoder,
                          command=command_line(args), overrides=overrides,
                          refined_min_keypoints=args.refined_min_keypoints, init_from=args.init,
                          partial=args.partial, line_points=args.line_points)
    print(f"trained steps {result.start_step}..{result.end_step}; final checkpoint: {result.final_dir}")
    return 0


def recipe_path(path_or_name):
    """A training recipe file: an existing path, else a recipe shipped in ``models/configs/``."""
    path = Path(path_or_name)
    if path.exists() or path.suffix == ".json" or "/" in str(path_or_name):
        return path
    shipped = models_dir() / "configs" / f"{path_or_name}.json"
    if not shipped.is_file():
        names = sorted(p.stem for p in (models_dir() / "configs").glob("*.json"))
        raise ConfigError(f"--config: no file {path_or_name!r} and no shipped recipe of that name (shipped: {names})")
    return shipped


def read_config_file(path) -> dict:
    """The recipe ``{"model": ..., "train": ...}`` of a file or a shipped name (``{}`` for ``None``)."""
    if path is None:
        return {}

    path = recipe_path(path)
    data = read_json(path, "--config", expect=None)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a JSON object with 'model' and/or 'train'")
    unknown = set(data) - {"model", "train", "encoder"}
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {sorted(unknown)}; allowed ['encoder', 'model', 'train']")
    return data


def _encoder(source):
    """A pre-trained encoder directory (``pretrain-encoder --out``), or a point-cloud checkpoint
    (a shipped name or a directory) whose encoder is taken."""
    from ..learning.checkpoint import load_checkpoint, read_checkpoint_config, resolve_checkpoint
    from ..learning.pretrain import ENCODER_CONFIG, load_encoder

    if (Path(source) / ENCODER_CONFIG).exists():
        return load_encoder(source)
    if not read_checkpoint_config(resolve_checkpoint(source))[0].use_point_cloud:
        raise ConfigError(f"--encoder: {source!r} is a checkpoint without a point-cloud encoder")
    return load_checkpoint(source).encoder


def run_training(data_dir, out_dir, *, representation: str, refined: bool, point_cloud: bool,
                 config_file=None, encoder_dir=None, command: str = "", overrides: dict | None = None,
                 refined_min_keypoints: int = HARD_MIN_KEYPOINTS, init_from=None, partial: bool = False,
                 line_points: int | None = None):
    """Train on ``data_dir`` into ``out_dir`` with the recipe ``config_file`` (the library side of
    ``nicol-drake train``); the :class:`~nicol_drake.learning.train.TrainResult`."""
    import torch

    from ..learning.checkpoint import load_checkpoint, read_checkpoint_config, resolve_checkpoint
    from ..learning.train import train

    cfg = read_config_file(config_file)
    model_cfg = ModelConfig.from_dict({**cfg.get("model", {}), "use_point_cloud": point_cloud,
                                       **({} if line_points is None else {"line_points": line_points})})
    train_cfg = TrainConfig.from_dict({**cfg.get("train", {}), **(overrides or {})})

    init_scene = None
    if init_from is not None and point_cloud:
        init_scene = read_checkpoint_config(resolve_checkpoint(init_from))[0].use_point_cloud
        if init_scene and encoder_dir:
            raise ConfigError("--encoder: a fine-tuned point-cloud model keeps the encoder of --init; give one of the two")
        if not init_scene and not encoder_dir:
            raise ConfigError(f"--init: {init_from!r} is a start/goal model; a scene model grown from it needs "
                              "--encoder (a pre-trained encoder or a point-cloud checkpoint)")
    encoder = _encoder(encoder_dir) if (point_cloud and encoder_dir) else None
    if init_scene and model_cfg.freeze_encoder:  # the frozen encoder embeds the data
        encoder = load_checkpoint(init_from).encoder
    if point_cloud and encoder is None and model_cfg.freeze_encoder:
        raise ConfigError("--encoder: a point-cloud model with a frozen encoder needs a pre-trained encoder "
                          "(nicol-drake pretrain-encoder)")

    def embed_frozen(cloud):
        with torch.no_grad():
            return encoder(torch.from_numpy(cloud)[None])[0].numpy()

    embed = embed_frozen if point_cloud and model_cfg.freeze_encoder else None
    kw = {"representation": representation, "refined": refined, "refined_min_keypoints": refined_min_keypoints,
          "point_cloud": point_cloud, "num_points": model_cfg.num_points, "embed": embed, "partial": partial,
          "line_points": model_cfg.line_points, "line_cap": model_cfg.line_cap}

    train_ds = PlanDataset(data_dir, "train", **kw)
    try:
        val_ds = PlanDataset(data_dir, "val", **kw)
    except InputError:  # no validation plans (tiny datasets): train without a validation loss
        val_ds = None
    extra = {"dataset_manifest_hash": train_ds.manifest_hash, "dataset": dataset_names(train_ds),
             "representation": representation, "refined": refined,
             "refined_min_keypoints": refined_min_keypoints if refined else None, "train_samples": len(train_ds),
             "train_plans": train_ds.num_plans, "dataset_config": train_ds.dataset_configs}
    if partial:
        extra["dataset_shards"] = shards_read(train_ds)
    write_manifest(Path(out_dir), train_ds)
    collision = None
    if train_cfg.collision_weight > 0:
        from ..learning.collision_loss import SceneCollisionLoss

        collision = SceneCollisionLoss(train_ds.scenes, margin=train_cfg.collision_margin)
    return train(model_cfg, train_cfg, train_ds, val_ds, out_dir, command, extra_config=extra, encoder=encoder,
                 init_from=init_from, collision=collision)
