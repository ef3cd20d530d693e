"""``nicol-drake show``: a Meshcat HTML of NICOL in a scene."""

from __future__ import annotations

import numpy as np

from ..collision import home_is_free
from ..robot import validate_q
from ..scene import Scene, sample_scene
from ..visualization import write_scene_html
from .common import add_command, floats, seed_type


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "show", help="write a Meshcat HTML of NICOL in a scene")
    p.add_argument("--scene", help="scene JSON (default: a scene sampled with --seed)")
    p.add_argument("--seed", type=seed_type, default=0, help="seed of the sampled scene (without --scene)")
    p.add_argument("--q", help="8 joint positions (rad), default home")
    p.add_argument("--out", default="scene.html", help="HTML file to write")
    p.set_defaults(func=run)


def run(args) -> int:
    scene = Scene.load(args.scene) if args.scene else sample_scene(np.random.default_rng(args.seed), is_valid=home_is_free)
    # a joint outside its limits: an error naming the option, the joint and the value
    q = validate_q(floats(args.q, "--q"), "--q", check_limits=True) if args.q else None
    out = write_scene_html(scene, q, args.out)
    print(f"wrote {out} ({scene.describe()}); open it in a browser")
    return 0
