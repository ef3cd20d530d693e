"""Library side of the ``train`` and ``pretrain-encoder`` commands (``cli.py`` parses and
prints; these functions do the work)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ConfigError


#: The recipe of the shipped checkpoints (``models/configs/cpu_small.json``): ``train``'s default.
DEFAULT_RECIPE = "cpu_small"


def recipe_path(path_or_name):
    """A training recipe file: an existing path, else a recipe shipped in ``models/configs/``."""
    from pathlib import Path

    from .resources import models_dir

    path = Path(path_or_name)
    if path.exists() or path.suffix == ".json" or "/" in str(path_or_name):
        return path
    shipped = models_dir() / "configs" / f"{path_or_name}.json"
    if not shipped.is_file():
        names = sorted(p.stem for p in (models_dir() / "configs").glob("*.json"))
        raise ConfigError(f"--config: no file {path_or_name!r} and no shipped recipe of that name (shipped: {names})")
    return shipped


def read_config_file(path) -> dict:
    if path is None:
        return {}
    from .io import read_json

    path = recipe_path(path)
    data = read_json(path, "--config", expect=None)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a JSON object with 'model' and/or 'train'")
    unknown = set(data) - {"model", "train", "encoder"}
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {sorted(unknown)}; allowed ['encoder', 'model', 'train']")
    return data


def _dataset_names(ds):
    """The dataset directory, or the list of them."""
    return ds.data_dirs[0] if len(ds.data_dirs) == 1 else list(ds.data_dirs)


def _shards_read(ds) -> dict:
    """Per dataset directory: the shards read, and how many the complete dataset has."""
    return {d: {"shards": shards, "of": m.get("num_shards"), "complete": bool(m.get("complete"))}
            for d, shards, m in zip(ds.data_dirs, ds.shards, ds.manifests)}


def _write_manifest(directory: Path, ds) -> None:
    """The manifest(s) as read (for a partial dataset: the shards read) beside the run, so that a
    checkpoint of it ships with ``dataset_manifest.json`` whose hash its ``config.json`` records."""
    from .io import atomic_write_json

    directory.mkdir(parents=True, exist_ok=True)
    atomic_write_json(directory / "dataset_manifest.json", ds.manifest)


def _encoder(source):
    """A pre-trained encoder directory (``pretrain-encoder --out``), or a point-cloud checkpoint
    (a shipped name or a directory) whose encoder is taken."""
    from .learning.checkpoint import load_checkpoint, read_checkpoint_config, resolve_checkpoint
    from .learning.pretrain import ENCODER_CONFIG, load_encoder

    if (Path(source) / ENCODER_CONFIG).exists():
        return load_encoder(source)
    if not read_checkpoint_config(resolve_checkpoint(source))[0].use_point_cloud:
        raise ConfigError(f"--encoder: {source!r} is a checkpoint without a point-cloud encoder")
    return load_checkpoint(source).encoder


def run_training(data_dir, out_dir, *, representation: str, refined: bool, point_cloud: bool,
                 config_file=None, encoder_dir=None, command: str = "", overrides: dict | None = None,
                 refined_min_keypoints: int = 5, init_from=None, partial: bool = False, line_points: int | None = None):
    import torch

    from .data.dataset import PlanDataset
    from .learning.config import ModelConfig
    from .learning.pretrain import load_encoder
    from .learning.train import TrainConfig, train

    cfg = read_config_file(config_file)
    model_cfg = ModelConfig.from_dict({**cfg.get("model", {}), "use_point_cloud": point_cloud,
                                       **({} if line_points is None else {"line_points": line_points})})
    train_cfg = TrainConfig.from_dict({**cfg.get("train", {}), **(overrides or {})})
    from .learning.checkpoint import load_checkpoint, read_checkpoint_config, resolve_checkpoint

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
    kw = dict(representation=representation, refined=refined, refined_min_keypoints=refined_min_keypoints,
              point_cloud=point_cloud, num_points=model_cfg.num_points, embed=embed, partial=partial,
              line_points=model_cfg.line_points, line_cap=model_cfg.line_cap)
    from .errors import InputError

    train_ds = PlanDataset(data_dir, "train", **kw)
    try:
        val_ds = PlanDataset(data_dir, "val", **kw)
    except InputError:  # no validation plans (tiny datasets): train without a validation loss
        val_ds = None
    extra = {"dataset_manifest_hash": train_ds.manifest_hash, "dataset": _dataset_names(train_ds),
             "representation": representation, "refined": refined,
             "refined_min_keypoints": refined_min_keypoints if refined else None, "train_samples": len(train_ds),
             "train_plans": train_ds.num_plans, "dataset_config": train_ds.dataset_configs}
    if partial:
        extra["dataset_shards"] = _shards_read(train_ds)
    _write_manifest(Path(out_dir), train_ds)
    collision = None
    if train_cfg.collision_weight > 0:
        from .learning.collision_loss import SceneCollisionLoss

        collision = SceneCollisionLoss(train_ds.scenes, margin=train_cfg.collision_margin)
    return train(model_cfg, train_cfg, train_ds, val_ds, out_dir, command, extra_config=extra, encoder=encoder,
                 init_from=init_from, collision=collision)


def run_pretrain_encoder(data_dir, out_dir, *, scenes: int, steps: int, batch_size: int, num_points: int,
                         seed: int, command: str = ""):
    from .data.dataset import load_plans
    from .learning.pretrain import pretrain_encoder

    if data_dir is None:  # freshly sampled scenes (the dataset's distribution, none of its scenes)
        from .scene import sample_scene

        def clouds(split, limit):
            limit = scenes if split == "train" else 64
            base = 10_000_000 if split == "train" else 20_000_000
            return np.stack([sample_scene(np.random.default_rng([seed, base + k])).point_cloud(
                num_points, np.random.default_rng([seed, base + k, 1])) for k in range(limit)])

        return pretrain_encoder(clouds("train", scenes), out_dir, steps=steps, batch_size=batch_size,
                                seed=seed, val_clouds=clouds("val", 64), command=command)

    def clouds(split, limit):
        plans = load_plans(data_dir, split)
        keys = sorted(plans["scenes"])[:limit]
        return np.stack([plans["scenes"][k].point_cloud(num_points, np.random.default_rng([seed, k]))
                         for k in keys]) if keys else np.zeros((0, num_points, 3), np.float32)

    return pretrain_encoder(clouds("train", scenes), out_dir, steps=steps, batch_size=batch_size,
                            seed=seed, val_clouds=clouds("val", 64), command=command)


def run_distill(teacher: str, data_dir, out_dir, overrides: dict, *, grasp_pairs: int = 0, command: str = "",
                partial: bool = False, init: str | None = None) -> dict:
    """Distil ``teacher`` on the (start, goal) conditions of ``data_dir``'s training samples, plus
    ``grasp_pairs`` fresh side-grasp start/goal pairs (the first round's conditions, beyond the
    dataset's); ``init``: a student checkpoint of ``teacher`` to go on training."""
    import torch

    from .data.dataset import PlanDataset
    from .learning.checkpoint import load_checkpoint, resolve_checkpoint
    from .learning.distill import DistillConfig, distill

    config = DistillConfig.from_dict(overrides)
    model = load_checkpoint(teacher)
    start_from = load_checkpoint(init) if init else None  # a bad --init fails before the data is read
    mc = model.config
    train = PlanDataset(data_dir, "train", representation="keypoints", partial=partial)
    starts, goals = train.start, train.goal
    if grasp_pairs:
        from .collision import CollisionChecker
        from .ik import SideGraspSampler

        sampler = SideGraspSampler(CollisionChecker())
        q = np.array([s.q for s in sampler.sample(np.random.default_rng(config.seed), 2 * grasp_pairs)])
        starts = np.concatenate([starts, q[0::2]]).astype(np.float32)
        goals = np.concatenate([goals, q[1::2]]).astype(np.float32)
    lines = None
    if mc.line_points:
        def lines(idx):  # the pool's conditions only; the grasp pairs, drawn without a scene, in the robot-only scene
            from .line_features import feature_dim, line_features
            from .spheres import SphereTier

            idx = np.asarray(idx)
            out = np.empty((len(idx), feature_dim(mc.line_points)), np.float32)
            mine = idx < len(train)
            out[mine] = train.line_features_of(idx[mine], mc.line_points, mc.line_cap)
            if (~mine).any():
                out[~mine] = line_features(SphereTier(threads=1), starts[idx[~mine]], goals[idx[~mine]],
                                           mc.line_points, mc.line_cap)
            return out
    torch.manual_seed(config.seed)
    summary = distill(model, starts, goals, out_dir, config, init=start_from, lines=lines,
                      extra={"teacher": str(resolve_checkpoint(teacher)), "init": str(resolve_checkpoint(init)) if init else None, "dataset": _dataset_names(train),
                             "dataset_manifest_hash": train.manifest_hash, "grasp_pairs": grasp_pairs,
                             "conditions": int(len(starts)), "command": command,
                             **({"dataset_shards": _shards_read(train)} if partial else {})})
    _write_manifest(Path(out_dir), train)  # beside the checkpoint (after it is written: not in its seal)
    return summary
