"""``nicol-drake queries``: sample valid queries (collision-free start and goal side grasps) in
a scene, written in the format of ``plan --queries``."""

from __future__ import annotations

import json
from pathlib import Path

from ..collision import CheckerSettings
from ..errors import ConfigError, FormatError
from ..io import atomic_write_text
from ..queries import QuerySampler
from ..scene import FAMILY_BLOCKED_FRACTION, FamilyScene, Scene
from .common import add_command, seed_type

#: The family whose queries are drawn (its grasp targets: the side-grasp box).
FAMILY = "tabletop"


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "queries", help="sample valid start/goal queries in a scene (plan --queries input)")
    p.add_argument("--scene", required=True, help="scene JSON file")
    p.add_argument("--n", type=int, required=True, help="number of queries")
    p.add_argument("--seed", type=seed_type, default=0, help="random seed of the queries")
    p.add_argument("--blocked-fraction", type=float,
                   help=f"least share of queries whose straight line is blocked (the goal is redrawn until it is, "
                        f"as far as the sampler's redraws find one; default: the {FAMILY} family's "
                        f"{FAMILY_BLOCKED_FRACTION[FAMILY]})")
    p.add_argument("--out", default="queries.json", help="queries JSON to write: a list of {scene, q_start, q_goal}")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.n < 1:
        raise ConfigError(f"--n: expected an integer >= 1, got {args.n}")
    fraction = args.blocked_fraction
    if fraction is not None and not 0.0 <= fraction <= 1.0:  # NaN too
        raise ConfigError(f"--blocked-fraction: expected a number in 0..1, got {fraction!r}")
    out = Path(args.out)
    if out.is_dir():
        raise FormatError(f"--out: {out} is a directory, expected a file path")
    scene = Scene.load(args.scene)
    sampler = QuerySampler(CheckerSettings().make_checker())
    sampler.set_scene(FamilyScene(scene, FAMILY))
    queries = sampler.sample(args.seed, args.n, blocked_fraction=fraction)
    scene_dict = scene.to_dict()  # each query carries its scene: the file plans wherever it is read
    atomic_write_text(out, json.dumps([{"scene": scene_dict, "q_start": q.q_start.tolist(), "q_goal": q.q_goal.tolist()}
                                       for q in queries], indent=1))
    blocked = sum(q.blocked for q in queries)
    print(f"wrote {out}: {len(queries)} queries in {args.scene} ({blocked} with the straight line blocked; seed "
          f"{args.seed})")
    return 0
