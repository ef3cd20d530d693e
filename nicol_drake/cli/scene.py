"""``nicol-drake scene``: sample a random scene and write it as JSON."""

from __future__ import annotations

import numpy as np

from ..collision import home_is_free
from ..io import check_writable
from ..scene import SceneSamplingConfig, sample_scene
from .common import add_command, field_names, json_option, seed_type


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "scene", help="sample a random scene and write it as JSON")
    p.add_argument("--seed", type=seed_type, default=0, help="random seed of the scene")
    p.add_argument("--out", default="scene.json", help="scene JSON to write")
    p.add_argument("--config", help=f"JSON object of SceneSamplingConfig fields: {field_names(SceneSamplingConfig)}")
    p.set_defaults(func=run)


def run(args) -> int:
    check_writable(args.out, "--out")  # before sampling
    config = SceneSamplingConfig.from_dict(json_option(args.config, "--config")) if args.config else None
    scene = sample_scene(np.random.default_rng(args.seed), config, is_valid=home_is_free)
    scene.save(args.out)
    print(f"wrote {args.out}: {len(scene.cuboids)} cuboids (seed {args.seed})")
    return 0
