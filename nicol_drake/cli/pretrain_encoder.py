"""``nicol-drake pretrain-encoder``: pre-train the PointNet encoder as an autoencoder (Chamfer)."""

from __future__ import annotations

import json

import numpy as np

from ..collision import home_is_free
from ..data.dataset import load_plans
from ..learning.config import ModelConfig
from ..scene import sample_scene
from ..validate import integer
from .common import add_command, check_out_directory, command_line, field_default, seed_type


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "pretrain-encoder", help="pre-train the PointNet encoder as an autoencoder (Chamfer)")
    p.add_argument("--data", help="use this dataset's training scenes (default: freshly sampled scenes)")
    p.add_argument("--out", required=True, help="encoder directory to write")
    p.add_argument("--scenes", type=int, default=2000, help="training scenes used (their point clouds)")
    p.add_argument("--steps", type=int, default=600, help="training steps")
    p.add_argument("--batch-size", type=int, default=16, help="clouds per batch")
    p.add_argument("--num-points", type=int, default=field_default(ModelConfig, "num_points"), help="points per cloud")
    p.add_argument("--seed", type=seed_type, default=0, help="random seed")
    p.set_defaults(func=run)


def run(args) -> int:
    for option in ("scenes", "steps", "batch_size", "num_points"):  # before any scene is sampled
        integer(f"--{option.replace('_', '-')}", getattr(args, option), low=1)
    check_out_directory(args.out)
    summary = run_pretrain_encoder(args.data, args.out, scenes=args.scenes, steps=args.steps,
                                   batch_size=args.batch_size, num_points=args.num_points, seed=args.seed,
                                   command=command_line(args))
    print(json.dumps({k: v for k, v in summary.items() if k != "mean_point"}, indent=1))
    return 0


def run_pretrain_encoder(data_dir, out_dir, *, scenes: int, steps: int, batch_size: int, num_points: int,
                         seed: int, command: str = ""):
    """Pre-train on the point clouds of ``data_dir``'s training scenes (``None``: freshly sampled
    scenes); the summary of :func:`~nicol_drake.learning.pretrain.pretrain_encoder`."""
    from ..learning.pretrain import pretrain_encoder

    for name, value in (("scenes", scenes), ("steps", steps), ("batch_size", batch_size), ("num_points", num_points)):
        integer(name, value, low=1)
    if data_dir is None:  # freshly sampled scenes (the dataset's distribution, none of its scenes)

        def clouds(split, limit):
            limit = scenes if split == "train" else 64
            base = 10_000_000 if split == "train" else 20_000_000
            return np.stack([sample_scene(np.random.default_rng([seed, base + k]), is_valid=home_is_free).point_cloud(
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
