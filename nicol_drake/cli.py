"""The ``nicol-drake`` command: subcommands parse arguments, call the library and print."""

from __future__ import annotations

import argparse
import json
import logging
import sys

import numpy as np

from .errors import NicolDrakeError


def _floats(text: str, name: str, n: int = 8) -> np.ndarray:
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {text!r}") from exc
    if len(values) != n:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {len(values)} in {text!r}")
    return np.array(values)


def cmd_scene(args) -> int:
    from .scene import SceneSamplingConfig, sample_scene

    config = SceneSamplingConfig.from_dict(json.loads(args.config)) if args.config else None
    scene = sample_scene(np.random.default_rng(args.seed), config)
    scene.save(args.out)
    print(f"wrote {args.out}: {len(scene.cuboids)} cuboids (seed {args.seed})")
    return 0


def cmd_show(args) -> int:
    from .scene import Scene, sample_scene
    from .visualization import write_scene_html

    scene = Scene.load(args.scene) if args.scene else sample_scene(np.random.default_rng(args.seed))
    q = _floats(args.q, "--q") if args.q else None
    out = write_scene_html(scene, q, args.out)
    print(f"wrote {out} ({len(scene.cuboids)} cuboids); open it in a browser")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nicol-drake", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("scene", help="sample a random scene and write it as JSON")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="scene.json")
    p.add_argument("--config", help="JSON object of SceneSamplingConfig fields")
    p.set_defaults(func=cmd_scene)

    p = sub.add_parser("show", help="write a Meshcat HTML of NICOL in a scene")
    p.add_argument("--scene", help="scene JSON (default: a scene sampled with --seed)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--q", help="8 joint positions (rad), default home")
    p.add_argument("--out", default="scene.html")
    p.set_defaults(func=cmd_show)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    try:
        return args.func(args)
    except argparse.ArgumentTypeError as exc:
        parser.error(str(exc))
    except (NicolDrakeError, FileNotFoundError) as exc:
        print(f"nicol-drake {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
